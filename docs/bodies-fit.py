"""One readout for both targets against one per target (docs/bodies.md, "Why the other bodies
rarely train"). For the generation-0 phenotypes of a screen run, drive the body open-loop with
each target (`mfprc simulate --lissajous`, T = 5 000 steps from rest, as an evaluation's open
loops) and fit the paper's ridge readout (beta = 0.01, no bias, r(t) -> d(t + 1)) on its
reservoir: on target A's data alone, on B's alone, and on both at once, as an evaluation
trains it. Prints the median teacher-forced NRMSE over the phenotypes and both channels.

    target/python-venv/bin/python docs/bodies-fit.py SCREEN_DIR NAME [ROBOT] [COUNT]

SCREEN_DIR/NAME/evaluations.csv is the screen run (docs/bodies-screen.sh); ROBOT the robot file
(omitted: the six-bar); COUNT the phenotypes used (default 32); the environment's FACE, if
set, the face it rests on (`mfprc simulate --face`; default the robot's). Needs numpy (the Python
package's dependency: `bash tests/run.sh` installs it into target/python-venv).
"""
import csv
import os
import statistics
import subprocess
import sys
import tempfile

import numpy as np

BIN = os.environ.get("MFPRC_BIN", "target/release")
BETA = 0.01


def simulate(robot, lissajous, path):
    cmd = [f"{BIN}/mfprc", "simulate", "--steps", "5000", "--lissajous", lissajous, "--out", path]
    if os.environ.get("FACE"):
        cmd += ["--face", os.environ["FACE"]]
    if robot:
        cmd += ["--robot", robot]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(path) as f:
        rows = list(csv.reader(f))
    head = rows[0]
    r_cols = [i for i, c in enumerate(head) if c[0] == "r" and c[1:].isdigit()]
    u_cols = [head.index("u1"), head.index("u2")]
    data = np.array([[float(x) for x in row] for row in rows[1:]], dtype=float)[:, r_cols + u_cols]
    return data[:, :-2], data[:, -2:]


def nrmse(w, r, u):
    e = r[:-1] @ w - u[1:]
    return np.sqrt((e**2).mean(0)) / u[1:].std(0)


def fit(pairs):
    x = np.vstack([r[:-1] for r, _ in pairs])
    y = np.vstack([u[1:] for _, u in pairs])
    return np.linalg.solve(x.T @ x + BETA * np.eye(x.shape[1]), x.T @ y)


def main():
    screen, name = sys.argv[1], sys.argv[2]
    robot = sys.argv[3] if len(sys.argv) > 3 and sys.argv[3] != "-" else None
    count = int(sys.argv[4]) if len(sys.argv) > 4 else 32
    with open(os.path.join(screen, name, "evaluations.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["generation"] == "0"][:count]
    single, joint = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for row in rows:
            data = []
            for channels in ((1, 2), (3, 4)):
                lissajous = ",".join(
                    row[f"{k}{c}"] for c in channels for k in ("a", "omega", "phi", "b")
                )
                data.append(simulate(robot, lissajous, os.path.join(tmp, "run.csv")))
            w = fit(data)
            for r, u in data:
                single.extend(nrmse(fit([(r, u)]), r, u))
                joint.extend(nrmse(w, r, u))
    print(
        f"{name}: {len(rows)} phenotypes, {data[0][0].shape[1]} channels; teacher-forced NRMSE "
        f"median: one readout per target {statistics.median(single):.3f}, "
        f"one for both {statistics.median(joint):.3f}"
    )


if __name__ == "__main__":
    main()
