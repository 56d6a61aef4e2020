#!/usr/bin/env bash
# Wall time of `mfprc reproduce` (Table 2, full length) on one core (taskset -c 0: the open
# and closed loops A and B one after the other) and on two free cores (side by side),
# interleaved, with a bit-for-bit check of the results (docs/physics.md, "Speed").
#
#   bash docs/reproduce-wall-time.sh [ROUNDS]      (default 3 rounds; medians reported)
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS="${1:-3}"
command -v taskset >/dev/null || { echo "needs taskset (util-linux)" >&2; exit 2; }
cargo build --release -q -p mfprc-cli
MFPRC="$PWD/target/release/mfprc"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
wall() { # prints the wall seconds of the command
  python3 -c 'import subprocess, sys, time
t = time.perf_counter()
subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)
print(time.perf_counter() - t)' "$@"
}
echo "round  one_core_s  two_cores_s  ratio"
for round in $(seq "$ROUNDS"); do
  one=$(wall taskset -c 0 "$MFPRC" reproduce --out "$WORK/one")
  two=$(wall "$MFPRC" reproduce --out "$WORK/two")
  for f in open_loop_a.csv open_loop_b.csv closed_loop_a.csv closed_loop_b.csv; do
    cmp -s "$WORK/one/$f" "$WORK/two/$f" || { echo "$f differs between 1 and 2 cores" >&2; exit 1; }
  done
  echo "$round $one $two" | awk '{printf "%5d  %10.2f  %11.2f  %5.2f\n", $1, $2, $3, $3 / $2}'
  echo "$one $two" >> "$WORK/rounds"
done
python3 docs/medians.py "$WORK/rounds" 10,11 2
echo "results identical bit for bit on 1 and 2 cores (CSV bytes)"
