"""docs/python.md's worked example runs as written (at toy lengths) and draws its figures;
the package's `mfprc` command line answers."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import mfprc


def test_the_worked_example_draws_its_figures(repo: Path, tmp_path: Path) -> None:
    env = dict(os.environ, MFPRC_EXAMPLE_QUICK="1", MFPRC_EXAMPLE_OUT=str(tmp_path))
    done = subprocess.run(
        [sys.executable, str(repo / "docs" / "python-example.py")],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    for name in ("closed-loops", "com-paths", "basin"):
        figure = tmp_path / f"python-{name}.png"
        assert figure.stat().st_size > 10_000, name
    assert "closed loop A:" in done.stdout and "basin study: 9 closed loops" in done.stdout
    assert len(mfprc.load_study(tmp_path / "python-basin-study").rows) == 9


def test_the_packaged_command_line(tmp_path: Path) -> None:
    out = tmp_path / "sim.csv"
    done = mfprc.cli("simulate", "--steps", "50", "--out", out, echo=False)
    assert done.returncode == 0 and "control steps      50" in done.stdout
    assert len(out.read_text().splitlines()) == 51
    with pytest.raises(mfprc.MfprcError, match="--target must be a or b"):
        mfprc.cli("simulate", "--steps", "5", "--target", "c", "--out", out, echo=False)
    usage = mfprc.cli("--help", echo=False)
    assert "simulate" in usage.stdout and "study" in usage.stdout
