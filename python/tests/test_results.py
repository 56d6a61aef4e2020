"""The loaders read real outputs: an `mfprc evolve --quick` folder and a study's."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import mfprc
from conftest import mfprc as run_mfprc


@pytest.fixture(scope="module")
def evolved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("evolve") / "evolve-out"
    run_mfprc("evolve", "--quick", "--out", out)
    return out


def test_load_run_reads_evolve_quick(evolved: Path) -> None:
    run = mfprc.load_run(evolved)
    results = json.loads((evolved / "results.json").read_text())
    assert run.objective_names == ["locomotion", "behavior_difference", "reconstruction"]
    # --quick: population 16, 8 generations after the initial one.
    assert len(run.population) == 16
    assert len(run.evaluations) == 16 * 9
    assert len(run.front) == len(results["pareto_front"])
    assert list(run.history["generation"]) == list(range(9))
    assert {"locomotion_min", "locomotion_mean", "locomotion_max"} <= set(run.history.columns)
    assert set(run.front["rank"]) == {0}
    # Every double has the bits the engine wrote.
    by_id = {p["id"]: p for p in results["population"]}
    for _, row in run.population.iterrows():
        stored = by_id[int(row["candidate_id"])]
        assert [row["locomotion"], row["behavior_difference"], row["reconstruction"]] == stored["outcome"]["objectives"]
        genes = row[["a1", "a2", "a3", "a4", "omega1", "omega2", "omega3", "omega4", "phi1", "phi2", "phi3", "phi4", "b1", "b2", "b3", "b4"]]
        assert list(genes) == stored["genes"]
    # A recorded failure (a diverged closed loop) is its whole text; no failure is None.
    assert list(run.evaluations["failure"]) == [e["failure"] for e in results["evaluations"]]
    assert list(run.evaluations["candidate_id"]) == [e["candidate_id"] for e in results["evaluations"]]
    assert run.evaluations["cached"].dtype == bool
    assert "[evolution]" in run.spec_toml


def test_load_study_reads_a_basin_study(tmp_path: Path) -> None:
    out = tmp_path / "basin"
    run_mfprc(
        "study", "basin", "--grid", 3, "--zoom", 0, "--train-steps", 300, "--steps", 300,
        "--final-window", 100, "--drive-steps", 200, "--trace-every", 50, "--out", out,
    )
    study = mfprc.load_study(out)
    assert study.kind == "basin"
    assert len(study.rows) == 9
    assert {"p", "q", "attractor", "class", "error_a", "final_bottom_face"} <= set(study.rows.columns)
    assert set(study.tables) >= {"study", "jobs"}
    for (_, row), result in zip(study.rows.iterrows(), study.results()):
        assert row["error_a"] == result["classification"]["error_a"]["error"]
        # The per-channel columns: E_1 at the mean's shift, and the strict class.
        assert row["e1_a"] == result["classification"]["error_a"]["per_channel"][0]
        assert row["y2_range"] == result["classification"]["error_a"]["channels"][1]["output_range"]
        assert row["strict_class"] in (0, 1, 2, 3, 4)
        assert row["p"] == result["initial"]["p"]
    # The basin map: (p, q) -> attractor, the figure's grid.
    grid = study.rows.pivot(index="q", columns="p", values="attractor")
    assert grid.shape == (3, 3)
    assert study.summary["timing"]["slots"] >= 1
    assert len(study.subject_sha256) == 64
    # The traces: 300 steps every 50 for each of the 9 jobs.
    assert study.traces is not None and set(study.traces["job"]) == set(range(9))
    assert len(study.traces) == sum(len(r["trace"]) for r in study.results()) > 0


def test_loaders_refuse_other_folders(tmp_path: Path, evolved: Path) -> None:
    with pytest.raises(mfprc.MfprcError, match="is not a folder"):
        mfprc.load_run(tmp_path / "nowhere")
    with pytest.raises(mfprc.MfprcError, match="no study.csv"):
        mfprc.load_study(evolved)
    with pytest.raises(mfprc.MfprcError, match="no results.json"):
        mfprc.load_run(tmp_path)
