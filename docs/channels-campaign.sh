#!/usr/bin/env bash
# Re-judges the shipped subjects per output channel (docs/studies.md, "Judging each output
# channel"): each subject's faces study (the 20 rest faces) and persistence study (the trained
# states s_A^I, s_B^I, or a plan's segment ends), 80 000 closed-loop steps each, then one table.
# Run from the repository root after `cargo build --release`; about 15 minutes on 2 cores.
# Outputs go to results/channels/; the table is printed (docs/channels-table.py).
set -u
M=${M:-./target/release/mfprc}
R=results/channels
mkdir -p $R
log() { echo "[$(date +%T)] $*"; }
run() { # NAME ARGS...: one study into $R/NAME, its output beside it; skipped when done.
  local name=$1; shift
  if [ -s $R/$name/study.json ]; then log "$name: done before"; return; fi
  log "$name"; /usr/bin/time -f "%e s" $M study "$@" --out $R/$name > $R/$name.out 2>&1 || log "$name FAILED"
}
for s in table2 evolved-s1-c261 evolved-p64g20-s1-c1082 evolved-p64g100-s1-c4973; do
  subject=$s; [ $s = table2 ] || subject=phenotypes/$s.json
  run $s-faces faces --subject $subject
  run $s-persistence persistence --subject $subject
done
run designed-basin-c211-faces faces --plan plans/designed-basin.toml \
  --subject phenotypes/plans/designed-basin-c211.json --train-steps 5000
run designed-basin-c211-persistence persistence --plan plans/designed-basin.toml \
  --subject phenotypes/plans/designed-basin-c211.json --train-steps 5000
run three-behaviours-c1048-persistence persistence --plan plans/three-behaviours.toml \
  --subject phenotypes/plans/three-behaviours-c1048.json --train-steps 5000
run earth-moon-c110-earth faces --plan plans/earth-moon.toml \
  --subject phenotypes/plans/earth-moon-c110.json --train-steps 3000 --gravity 9.81
run earth-moon-c110-moon faces --plan plans/earth-moon.toml \
  --subject phenotypes/plans/earth-moon-c110.json --train-steps 3000 --gravity 1.62
run earth-moon-label-c39-earth faces --plan plans/earth-moon-label.toml \
  --subject phenotypes/plans/earth-moon-label-c39.json --train-steps 3000 --gravity 9.81
run earth-moon-label-c196-moon faces --plan plans/earth-moon-label.toml \
  --subject phenotypes/plans/earth-moon-label-c196.json --train-steps 3000 --gravity 1.62 \
  --command-offset 0.15,-0.15
for body in prism3 prism4; do
  run $body-table2-faces faces --robot robots/$body.toml
  run $body-table2-persistence persistence --robot robots/$body.toml
done
run twelve-bar-table2-persistence persistence --robot robots/twelve-bar.toml
log "table"
python3 docs/channels-table.py $R/*/ > $R/table.md
cat $R/table.md
