#!/bin/bash
# The training-plan campaigns (docs/plans.md, "Demonstrations"): NSGA-II on each plan's free
# genes at T = Tc = 5 000 with the default preset. Resumable: run the same command again and it
# continues from OUT/NAME/run.sqlite (with a binary of the same evaluation code, EVALUATOR_ID).
# ONLY=designed-basin-p32g40 (or earth-moon-p32g30, earth-moon-p16g12, earth-moon-label-p16g12,
# three-behaviours-p32g40)
# picks one; run
# from the repository root after `cargo build --release`.
set -eu
M=${MFPRC_BIN:-target/release}/mfprc
O=${OUT:-results/plans}
mkdir -p "$O"
. "$(dirname "$0")/timed.sh"
only=${ONLY:-designed-basin-p32g40}
for job in $only; do
  case $job in
    designed-basin-p32g40) t $job $M evolve --plan plans/designed-basin.toml --population 32 \
        --generations 40 --steps 5000 --preset default --seed 1 --out "$O/$job" ;;
    earth-moon-p32g30) t $job $M evolve --plan plans/earth-moon.toml --population 32 \
        --generations 30 --steps 5000 --preset default --seed 1 --out "$O/$job" ;;
    # The short one that was run: 48 loops of 3 000 steps per evaluation.
    earth-moon-p16g12) t $job $M evolve --plan plans/earth-moon.toml --population 16 \
        --generations 12 --steps 3000 --preset default --seed 1 --out "$O/$job" ;;
    # The label route: the same plan and budget with a label offset on the Moon.
    earth-moon-label-p16g12) t $job $M evolve --plan plans/earth-moon-label.toml \
        --population 16 --generations 12 --steps 3000 --preset default --seed 1 --out "$O/$job" ;;
    three-behaviours-p32g40) t $job $M evolve --plan plans/three-behaviours.toml --population 32 \
        --generations 40 --steps 5000 --preset default --seed 1 --out "$O/$job" ;;
  esac
done
