"""``mfprc.cli``: any ``mfprc`` command from Python (a notebook cell), in a child process
running the CLI compiled into this package, its output shown as it comes, Ctrl-C stopping it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from dataclasses import dataclass
from typing import IO

from ._native import Disconnected, MfprcError, RunCancelled, RunFailed

__all__ = ["CliResult", "cli"]

# The CLI's exit codes (docs/cluster.md) and the exceptions that stand for them.
_EXIT = {3: RunFailed, 4: RunCancelled, 5: Disconnected}


@dataclass(frozen=True)
class CliResult:
    """What a command printed and how it ended."""

    returncode: int
    stdout: str
    stderr: str


def _pump(source: IO[str], sink: IO[str] | None, lines: list[str]) -> None:
    for line in source:
        lines.append(line)
        if sink is not None:
            sink.write(line)
            sink.flush()


def _arg(value: str | int | float | os.PathLike[str]) -> str:
    return str(value) if isinstance(value, (int, float)) else os.fspath(value)


def cli(*args: str | int | float | os.PathLike[str], check: bool = True, echo: bool = True) -> CliResult:
    """Runs ``mfprc ARGS`` (e.g. ``cli("study", "basin", "--grid", "8", "--out", "b")``).

    Args:
        args: the command line after ``mfprc`` (numbers and paths are turned into text).
        check: raise when the command fails.
        echo: show its output (stdout and stderr) as it comes.

    Raises:
        MfprcError: the command failed (exit status 1 or 2), with its ``error:`` line;
            ``RunFailed``, ``RunCancelled`` or ``Disconnected`` for a watched run's end
            (exit statuses 3, 4, 5).
        KeyboardInterrupt: Ctrl-C; the command is stopped first.
    """
    child = subprocess.Popen(
        [sys.executable, "-m", "mfprc", *map(_arg, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    out: list[str] = []
    err: list[str] = []
    pumps = [
        threading.Thread(target=_pump, args=(child.stdout, sys.stdout if echo else None, out)),
        threading.Thread(target=_pump, args=(child.stderr, sys.stderr if echo else None, err)),
    ]
    for p in pumps:
        p.start()
    try:
        code = child.wait()
    except KeyboardInterrupt:
        child.terminate()
        try:
            child.wait(timeout=10)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        raise
    finally:
        for p in pumps:
            p.join()
    result = CliResult(code, "".join(out), "".join(err))
    if check and code != 0:
        text = result.stderr
        message = text[text.index("error: ") + len("error: ") :].strip() if "error: " in text else text.strip()
        raise _EXIT.get(code, MfprcError)(message or f"mfprc exited with status {code}")
    return result
