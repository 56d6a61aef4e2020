"""Loaders of the folders mfprc writes: an evolution (``mfprc evolve``, ``mfprc export``) and a
study (``mfprc study``, or ``mfprc export`` of a study run), as pandas DataFrames.

The files are read as the CLI wrote them; nothing is recomputed. Floats are parsed with
pandas' round-trip parser, so a value in a DataFrame has the bits the Rust engine wrote.
"""

from __future__ import annotations

import json
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ._native import MfprcError

__all__ = ["RunResults", "StudyResults", "load_run", "load_study"]


# pandas 3 parses floats exactly by default (and deprecates the option); before it, only the
# "round_trip" parser keeps every double's bits.
_EXACT: dict[str, Any] = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}


def _csv(path: Path) -> pd.DataFrame:
    # Only an empty field is missing (NaN): a label such as "None" or "NA" stays text.
    frame: pd.DataFrame = pd.read_csv(path, keep_default_na=False, na_values=[""], **_EXACT)
    return frame


def _folder(path: str | os.PathLike[str], needs: str, what: str) -> Path:
    folder = Path(path)
    if not folder.is_dir():
        raise MfprcError(f"{folder} is not a folder (expected {what})")
    if not (folder / needs).is_file():
        raise MfprcError(f"{folder} has no {needs}: it is not {what}")
    return folder


@dataclass
class RunResults:
    """An evolution's results folder.

    Attributes:
        folder: the folder read.
        front: ``front.csv``, the final Pareto front (one row per candidate: id, rank,
            crowding, the objectives, the attractor classes and the genes).
        population: ``population.csv``, the final population, the same columns.
        evaluations: ``evaluations.csv``, every evaluation of the run in order (generation,
            cached, worker, duration, failure, objectives, classes, genes). Its ``failure``
            is the recorded text from ``results.json`` (the CSV writes its quotes and commas
            as ``;``), missing where the evaluation did not fail.
        history: one row per generation from ``results.json`` (evaluations, failures,
            hypervolume, and min/mean/max of each objective as ``NAME_min`` ...).
        results: ``results.json`` as a dict (``mfprc show --json``'s form: the run's summary,
            its spec, front, population and evaluations).
    """

    folder: Path
    front: pd.DataFrame
    population: pd.DataFrame
    evaluations: pd.DataFrame
    history: pd.DataFrame
    results: dict[str, Any] = field(repr=False)

    @property
    def objective_names(self) -> list[str]:
        """The objectives' column names, in the run's order."""
        return list(self.results.get("objective_names", []))

    @property
    def spec_toml(self) -> str:
        """The run spec as submitted (TOML text)."""
        return str(self.results.get("spec_toml", ""))


def _history(results: dict[str, Any]) -> pd.DataFrame:
    names = results.get("objective_names", [])
    rows = []
    for h in results.get("history", []):
        row = {k: v for k, v in h.items() if k != "objectives"}
        for name, stats in zip(names, h.get("objectives", [])):
            for stat, value in stats.items():
                row[f"{name}_{stat}"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def load_run(path: str | os.PathLike[str]) -> RunResults:
    """Reads an evolution's folder (``mfprc evolve --out DIR`` or ``mfprc export RUN --out DIR``).

    Raises:
        MfprcError: the folder is missing, or is not an evolution's (no ``results.json``,
            or a study's).
    """
    folder = _folder(path, "results.json", "an evolution's results folder")
    results = json.loads((folder / "results.json").read_text())
    if not (folder / "front.csv").is_file():
        raise MfprcError(f"{folder} has no front.csv: it is not an evolution's results folder")
    evaluations = _csv(folder / "evaluations.csv")
    stored = results.get("evaluations", [])
    if "failure" in evaluations and [e.get("candidate_id") for e in stored] == list(evaluations["candidate_id"]):
        evaluations["failure"] = pd.Series([e.get("failure") for e in stored], dtype=object)
    return RunResults(
        folder=folder,
        front=_csv(folder / "front.csv"),
        population=_csv(folder / "population.csv"),
        evaluations=evaluations,
        history=_history(results),
        results=results,
    )


@dataclass
class StudyResults:
    """A study's folder.

    Attributes:
        folder: the folder read.
        kind: the study kind (``faces``, ``basin``, ...), from ``study.toml``.
        rows: ``study.csv``, one row per closed loop (its initial condition, class,
            ``attractor`` label, errors, faces, distance, speed, ...).
        tables: every CSV of the folder by file stem (``rows`` is ``tables["study"]``;
            ``tails``: the final outputs of each job; ``jobs``: who ran each job; kinds add
            their own, e.g. ``trace`` with ``trace_every``).
        spec: ``study.toml`` as a dict (the study as submitted, with its subject's SHA-256).
        summary: ``study.json`` as a dict (its timing, and each job's whole result under
            ``rows``).
    """

    folder: Path
    kind: str
    rows: pd.DataFrame
    tables: dict[str, pd.DataFrame]
    spec: dict[str, Any] = field(repr=False)
    summary: dict[str, Any] = field(repr=False)

    @property
    def subject_sha256(self) -> str:
        """The SHA-256 of the subject the study ran on."""
        return str(self.spec.get("subject", ""))

    @property
    def subject_path(self) -> Path | None:
        """The subject file the study wrote beside its results (``mfprc.Subject.load``)."""
        path = self.folder / "subject.subject"
        return path if path.is_file() else None

    @property
    def traces(self) -> pd.DataFrame | None:
        """``traces.csv``: each job's decimated trace (a study run with ``--trace-every``, and
        ``persistence`` and ``switch`` by default), or None when the study kept none."""
        return self.tables.get("traces")

    def results(self) -> list[dict[str, Any]]:
        """Each job's whole closed-loop result (``study.json``'s rows), in job order."""
        return [row["result"] for row in self.summary.get("rows", [])]


def load_study(path: str | os.PathLike[str]) -> StudyResults:
    """Reads a study's folder (``mfprc study KIND --out DIR``, or one level of it).

    Raises:
        MfprcError: the folder is missing or is not a study's (no ``study.csv``).
    """
    folder = _folder(path, "study.csv", "a study's folder")
    tables = {p.stem: _csv(p) for p in sorted(folder.glob("*.csv"))}
    spec: dict[str, Any] = {}
    if (folder / "study.toml").is_file():
        spec = tomllib.loads((folder / "study.toml").read_text())
    summary: dict[str, Any] = {}
    if (folder / "study.json").is_file():
        summary = json.loads((folder / "study.json").read_text())
    kind = str(spec.get("study", {}).get("kind", ""))
    return StudyResults(
        folder=folder,
        kind=kind,
        rows=tables["study"],
        tables=tables,
        spec=spec,
        summary=summary,
    )
