#!/usr/bin/env bash
# The validation of early attractor identification (docs/studies.md, "Early attractor
# identification"): every job of the faces, 12 x 12 basin, 5 x 5 stiffness and bifurcation
# (k_act 350..400 by 1 N/m) studies of c261, Table 1's pair and the shipped pair c1082, run its
# full 80 000 steps, its label compared with the one --early-stop gives from the same steps.
# One CSV and one summary line per study in results/early-stop-validation/; a study already
# there is skipped. c261's four studies took 32 min on 2 cores shared with other work, those
# of Table 1's pair and c1082 58 min shared with a region study and builds; alone it is not
# timed.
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
# The table of docs/studies.md.
python3 - "$out" <<'PY'
import csv, glob, os, sys
print("| subject | study | jobs | same label | stopped early | closed-loop steps, full -> early |")
print("| --- | --- | --- | --- | --- | --- |")
for path in sorted(glob.glob(os.path.join(sys.argv[1], "*.csv"))):
    name = os.path.basename(path)[:-4]
    subject, kind = name.rsplit("-", 1)
    rows = list(csv.DictReader(open(path)))
    same = sum(r["full"] == r["early"] for r in rows)
    early = sum(bool(r["identified"]) for r in rows)
    full_steps = sum(int(r["steps"]) for r in rows)
    sim = sum(int(r["simulated_steps"]) for r in rows)
    print(f"| {subject} | {kind} | {len(rows)} | {same} ({100 * same / len(rows):.1f} %) | {early} "
          f"| {full_steps / 1e6:.2f} M -> {sim / 1e6:.2f} M ({full_steps / sim:.1f}x fewer) |")
PY
