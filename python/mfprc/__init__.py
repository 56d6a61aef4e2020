"""mfprc: multifunctional physical reservoir computing on a simulated tensegrity robot, from
Python.

The Rust engine (rapier3d physics, the ridge readout, the attractor studies) is compiled into
``mfprc._native``; this package gives it numpy arrays, pandas DataFrames and Python
exceptions. Every result has the bits the ``mfprc`` command computes for the same inputs.

- :class:`Robot`: the robot, driven by a ``(T, 2)`` array of motor commands.
- :func:`evaluate`: the whole MF-PRC procedure on a phenotype (``mfprc reproduce``).
- :class:`Subject`: a trained system and its closed loops (``mfprc study``).
- :func:`load_run`, :func:`load_study`: an evolution's or a study's folder as DataFrames.
- :class:`Client`: a coordinator: submit, watch, list, cancel, export.
- :func:`cli`: any ``mfprc`` command (the package also installs the ``mfprc`` command).

Errors are :class:`MfprcError` with the CLI's message; Ctrl-C interrupts any long call.
"""

from ._native import Disconnected, MfprcError, RunCancelled, RunFailed, evaluator_id, version
from .cli import CliResult, cli
from .client import Client, Event
from .engine import (
    ClosedLoop,
    Robot,
    Simulation,
    SimulationDiverged,
    Subject,
    evaluate,
    target_signal,
)
from .results import RunResults, StudyResults, load_run, load_study

__version__ = version()

__all__ = [
    "CliResult",
    "Client",
    "ClosedLoop",
    "Disconnected",
    "Event",
    "MfprcError",
    "Robot",
    "RunCancelled",
    "RunFailed",
    "RunResults",
    "Simulation",
    "SimulationDiverged",
    "StudyResults",
    "Subject",
    "cli",
    "evaluate",
    "evaluator_id",
    "load_run",
    "load_study",
    "target_signal",
    "version",
]
