"""The Rust engine from Python: the robot, the MF-PRC evaluation and trained subjects.

Every call runs the same library functions as the ``mfprc`` command, so the numbers are the
CLI's bit for bit; long calls release the GIL and stop on Ctrl-C (``KeyboardInterrupt``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from . import _native
from ._native import MfprcError

__all__ = [
    "ClosedLoop",
    "Phenotype",
    "Robot",
    "Simulation",
    "SimulationDiverged",
    "Subject",
    "evaluate",
    "target_signal",
]

PathLike = Union[str, "os.PathLike[str]"]
#: A phenotype: ``None`` (the paper's Table 1), a JSON file (``phenotypes/*.json``), a dict
#: ``{"a": [4], "omega": [4], "phi": [4], "b": [4]}``, or the 16 genes in that order.
Phenotype = Union[None, PathLike, Mapping[str, Sequence[float]], Sequence[float], npt.NDArray[np.float64]]
#: An evaluation config: ``None`` (the paper's procedure), a TOML file of ``EvalConfig``
#: fields (as ``mfprc reproduce --config``), or a dict of them.
Config = Union[None, PathLike, Mapping[str, Any]]


class SimulationDiverged(MfprcError):
    """The simulation diverged; ``simulation`` holds the steps before it."""

    def __init__(self, message: str, simulation: "Simulation") -> None:
        super().__init__(message)
        self.simulation = simulation


@dataclass(frozen=True)
class Simulation:
    """What ``Robot.simulate`` recorded, one row per control step, in ``mfprc simulate``'s
    order: the state *before* the command of that row acts.

    Attributes:
        step: the robot's control step of each row (its clock; 0 for a fresh robot).
        time: ``step`` times the control period, seconds.
        u: the commands applied, ``(T, 2)``.
        r: the reservoir measurements ``r1..r48``, ``(T, 48)``: the 24 tendon lengths, then
            their rates.
        com: the centre of mass, ``(T, 3)``, metres (z up).
        touch: which of the 12 nodes touch the floor, ``(T, 12)`` booleans.
        face: the bottom face over the trailing 100 steps of this call (1..20; 0 when the
            three lowest nodes are not a face), ``(T,)``.
    """

    step: npt.NDArray[np.uint64]
    time: npt.NDArray[np.float64]
    u: npt.NDArray[np.float64]
    r: npt.NDArray[np.float64]
    com: npt.NDArray[np.float64]
    touch: npt.NDArray[np.bool_]
    face: npt.NDArray[np.uint8]

    def __getitem__(self, key: str) -> Any:
        """``sim["r"]`` is ``sim.r``: the fields as keys too."""
        if key not in self.__dataclass_fields__:
            raise KeyError(key)
        return getattr(self, key)

    def keys(self) -> list[str]:
        """The field names."""
        return list(self.__dataclass_fields__)

    def __len__(self) -> int:
        return len(self.step)


class Robot:
    """The six-bar tensegrity robot, simulated live in rapier3d.

    Build it with :meth:`default` or :meth:`from_file`; it starts at rest on its spec's face
    (or ``face``). :meth:`simulate` drives it on from where it is, so calls continue one
    another, and :meth:`snapshot` / :meth:`restore` keep and recall a state bit for bit.
    """

    def __init__(self, native: _native.Robot) -> None:
        self._native = native

    @classmethod
    def default(cls, face: int | None = None) -> "Robot":
        """The built-in robot (``robots/default.toml``: the paper's Table 2), at rest on
        ``face`` (1..20; default the spec's)."""
        return cls(_native.Robot.resting(None, face))

    @classmethod
    def from_file(cls, path: PathLike, face: int | None = None) -> "Robot":
        """The robot of a robot file (TOML, as ``mfprc simulate --robot``), at rest.

        Raises:
            MfprcError: the file cannot be read or names a bad field (the CLI's message,
                e.g. ``in robots/bad.toml: ...``).
        """
        return cls(_native.Robot.resting(os.fspath(path), face))

    def simulate(self, u: npt.ArrayLike) -> Simulation:
        """Drives the robot with the motor commands ``u`` (a ``(T, 2)`` array, one row per
        10 ms control step) from its current state.

        Raises:
            MfprcError: ``u`` is not ``(T, 2)`` or not finite.
            SimulationDiverged: the physics diverged; its ``simulation`` has the steps before.
        """
        commands = np.ascontiguousarray(np.asarray(u, dtype=np.float64))
        if commands.ndim != 2:
            raise MfprcError(f"u: expected a (T, 2) array of motor commands, got {commands.ndim} dimensions")
        out = _native.Robot.simulate(self._native, commands)
        diverged = out.pop("diverged")
        sim = Simulation(**out)
        if diverged is not None:
            raise SimulationDiverged(f"the simulation diverged: {diverged}", sim)
        return sim

    def snapshot(self) -> bytes:
        """The robot's whole dynamic state; :meth:`restore` continues from it bit for bit."""
        return self._native.snapshot()

    def restore(self, state: bytes) -> None:
        """Puts the robot back in a state :meth:`snapshot` returned.

        Raises:
            MfprcError: the bytes are not a snapshot.
        """
        self._native.restore(state)

    @property
    def control_step(self) -> int:
        """Control steps taken since the robot was built."""
        return self._native.control_step

    @property
    def control_period(self) -> float:
        """Seconds per control step (0.01)."""
        return self._native.control_period

    @property
    def spec_toml(self) -> str:
        """The robot's spec as a robot file (TOML)."""
        return self._native.spec_toml

    def __repr__(self) -> str:
        return f"Robot(control_step={self.control_step})"


def _phenotype_arg(phenotype: Phenotype) -> Any:
    if isinstance(phenotype, os.PathLike):
        return os.fspath(phenotype)
    if isinstance(phenotype, np.ndarray):
        return [float(x) for x in phenotype.ravel()]
    if isinstance(phenotype, Mapping):
        return {k: [float(x) for x in v] for k, v in phenotype.items()}
    return phenotype


def _config_arg(config: Config) -> Any:
    if isinstance(config, os.PathLike):
        return os.fspath(config)
    if isinstance(config, Mapping):
        return dict(config)
    return config


def target_signal(target: str, steps: int, start: int = 0, phenotype: Phenotype = None) -> npt.NDArray[np.float64]:
    """The Lissajous target ``d_A`` (``target="a"``) or ``d_B`` of a phenotype (default the
    paper's Table 1) at control steps ``start .. start + steps``, ``(steps, 2)``: what the
    open loops drive the robot with, and ``mfprc simulate --target`` too."""
    return _native.target_signal(target, steps, start, _phenotype_arg(phenotype))


def evaluate(
    phenotype: Phenotype = None,
    config: Config = None,
    *,
    steps: int | None = None,
    robot: PathLike | None = None,
    threads: int = 1,
    plan: PathLike | None = None,
    genes: Sequence[float] | None = None,
) -> dict[str, Any]:
    """Runs the whole MF-PRC procedure on a phenotype, as ``mfprc reproduce`` does: the open
    loops A and B, the ridge readout, both closed loops, the three objectives; or a training
    plan (``plan``, as ``mfprc reproduce --plan``), on any body.

    Args:
        phenotype: the targets (default the paper's Table 1).
        config: the procedure (default the paper's).
        steps: shorten both T and Tc to this many control steps (``--steps``).
        robot: a robot file in place of the config's robot (``--robot``): the six-bar's, or
            a structure's (``robots/prism3.toml``), whose procedure then runs on that body.
        threads: 2 runs targets A and B side by side (the same bits, about half the wall
            time on two free cores; Ctrl-C then stops at the next stage).
        plan: a training plan's TOML file (``plans/*.toml``) in place of the paper's
            procedure; its free targets take ``genes``, or the phenotype's 16 genes when it
            has two.
        genes: the plan's free targets' genes, in plan order.

    Returns:
        ``reproduce``'s ``summary.json`` ``evaluation`` (fitness, per-simulation
        diagnostics, readout, classes, failure; a plan's segments and checks), with
        ``objectives`` added: ``[F1, F2, F3]``.

    Raises:
        MfprcError: a bad phenotype or config, with the field named. A diverged simulation
            is not an error: it gives the worst objectives and a recorded failure.
    """
    objectives, evaluation = _native.evaluate(
        _phenotype_arg(phenotype),
        _config_arg(config),
        steps,
        None if robot is None else os.fspath(robot),
        threads,
        None if plan is None else os.fspath(plan),
        None if genes is None else [float(g) for g in genes],
    )
    evaluation["objectives"] = objectives
    return evaluation


@dataclass(frozen=True)
class ClosedLoop:
    """One closed loop of a trained subject, as a study runs it.

    Attributes:
        label: the attractor label a study groups by (``A``, ``B``, ``other@10``, ...).
        cls: the class among the targets (``A``, ``B``, ``other``, ``diverged``).
        strict_cls: the class by the strict rule, each output channel's error under the
            threshold (``None`` when not classified). ``result["classification"]["error_a"]
            ["channels"]`` holds each channel alone: its error at its own best shift, its
            range and the target's.
        result: the whole result as ``study.json`` records it (errors, faces, distance, speed,
            extrema of y1, the final outputs, ...).
        y: the readout outputs of every closed-loop step, ``(n, 2)``.
        u: the commands applied (``y`` clipped where clipping applied), ``(n, 2)``.
        com: the centre of mass before each step, ``(n, 3)``.
        rerun: whether the loop diverged raw and these steps are its clipped rerun.
    """

    label: str
    cls: str
    result: dict[str, Any] = field(repr=False)
    y: npt.NDArray[np.float64] = field(repr=False)
    u: npt.NDArray[np.float64] = field(repr=False)
    com: npt.NDArray[np.float64] = field(repr=False)
    rerun: bool = False
    strict_cls: str | None = None


def _initial(initial: str | int | Mapping[str, Any]) -> dict[str, Any]:
    if isinstance(initial, str):
        target = initial.upper()
        if target not in ("A", "B"):
            raise MfprcError(f"initial: give \"a\", \"b\", a face 1..20 or a dict, got `{initial}`")
        return {"kind": "trained", "target": target}
    if isinstance(initial, int):
        return {"kind": "rest", "face": initial}
    return dict(initial)


class Subject:
    """A trained MF-PRC system: a phenotype, its procedure, the readout ``W`` and the trained
    states ``s_A^I``, ``s_B^I`` (what ``mfprc study`` trains and writes as ``subject.subject``).
    """

    def __init__(self, native: _native.Subject) -> None:
        self._native = native
        self._info: dict[str, Any] | None = None

    @classmethod
    def train(
        cls,
        phenotype: Phenotype = None,
        config: Config = None,
        *,
        steps: int | None = None,
        robot: PathLike | None = None,
        source: str | None = None,
        threads: int = 1,
        plan: PathLike | None = None,
        genes: Sequence[float] | None = None,
    ) -> "Subject":
        """Trains a phenotype: the two open loops and the ridge readout, the same ``W`` bits
        as :func:`evaluate` (``steps`` is ``mfprc study --train-steps``); or a training plan's
        segments (``plan`` and ``genes`` as in :func:`evaluate`). ``source`` names it
        (default ``table2`` for Table 1, else the file or ``python``)."""
        return cls(
            _native.Subject.train(
                _phenotype_arg(phenotype),
                _config_arg(config),
                steps,
                None if robot is None else os.fspath(robot),
                source,
                threads,
                None if plan is None else os.fspath(plan),
                None if genes is None else [float(g) for g in genes],
            )
        )

    @classmethod
    def load(cls, path: PathLike) -> "Subject":
        """A subject from a ``.subject`` file (a study folder's ``subject.subject``).

        Raises:
            MfprcError: the file cannot be read or is not a subject of this build's format.
        """
        return cls(_native.Subject.load(os.fspath(path)))

    @classmethod
    def from_bytes(cls, data: bytes) -> "Subject":
        """A subject from the bytes :meth:`to_bytes` gave."""
        return cls(_native.Subject.from_bytes(data))

    def to_bytes(self) -> bytes:
        """The subject's bytes (a ``.subject`` file); their SHA-256 is :attr:`sha256`."""
        return self._native.to_bytes()

    def save(self, path: PathLike) -> Path:
        """Writes the subject to a ``.subject`` file (``mfprc study --subject FILE`` reads it)."""
        out = Path(path)
        out.write_bytes(self.to_bytes())
        return out

    @property
    def sha256(self) -> str:
        """The subject's id: the SHA-256 of its bytes, as studies and the cluster name it."""
        return self._native.sha256

    @property
    def info(self) -> dict[str, Any]:
        """What the subject is: ``source``, ``phenotype``, ``config``, ``weights`` (``W``,
        ``(2, 48)`` on the six-bar, ``(2, 2C)`` on a structure of ``C`` cables), ``bias``, ``initial_bottom_faces``, ``teacher_forced_nrmse``,
        ``target_names``."""
        if self._info is None:
            self._info = self._native.describe()
        return self._info

    @property
    def weights(self) -> npt.NDArray[np.float64]:
        """The readout ``W``: ``(2, 48)`` on the six-bar, ``(2, 2C)`` on a structure of ``C``
        cables."""
        weights: npt.NDArray[np.float64] = self.info["weights"]
        return weights

    def closed_loop(
        self,
        initial: str | int | Mapping[str, Any] = "a",
        steps: int = 80_000,
        **spec: Any,
    ) -> ClosedLoop:
        """Runs one closed loop ``y(t) = W r(t - 1)`` fed back as the motor commands, as the
        studies run their jobs.

        Args:
            initial: ``"a"`` / ``"b"`` (the trained states ``s_A^I`` / ``s_B^I``), a face
                1..20 (the robot at rest on it), or a dict in a study job's form, e.g.
                ``{"kind": "drive", "p": 0.5, "q": 0.5, "face": 3, "steps": 20000}``.
            steps: closed-loop control steps.
            **spec: any other field of a study's closed-loop job: ``final_window``,
                ``clipping`` (``{"mode": "always", "min": 0.2, "max": 2.0}``), ``stiffness``
                (``{"passive": ..., "actuator": ...}``), ``pushes``, ``early_stop``, ...

        Raises:
            MfprcError: an unknown or invalid field, named.
        """
        job = {"initial": _initial(initial), "steps": steps, **spec}
        out = self._native.closed_loop(job)
        return ClosedLoop(
            label=out["label"],
            cls=out["result"]["classification"]["class"],
            result=out["result"],
            strict_cls=(out["result"]["classification"] or {}).get("strict_class"),
            y=out["y"],
            u=out["u"],
            com=out["com"],
            rerun=out["rerun"],
        )

    def __repr__(self) -> str:
        return f"Subject({self.info['source']!r}, sha256={self.sha256[:12]}...)"
