#!/bin/bash
# The designed-basin campaign (docs/plans.md, "Demonstrations"): NSGA-II on the 16 free genes of
# plans/designed-basin.toml at T = Tc = 5 000, 32 x 40. Resumable: run the same command again
# and it continues from OUT/designed-basin-p32g40/run.sqlite (with a binary of the same
# evaluation code, EVALUATOR_ID). Run from the repository root after `cargo build --release`.
set -eu
M=${MFPRC_BIN:-target/release}/mfprc
O=${OUT:-results/plans}
mkdir -p "$O"
. "$(dirname "$0")/timed.sh"
t designed-basin-p32g40 $M evolve --plan plans/designed-basin.toml --population 32 \
    --generations 40 --steps 5000 --preset default --seed 1 --out "$O/designed-basin-p32g40"
