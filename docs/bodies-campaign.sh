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
# One budget for every body (docs/bodies.md, "At one budget"): T = Tc = 5 000, 32 x 20, seed 1;
# the six-bar's run is the base rate. About 2 500 s for the 12-bar, 800 s for the six-bar.
for body in sixbar twelve-bar prism4 prism3; do
  name=$body; robot=(--robot robots/$body.toml)
  [ $body = sixbar ] && robot=()
  [ $body = twelve-bar ] && name=twelve
  t $name-32x20-t5000 $B/mfprc evolve "${robot[@]}" --population 32 \
    --generations 20 --steps 5000 --seed 1 --name $name-32x20-t5000 --out $O/$name-32x20-t5000
done
# The square prism with the larger budget, two seeds (1 778 s and 1 334 s).
for seed in 1 2; do
  suffix=; [ $seed = 2 ] && suffix=-s2
  t prism4-64x30-t5000$suffix $B/mfprc evolve --robot robots/prism4.toml --population 64 \
    --generations 30 --steps 5000 --seed $seed --name prism4-64x30-t5000$suffix \
    --out $O/prism4-64x30-t5000$suffix
done
# The 12-bar's best reconstruction with A classified A, over the paper's length.
t twelve-456-pair $B/mfprc reproduce --from $O/twelve-32x20-t5000:456 --closed-loop-steps 80000 \
  --out $S/twelve-456-pair
# The square prism's near misses at 5 000 steps (docs/bodies.md, "The near misses do not last").
R1=$O/prism4-64x30-t5000
R2=$O/prism4-64x30-t5000-s2
t prism4-1930-persistence $B/mfprc study persistence --subject $R1:1930 --early-stop \
  --out $S/prism4-t5000-1930-persist
t prism4-1930-faces $B/mfprc study faces --subject $R1:1930 --early-stop \
  --out $S/prism4-t5000-1930-faces
t prism4-1930-basin $B/mfprc study basin --subject $R1:1930 --grid 6 --early-stop \
  --out $S/prism4-t5000-1930-basin
t prism4-1862-persistence $B/mfprc study persistence --subject $R1:1862 --early-stop \
  --out $S/prism4-t5000-1862-persist
t prism4-s2-1791-faces $B/mfprc study faces --subject $R2:1791 --early-stop \
  --out $S/prism4-s2-1791-faces
t prism4-s2-1791-basin $B/mfprc study basin --subject $R2:1791 --grid 6 --early-stop \
  --out $S/prism4-s2-1791-basin
t prism4-s2-787-faces $B/mfprc study faces --subject $R2:787 --early-stop \
  --out $S/prism4-s2-787-faces
# The prisms' exponents (docs/bodies.md, "Studies on a structure").
t prism4-881-lyapunov $B/mfprc study lyapunov --subject $O/prism4-32x30:881 --early-stop \
  --workers 1 --out $S/prism4-881-lyapunov
t prism3-913-lyapunov $B/mfprc study lyapunov --subject $O/prism3-32x30:913 --early-stop \
  --workers 1 --out $S/prism3-913-lyapunov
echo done >> $O/times.log
