#!/bin/bash
# The paper's maps at the paper's resolution with early attractor identification
# (docs/studies.md, "The paper's maps at its resolution"): the 21 x 21 post-learning stiffness
# maps (Fig. 8a, c) of c261 and of the shipped pairs c1082 and c4973, and the 41 x 41 pre-learning region
# (Fig. 9) of c261. Run from the repository root after `cargo build --release`; each study
# resumes from its own database, prints its estimate and measured wall time (also in its
# study.json) and `times.log` collects them. Copies the figures to docs/figures.
set -eu
M=${MFPRC_BIN:-target/release}/mfprc
O=${OUT:-study-out/paper-resolution}
F=docs/figures
mkdir -p $O
. "$(dirname "$0")/timed.sh"
only=${ONLY:-c261-stiffness21 c1082-stiffness21 c4973-stiffness21 c261-region41}
for job in $only; do
  case $job in
    c261-stiffness21) t $job $M study stiffness --grid 21 --early-stop \
        --subject phenotypes/evolved-s1-c261.json --out $O/$job ;;
    c1082-stiffness21) t $job $M study stiffness --grid 21 --early-stop \
        --subject phenotypes/evolved-p64g20-s1-c1082.json --out $O/$job ;;
    c4973-stiffness21) t $job $M study stiffness --grid 21 --early-stop \
        --subject phenotypes/evolved-p64g100-s1-c4973.json --out $O/$job ;;
    c261-region41) t $job $M study region --grid 41 --early-stop \
        --subject phenotypes/evolved-s1-c261.json --out $O/$job ;;
  esac
  cp $O/$job/stiffness.png $F/$job.png
done
cat $O/times.log
