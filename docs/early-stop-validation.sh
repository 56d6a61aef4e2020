#!/usr/bin/env bash
# The validation of early attractor identification (docs/studies.md, "Early attractor
# identification"): every job of the faces, 12 x 12 basin, 5 x 5 stiffness and bifurcation
# (k_act 350..400 by 1 N/m) studies of Table 1's pair, the shipped pairs c1082 and c4973 and
# c261, run its full 80 000 steps, its label compared with the one --early-stop gives from the
# same steps. One CSV (every job), one checks file (the statistical rule's statistics at every
# check) and one summary line per study in results/early-stop-validation/; a study already
# there is skipped. The 16 studies took 69 min on 2 cores with short builds beside them.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p mfprc-attractor --example early_stop_validation
bin=target/release/examples/early_stop_validation
out=results/early-stop-validation
mkdir -p "$out"
for subject in table2 phenotypes/evolved-p64g20-s1-c1082.json phenotypes/evolved-p64g100-s1-c4973.json phenotypes/evolved-s1-c261.json; do
  name=$(basename "$subject" .json)
  for kind in faces stiffness bifurcation basin; do
    extra=()
    [ "$kind" = bifurcation ] && extra=(k_act=350,400,1)
    [ -f "$out/$name-$kind.csv" ] && continue
    "$bin" "$subject" "$kind" "${extra[@]}" --csv "$out/$name-$kind.csv.tmp" | tee "$out/$name-$kind.txt"
    mv "$out/$name-$kind.csv.tmp" "$out/$name-$kind.csv"
  done
done
# The table of docs/studies.md: the statistical rule replayed from the checks with the
# defaults (the same function a loop calls), combined with the first rules' stops.
"$bin" --replay "$out"
