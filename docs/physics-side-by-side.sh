#!/usr/bin/env bash
# Physics throughput of mfprc against the MuJoCo reference on the same robot and drive, single
# core, interleaved: Table 2 target A, 20 000 control steps (200 000 physics steps) from the
# default resting state, stepping and sensing timed on both sides (docs/physics.md, "Speed").
#
#   bash docs/physics-side-by-side.sh [ROUNDS]      (default 5 rounds; medians reported)
#
# Needs the MuJoCo Python package (`pip install mujoco`) and the independent MuJoCo model of
# the robot (not part of this repository) in MFPRC_MUJOCO_REFERENCE=DIR. Both sides run pinned to one
# core (taskset -c 0) when taskset exists.
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS="${1:-5}"
REFERENCE="${MFPRC_MUJOCO_REFERENCE:-}"
if ! python3 -c "import mujoco" 2>/dev/null; then
  echo "the MuJoCo Python package is not installed: pip install mujoco" >&2
  exit 2
fi
if [ ! -f "$REFERENCE/bench_open_loop.py" ]; then
  echo "no MuJoCo model at '$REFERENCE': set MFPRC_MUJOCO_REFERENCE to its folder" >&2
  exit 2
fi
cargo build --release -q -p mfprc-cli
MFPRC="$PWD/target/release/mfprc"
PIN=()
if command -v taskset >/dev/null; then PIN=(taskset -c 0); fi
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

echo "round  mujoco_steps_per_s  mfprc_steps_per_s  ratio"
for round in $(seq "$ROUNDS"); do
  mujoco=$(cd "$REFERENCE" && "${PIN[@]}" python3 bench_open_loop.py 1)
  "${PIN[@]}" "$MFPRC" simulate --target a --steps 20000 --out "$WORK/simulate.csv" \
    --summary-json "$WORK/summary.json" >/dev/null
  mfprc=$(python3 -c "import json,sys; print(round(json.load(open(sys.argv[1]))['physics_steps_per_s']))" \
    "$WORK/summary.json")
  echo "$round $mujoco $mfprc" | awk '{printf "%5d  %18d  %17d  %5.2f\n", $1, $2, $3, $3 / $2}'
  echo "$mujoco $mfprc" >> "$WORK/rounds"
done
python3 docs/medians.py "$WORK/rounds" 18,17
