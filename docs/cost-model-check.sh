#!/usr/bin/env bash
# The cost model against the clock (docs/studies.md, "Cost"): each study kind at a small size,
# with and without --early-stop, and a short evolution with and without it, each run alone; prints the estimate
# `mfprc` printed before it started beside the wall time it measured (both from the
# study.json / results.json it wrote) and their ratio. Run from the repository root on an
# otherwise idle machine; 14 min on 2 cores with the build. Results in $OUT (default
# results/cost-model-check/), one folder per run; a run already there is not run again.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p mfprc-cli --bin mfprc
M=target/release/mfprc
S=phenotypes/evolved-p64g20-s1-c1082.json
O=${OUT:-results/cost-model-check}
mkdir -p "$O"
run() {
  local name=$1
  shift
  [ -f "$O/$name/study.json" ] || [ -f "$O/$name/results.json" ] && return 0
  rm -rf "$O/$name"
  "$@" --out "$O/$name" > "$O/$name.log" 2>&1
}
for mode in full early; do
  flag=()
  [ $mode = early ] && flag=(--early-stop)
  run persistence-$mode $M study persistence "${flag[@]}"
  run faces-$mode $M study faces --faces 1,3,5,8,10,14 "${flag[@]}" --subject $S
  run basin4-$mode $M study basin --grid 4 "${flag[@]}"
  run stiffness3-$mode $M study stiffness --grid 3 "${flag[@]}"
  run bifurcation-$mode $M study bifurcation --k-act 360,390,5 "${flag[@]}"
  run region2-$mode $M study region --grid 2 "${flag[@]}" --subject $S
  run stability-$mode $M study stability --samples 12 --seed 1 "${flag[@]}"
  run sweep-$mode $M study sweep --param gravity --range 5,9.81,2.4 --faces 1,8 "${flag[@]}"
  run continuation-$mode $M study continuation --param k_act --range 372,380,2 --samples 2 "${flag[@]}"
done
run evolve-p8g2 $M evolve --population 8 --generations 2
run evolve-p8g2-early $M evolve --population 8 --generations 2 --early-stop
python3 - "$O" <<'PY'
import glob, json, os, sys
print("| run | estimate | measured | measured / estimate |")
print("| --- | --- | --- | --- |")
for path in sorted(glob.glob(os.path.join(sys.argv[1], "*", "*.json"))):
    name = os.path.basename(os.path.dirname(path))
    if os.path.basename(path) not in ("study.json", "results.json"):
        continue
    timing = json.load(open(path)).get("timing") or {}
    est, wall = timing.get("estimate_s"), timing.get("wall_s")
    if est is None or wall is None:
        continue
    print(f"| {name} | {est:.0f} s | {wall:.0f} s | {wall / est:.2f} |")
PY
