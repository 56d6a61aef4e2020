"""The engine from Python has the CLI's bits: `Robot.simulate` against `mfprc simulate`,
`evaluate` against `mfprc reproduce`, `Subject` against `mfprc study`; errors carry the
CLI's messages; Ctrl-C stops a long call."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mfprc
from conftest import REPO
from conftest import mfprc as run_mfprc

STEPS = 400


def test_simulate_has_the_bits_of_mfprc_simulate(tmp_path: Path) -> None:
    out = tmp_path / "sim.csv"
    run_mfprc("simulate", "--target", "a", "--steps", STEPS, "--window", 100, "--out", out)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == STEPS
    cli = lambda *cols: np.array([[float(r[c]) for c in cols] for r in rows])  # noqa: E731

    robot = mfprc.Robot.default()
    u = mfprc.target_signal("a", STEPS)
    sim = robot.simulate(u)
    assert sim.r.shape == (STEPS, 48) and sim["r"] is sim.r
    # Bit for bit: the CSV holds shortest round-trip decimals, float() reads them exactly.
    np.testing.assert_array_equal(sim.u, cli("u1", "u2"))
    np.testing.assert_array_equal(sim.com, cli("com_x", "com_y", "com_z"))
    np.testing.assert_array_equal(sim.r, cli(*[f"r{k}" for k in range(1, 49)]))
    np.testing.assert_array_equal(sim.face, [int(r["bottom_face"]) for r in rows])
    masks = (sim.touch * (1 << np.arange(12))).sum(axis=1)
    np.testing.assert_array_equal(masks, [int(r["touch_mask"]) for r in rows])
    np.testing.assert_array_equal(sim.step, np.arange(STEPS))
    assert robot.control_step == STEPS


def test_a_snapshot_continues_bit_for_bit() -> None:
    robot = mfprc.Robot.default(face=5)
    u = mfprc.target_signal("b", 300)
    robot.simulate(u[:200])
    state = robot.snapshot()
    first = robot.simulate(u[200:])
    robot.restore(state)
    assert robot.control_step == 200
    again = robot.simulate(u[200:])
    np.testing.assert_array_equal(first.r, again.r)
    np.testing.assert_array_equal(first.com, again.com)
    np.testing.assert_array_equal(again.step, np.arange(200, 300))
    with pytest.raises(mfprc.MfprcError, match="invalid robot snapshot"):
        robot.restore(b"not a snapshot")


def test_evaluate_has_the_bits_of_mfprc_reproduce(tmp_path: Path) -> None:
    run_mfprc("reproduce", "--steps", 300, "--threads", 1, "--out", tmp_path / "rep")
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    evaluation = mfprc.evaluate(steps=300)
    objectives = evaluation.pop("objectives")
    assert evaluation == summary["evaluation"]
    # Each closed loop's error judged per channel, and its strict class.
    for loop in evaluation["closed_loop"]:
        if loop["reconstruction"] is not None:
            channels = loop["reconstruction"]["channels"]
            assert len(channels) == 2 and all(c["target_range"] > 0 for c in channels)
            # Each channel at its own best shift is never worse than at the mean's (but for rounding).
            per_channel = loop["reconstruction"]["per_channel"]
            assert all(c["error"] <= e + 1e-9 for c, e in zip(channels, per_channel))
        if loop["classification"] is not None:
            assert loop["classification"]["strict_class"] in ("a", "b", "fixed_point", "periodic", "other")
    fitness = summary["evaluation"]["fitness"]
    assert objectives == [fitness["locomotion"], fitness["behavior_difference"], fitness["reconstruction"]]
    # Side by side: the same bits.
    both = mfprc.evaluate(steps=300, threads=2)
    both.pop("objectives")
    assert both == summary["evaluation"]
    # Another body's procedure, as `mfprc reproduce --robot` runs it.
    prism4 = REPO / "robots" / "prism4.toml"
    run_mfprc("reproduce", "--robot", prism4, "--steps", 300, "--out", tmp_path / "p4")
    prism = json.loads((tmp_path / "p4" / "summary.json").read_text())
    evaluation = mfprc.evaluate(steps=300, robot=prism4)
    evaluation.pop("objectives")
    assert evaluation == prism["evaluation"]
    assert len(evaluation["readout"]["readout"]["weights"][0]) == 24


def test_a_subject_and_its_closed_loops_are_the_studys(tmp_path: Path) -> None:
    out = tmp_path / "faces"
    run_mfprc(
        "study", "faces", "--train-steps", 300, "--steps", 300, "--final-window", 100, "--out", out,
    )
    study = mfprc.load_study(out)
    assert study.kind == "faces" and len(study.rows) == 20
    stored = mfprc.Subject.load(study.subject_path)
    trained = mfprc.Subject.train(steps=300)
    assert stored.sha256 == trained.sha256 == study.subject_sha256
    assert stored.to_bytes() == trained.to_bytes()
    assert stored.weights.shape == (2, 48)
    for job in (0, 7, 19):
        expected = study.results()[job]
        face = expected["initial"]["face"]
        loop = trained.closed_loop(face, steps=300, final_window=100)
        assert loop.result == expected
        assert loop.label == study.rows["attractor"][job]
        assert loop.y.shape == (300, 2) and loop.com.shape == (300, 3)
        # The last outputs are the study's tail.
        np.testing.assert_array_equal(loop.y[-len(expected["tail"]):], np.array(expected["tail"]))
    a = trained.closed_loop("a", steps=200)
    assert a.cls in ("A", "B", "other", "diverged")
    # Each channel judged alone, and the strict class beside the paper's.
    judged = trained.closed_loop("a", steps=300, final_window=100, strict_classes=True)
    errors = judged.result["classification"]["error_a"]
    assert len(errors["channels"]) == 2 and errors["channels"][1]["target_range"] > 0
    assert judged.cls == judged.strict_cls == judged.result["classification"]["strict_class"]
    assert mfprc.Subject.from_bytes(trained.to_bytes()).sha256 == trained.sha256


def test_a_structures_subject_and_its_closed_loops_are_the_studys(tmp_path: Path) -> None:
    # Another body's subject: the square prism's, trained as `mfprc study --robot` trains it.
    prism4 = REPO / "robots" / "prism4.toml"
    out = tmp_path / "prism-faces"
    run_mfprc(
        "study", "faces", "--robot", prism4, "--train-steps", 300, "--steps", 300, "--out", out,
    )
    study = mfprc.load_study(out)
    assert len(study.rows) == 12
    trained = mfprc.Subject.train(steps=300, robot=prism4)
    assert trained.sha256 == study.subject_sha256
    assert trained.weights.shape == (2, 24)
    expected = study.results()[11]
    loop = trained.closed_loop(12, steps=300)
    assert loop.result == expected
    with pytest.raises(mfprc.MfprcError, match="1..=12, got 13"):
        trained.closed_loop(13, steps=10)


def test_a_training_plan_runs_on_any_body_as_mfprc_reproduce_runs_it(tmp_path: Path) -> None:
    # The paper's plan on the six-bar and on the square prism: `evaluate(plan=)` is
    # `mfprc reproduce --plan`'s evaluation, and `Subject.train(plan=)` its readout.
    plan = REPO / "plans" / "paper.toml"
    for robot, channels in ((None, 48), (REPO / "robots" / "prism4.toml", 24)):
        out = tmp_path / f"plan-{channels}"
        args = ["reproduce", "--plan", plan, "--steps", 300, "--out", out]
        if robot is not None:
            args += ["--robot", robot]
        run_mfprc(*args)
        summary = json.loads((out / "summary.json").read_text())
        evaluation = mfprc.evaluate(steps=300, robot=robot, plan=plan)
        objectives = evaluation.pop("objectives")
        assert evaluation == summary["evaluation"]
        assert len(objectives) == 3
        assert len(evaluation["readout"]["readout"]["weights"][0]) == channels
        subject = mfprc.Subject.train(steps=300, robot=robot, plan=plan)
        assert subject.weights.shape == (2, channels)
        np.testing.assert_array_equal(
            subject.weights, np.array(evaluation["readout"]["readout"]["weights"])
        )
    with pytest.raises(mfprc.MfprcError, match="genes"):
        mfprc.evaluate(steps=100, plan=plan, genes=[0.5] * 3)


def cli_error(*args: str | Path) -> str:
    done = run_mfprc(*args, check=False)
    assert done.returncode == 1, done.stderr
    # The message may span lines (a TOML error shows the line it is about).
    assert "error: " in done.stderr, done.stderr
    return done.stderr[done.stderr.index("error: ") + len("error: ") :].rstrip("\n")


def test_errors_carry_the_clis_messages(tmp_path: Path, repo: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text((repo / "robots" / "default.toml").read_text().replace("[passive]", "[passive]\nspring = 1.0", 1))
    expected = cli_error("simulate", "--robot", bad, "--steps", "10", "--out", tmp_path / "x.csv")
    with pytest.raises(mfprc.MfprcError) as e:
        mfprc.Robot.from_file(bad)
    assert str(e.value) == expected
    assert "spring" in str(e.value)

    config = tmp_path / "config.toml"
    config.write_text("open_loop_steps = 0\n")
    expected = cli_error("reproduce", "--config", config, "--out", tmp_path / "r")
    with pytest.raises(mfprc.MfprcError) as e:
        mfprc.evaluate(config=config)
    assert str(e.value) == expected and "open_loop_steps" in expected

    with pytest.raises(mfprc.MfprcError, match="phenotype"):
        mfprc.evaluate(phenotype=[0.1] * 15)
    with pytest.raises(mfprc.MfprcError, match="unknown field `stepz`"):
        mfprc.Subject.train(steps=50).closed_loop("a", steps=10, stepz=3)
    with pytest.raises(mfprc.MfprcError, match="u: expected a"):
        mfprc.Robot.default().simulate(np.zeros((10, 3)))
    with pytest.raises(mfprc.MfprcError, match="not finite"):
        mfprc.Robot.default().simulate(np.full((10, 2), np.nan))
    with pytest.raises(mfprc.MfprcError, match="No such file"):
        mfprc.Subject.load(tmp_path / "missing.subject")


# Python turns SIGINT into KeyboardInterrupt only if SIGINT was not ignored when it started (a
# background job's is): the handler a terminal or notebook session has is set explicitly.
INTERRUPTED = """
import signal, threading, os, time, mfprc
signal.signal(signal.SIGINT, signal.default_int_handler)
robot = mfprc.Robot.default()
u = mfprc.target_signal("a", 2_000_000)
threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
started = time.monotonic()
try:
    {call}
except KeyboardInterrupt:
    print("interrupted after", time.monotonic() - started)
"""


@pytest.mark.parametrize("call", ["robot.simulate(u)", "mfprc.evaluate(steps=100000)"])
def test_ctrl_c_interrupts_a_long_call(call: str) -> None:
    done = subprocess.run(
        [sys.executable, "-c", INTERRUPTED.format(call=call)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    words = done.stdout.split()
    assert words[:2] == ["interrupted", "after"], done.stdout + done.stderr
    # The whole call would take tens of seconds; it stops within a few polls of the signal.
    assert float(words[2]) < 5.0
