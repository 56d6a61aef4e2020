"""The client drives a real coordinator and worker (started by the `cluster` fixture): submit,
watch, wait, list, show, export and load, cancel, delete, refusals; and a study with its
subject's bytes."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

import mfprc
from conftest import Cluster

EVOLUTION = textwrap.dedent(
    """\
    name = "python client"
    seed = 3
    [evolution]
    population_size = 8
    generations = 1
    [evaluation]
    kind = "mfprc"
    open_loop_steps = 200
    closed_loop_steps = 200
    """
)


def test_an_evolution_submitted_watched_and_exported(cluster: Cluster, tmp_path: Path) -> None:
    client = mfprc.Client(cluster.address)
    assert client.health() == "SERVING"
    spec = tmp_path / "run.toml"
    spec.write_text(EVOLUTION)
    run_id = client.submit(spec)
    events = list(client.watch(run_id))
    kinds = [e["kind"] for e in events]
    assert kinds[0] == "snapshot" and kinds[-1] == "ended"
    assert "progress" in kinds and kinds.count("generation") == 2
    progress = [e for e in events if e["kind"] == "progress"]
    assert all(p["total"] == 8 and 0 < p["done"] <= 8 for p in progress)
    end = events[-1]["run"]
    assert end["state"] == "finished" and end["evaluations"] == 16 and end["kind"] == "evolution"
    assert client.wait(run_id)["population_digest"] == end["population_digest"]

    assert run_id in [r["run_id"] for r in client.runs()]
    assert client.show(run_id)["name"] == "python client"
    results = client.results(run_id)
    assert len(results["evaluations"]) == 16

    out = client.export(run_id, tmp_path / "export")
    run = mfprc.load_run(out)
    assert len(run.evaluations) == 16 and len(run.population) == 8
    assert run.results["population_digest"] == end["population_digest"]

    # The same key and spec answer the run the first submit created.
    assert client.submit(EVOLUTION, idempotency_key="k1") == client.submit(EVOLUTION, idempotency_key="k1")


def test_refusals_name_the_field(cluster: Cluster) -> None:
    client = mfprc.Client(cluster.address)
    with pytest.raises(mfprc.MfprcError) as e:
        client.submit(EVOLUTION.replace("population_size = 8", "population_size = 0"))
    assert "evolution.population_size" in str(e.value) and "(refused)" in str(e.value)
    with pytest.raises(mfprc.MfprcError, match="not found"):
        client.show(999_999)
    with pytest.raises(mfprc.MfprcError, match="not found"):
        list(client.watch(999_999))
    with pytest.raises(mfprc.MfprcError, match="give token or token_file"):
        mfprc.Client(cluster.address, token="a", token_file="b")


def test_a_cancelled_run_raises_run_cancelled(cluster: Cluster) -> None:
    client = mfprc.Client(cluster.address)
    long = EVOLUTION.replace("generations = 1", "generations = 50").replace("seed = 3", "seed = 4")
    run_id = client.submit(long)
    watch = client.watch(run_id)
    assert next(watch)["kind"] == "snapshot"
    assert client.cancel(run_id)["state"] == "cancelled"
    with pytest.raises(mfprc.RunCancelled, match=f"run {run_id} was cancelled"):
        client.wait(run_id)
    client.delete(run_id)
    with pytest.raises(mfprc.MfprcError, match="not found"):
        client.show(run_id)


def test_a_study_with_its_subject(cluster: Cluster, tmp_path: Path) -> None:
    subject = mfprc.Subject.train(steps=200)
    spec = textwrap.dedent(
        f"""\
        name = "python study"
        subject = "{subject.sha256}"
        [study]
        kind = "persistence"
        steps = 200
        final_window = 100
        """
    )
    client = mfprc.Client(cluster.address)
    run_id = client.submit(spec, subject.to_bytes())
    end = client.wait(run_id)
    assert end["kind"] == "study" and end["state"] == "finished"
    study = mfprc.load_study(client.export(run_id, tmp_path / "study"))
    assert len(study.rows) == 2
    # The cluster's closed loops are the ones this process computes.
    for job, target in enumerate("ab"):
        loop = subject.closed_loop(target, steps=200, final_window=100)
        assert study.results()[job] == loop.result
