"""docs/python.md's worked example, as a script: every figure in that page is drawn by this
code (`python docs/python-example.py` from the repository, in the environment of the README's
`pip install`; add `matplotlib`). A notebook runs the same cells.

It works from the repository's root, so the subject is named as a user gives it. The basin
study goes to results/python-basin-study (not committed). MFPRC_EXAMPLE_QUICK=1 runs it at
toy lengths (what python/tests runs), and MFPRC_EXAMPLE_OUT=DIR writes the figures and the
study there instead.
"""

import os
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import mfprc  # noqa: E402

QUICK = os.environ.get("MFPRC_EXAMPLE_QUICK") == "1"
ASKED = os.environ.get("MFPRC_EXAMPLE_OUT")
ASKED = Path(ASKED).resolve() if ASKED else None
os.chdir(Path(__file__).resolve().parents[1])
OUT = ASKED or Path("docs/figures")
STUDY = (ASKED or Path("results")) / "python-basin-study"
OUT.mkdir(parents=True, exist_ok=True)
PAIR = "phenotypes/evolved-p64g20-s1-c1082.json"

# Lengths: the paper's T = 20 000 training steps and 80 000 closed-loop steps.
TRAIN = 500 if QUICK else 20_000
LOOP = 1_000 if QUICK else 80_000
WINDOW = 200 if QUICK else 5_000
COLOURS = {"a": "tab:blue", "b": "tab:orange"}

# 1. Train the shipped pair: two open loops driven by d_A and d_B, one ridge readout W.
started = time.perf_counter()
subject = mfprc.Subject.train(PAIR, steps=TRAIN, threads=2)
print(f"trained {subject.info['source']} in {time.perf_counter() - started:.1f} s: W {subject.weights.shape}")

# 2. Its closed loops y(t) = W r(t - 1) from the trained states s_A^I and s_B^I.
loops = {}
for target in "ab":
    started = time.perf_counter()
    loops[target] = subject.closed_loop(target, steps=LOOP, final_window=WINDOW)
    r = loops[target].result
    print(
        f"closed loop {target.upper()}: {loops[target].label}, "
        f"speed {r['speed']:.3f} m/s over the final {WINDOW} steps, "
        f"{time.perf_counter() - started:.1f} s"
    )

# Figure: y(t) against the target it was trained on, over the final 3 s. The closed loop keeps
# the open loop's clock, so its step k is at time T + k; the paper's error allows a phase shift.
fig, axes = plt.subplots(2, 2, figsize=(10, 5), sharex=True, constrained_layout=True)
shown = 300
for row, target in enumerate("ab"):
    loop = loops[target]
    d = mfprc.target_signal(target, LOOP, start=TRAIN, phenotype=PAIR)
    t = (TRAIN + np.arange(LOOP))[-shown:] * 0.01
    for channel in range(2):
        ax = axes[row, channel]
        ax.plot(t, d[-shown:, channel], color="0.6", lw=2, label=f"d_{target.upper()}")
        ax.plot(t, loop.y[-shown:, channel], color=COLOURS[target], lw=1, label="y")
        ax.set_title(f"closed loop from s_{target.upper()}^I: y{channel + 1} ({loop.label})", fontsize=9)
        ax.legend(fontsize=8, loc="upper right")
for ax in axes[1]:
    ax.set_xlabel("time (s)")
fig.savefig(OUT / "python-closed-loops.png", dpi=110)

# Figure: the centre of mass seen from above over the whole closed loop.
fig, ax = plt.subplots(figsize=(5, 5), constrained_layout=True)
for target in "ab":
    com = loops[target].com
    ax.plot(com[:, 0], com[:, 1], color=COLOURS[target], lw=1, label=f"from s_{target.upper()}^I ({loops[target].label})")
    ax.plot(com[-1, 0], com[-1, 1], "o", color=COLOURS[target])
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_aspect("equal", adjustable="datalim")
ax.legend(fontsize=8)
ax.set_title(f"COM path over {LOOP} closed-loop steps", fontsize=9)
fig.savefig(OUT / "python-com-paths.png", dpi=110)

# 3. A basin study run by the CLI (the package carries it), then loaded as DataFrames.
study_dir = STUDY
grid = 3 if QUICK else 8
started = time.perf_counter()
mfprc.cli(
    "study", "basin", "--subject", PAIR, "--grid", grid, "--zoom", 0,
    "--train-steps", TRAIN, "--drive-steps", 300 if QUICK else 20_000,
    "--steps", LOOP if QUICK else 20_000, "--early-stop", "--out", study_dir,
    echo=False,
)
print(f"basin study: {grid * grid} closed loops in {time.perf_counter() - started:.1f} s")
study = mfprc.load_study(study_dir)
labels = sorted(study.rows["attractor"].unique())
code = study.rows["attractor"].map({label: i for i, label in enumerate(labels)})
cells = study.rows.assign(code=code).pivot(index="q", columns="p", values="code")

fig, ax = plt.subplots(figsize=(5.5, 4.5), constrained_layout=True)
cmap = plt.get_cmap("tab10", len(labels))
image = ax.imshow(cells.to_numpy(), origin="lower", cmap=cmap, vmin=-0.5, vmax=len(labels) - 0.5,
                  extent=(-0.5 / (grid - 1), 1 + 0.5 / (grid - 1), -0.5 / (grid - 1), 1 + 0.5 / (grid - 1)))
bar = fig.colorbar(image, ticks=range(len(labels)))
bar.ax.set_yticklabels(labels)
ax.set_xlabel("p (channel 1 from A to B)")
ax.set_ylabel("q (channel 2 from A to B)")
ax.set_title(f"attractor reached after the drive u_(p,q), {grid} x {grid}", fontsize=9)
fig.savefig(OUT / "python-basin.png", dpi=110)
print("wrote", ", ".join(f"python-{n}.png" for n in ("closed-loops", "com-paths", "basin")))
