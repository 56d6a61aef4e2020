#!/bin/bash
# The measurements of docs/bodies.md ("Comparing the bodies"): run from the repository root
# after `cargo build --release`. The square prism's evolution is 13 368 s of evaluation
# (about 1.9 h two at once on 2 cores), the triangular prism's 12 974 s, the 12-bar's
# faces study took 1 212 s beside an evolution; every run resumes from its own database, and
# $O/times.log collects the wall times.
set -u
# Paths stay relative to the repository root: the figures name their subject as given.
B=${MFPRC_BIN:-target/release}
O=${OUT:-results/campaigns}
S=${STUDIES:-results/studies}
mkdir -p $O $S
. "$(dirname "$0")/timed.sh"
for body in prism4 prism3; do
  t $body-evolve $B/mfprc evolve --robot robots/$body.toml --population 32 --generations 30 \
    --seed 1 --name $body-32x30 --out $O/$body-32x30
done
# The square prism's best reconstruction with closed loop A classified A (docs/bodies.md).
t prism4-881-pair $B/mfprc reproduce --from $O/prism4-32x30:881 --closed-loop-steps 80000 \
  --out $S/prism4-881-pair
t prism4-881-faces $B/mfprc study faces --subject $O/prism4-32x30:881 --out $S/prism4-881-faces
t prism4-881-faces-early $B/mfprc study faces --subject $O/prism4-32x30:881 --early-stop \
  --out $S/prism4-881-faces-early
t prism3-913-pair $B/mfprc reproduce --from $O/prism3-32x30:913 --closed-loop-steps 80000 \
  --out $S/prism3-913-pair
t prism3-913-faces $B/mfprc study faces --subject $O/prism3-32x30:913 --out $S/prism3-913-faces
t twelve-bar-faces $B/mfprc study faces --robot robots/twelve-bar.toml --out $S/twelve-bar-faces
t twelve-bar-quick $B/mfprc evolve --quick --robot robots/twelve-bar.toml --out $S/twelve-bar-quick
echo done >> $O/times.log
