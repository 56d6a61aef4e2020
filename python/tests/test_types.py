"""The package's type hints hold: mypy --strict on python/mfprc (the extension's own hints are
python/mfprc/_native.pyi)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_mypy_strict_passes(repo: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--ignore-missing-imports", "--no-incremental", str(repo / "python" / "mfprc")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
