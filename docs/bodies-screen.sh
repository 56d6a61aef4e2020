#!/bin/bash
# The screen of docs/bodies.md ("Why the other bodies rarely train"): run from the repository
# root after `bash tests/run.sh` (the release binary, and numpy in target/python-venv).
# Each body variant is one change to a shipped file, written to $O/robots. Its screen is
# generation 0 of an evolution (POP random phenotypes, seed 1, T = Tc = 5 000; `--generations 1`
# is the least evolve runs, so it evaluates 2 x POP, and only generation 0 is counted), then
# `mfprc reproduce` of each of those candidates for the readout's teacher-forced NRMSE, then
# docs/bodies-fit.py. A screen of 64 took 90 to 111 s on the 2-core machine (the 12-bar's of 32,
# 198 s); its reproduces about 50 s (derived from the median evaluation, the 12-bar's 32 about
# 130 s); the whole script about 50 min (the sum of its parts, not timed as a whole).
set -u
B=${MFPRC_BIN:-target/release}
O=${OUT:-results/screen}
V=$O/robots
PY=${PYTHON:-target/python-venv/bin/python}
mkdir -p $V
. "$(dirname "$0")/timed.sh"

# variant NAME FILE SED...: robots/FILE.toml with one change.
variant() {
  local name=$1 file=$2
  shift 2
  sed "$@" robots/$file.toml > $V/$name.toml
}
act() { echo "s/^actuators = .*/actuators = [{ nodes = [$1] }, { nodes = [$2] }]/"; }
variant p4-base prism4 -e ''
variant p4-botdiag prism4 -e "$(act '0, 4' '2, 6')"
variant p4-bottop prism4 -e "$(act '0, 4' '3, 7')"
variant p4-diag2 prism4 -e "$(act '0, 5' '2, 7')"
variant p4-topdiag prism4 -e "$(act '1, 5' '3, 7')"
variant p4-soft prism4 -e 's/^stiffness = 375.0/stiffness = 150.0/'
variant p4-stiff prism4 -e 's/^stiffness = 375.0/stiffness = 900.0/'
variant p4-damp20 prism4 -e 's/^damping = 7.5/damping = 20.0/'
variant p4-dense prism4 -e 's/^density = 1000.0/density = 3000.0/'
variant p4-long prism4 -e 's/^length = 0.9/length = 1.2/'
variant p4-rest15 prism4 -e 's/^rest_length = 0.25/rest_length = 0.15/'
variant p4-rest35 prism4 -e 's/^rest_length = 0.25/rest_length = 0.35/'
variant p3-base prism3 -e ''
# The square prism with its other four side diagonals as cables too: four cables per node, as
# the icosahedron has (stable with those at rest length 0.8 m; at 0.25 it is a mechanism).
variant p4-x16 prism4 -e '/# sides$/a\
  { nodes = [0, 7], rest_length = 0.8 }, { nodes = [2, 1], rest_length = 0.8 },\
  { nodes = [4, 3], rest_length = 0.8 }, { nodes = [6, 5], rest_length = 0.8 },'
# The 5-bar prism (Skelton and de Oliveira's n-bar prism, n = 5), as prism4.toml builds n = 4.
{
  sed -n '/^\[bars\]/,/^\[structure\]/p' robots/prism4.toml | sed '$d'
  echo '[structure]'
  echo 'bars = [{ nodes = [0, 1] }, { nodes = [2, 3] }, { nodes = [4, 5] }, { nodes = [6, 7] }, { nodes = [8, 9] }]'
  echo 'cables = ['
  echo '  { nodes = [0, 2] }, { nodes = [2, 4] }, { nodes = [4, 6] }, { nodes = [6, 8] }, { nodes = [8, 0] },'
  echo '  { nodes = [1, 3] }, { nodes = [3, 5] }, { nodes = [5, 7] }, { nodes = [7, 9] }, { nodes = [9, 1] },'
  echo '  { nodes = [0, 3] }, { nodes = [2, 5] }, { nodes = [4, 7] }, { nodes = [6, 9] }, { nodes = [8, 1] },'
  echo ']'
  echo 'actuators = [{ nodes = [0, 5] }, { nodes = [4, 1] }]'
} > $V/p5-base.toml
# The control: the six-bar written as a structure (the same members and actuators; it rests on
# its hull's face 1, not the robot's face 19).
{
  echo '[structure]'
  echo 'bars = [{ nodes = [0, 1] }, { nodes = [2, 3] }, { nodes = [4, 5] }, { nodes = [6, 7] }, { nodes = [8, 9] }, { nodes = [10, 11] }]'
  echo 'cables = ['
  for c in 0,4 0,6 0,8 0,9 1,4 1,6 1,10 1,11 2,5 2,7 2,8 2,9 3,5 3,7 3,10 3,11 4,8 4,10 5,8 \
    5,10 6,9 6,11 7,9 7,11; do echo "  { nodes = [${c/,/, }] },"; done
  echo ']'
  echo 'actuators = [{ nodes = [0, 5] }, { nodes = [3, 8] }]'
} > $V/six-structure.toml

# screen NAME POP [ROBOT [EVOLVE ARGS...]]
screen() {
  local name=$1 pop=$2 robot=()
  shift 2
  if [ $# -gt 0 ]; then
    robot=(--robot $1)
    shift
  fi
  t screen-$name $B/mfprc evolve "${robot[@]}" --population $pop --generations 1 --steps 5000 \
    --seed 1 --name screen-$name --out $O/$name "$@"
  local start=$SECONDS
  seq 0 $((pop - 1)) | xargs -P 2 -I{} sh -c \
    "$B/mfprc reproduce --from $O/$name:{} --out $O/tf/$name/{} > /dev/null 2>&1"
  echo "reproduce-$name $((SECONDS - start)) s" >> $O/times.log
}
screen sixbar 64
for v in p4-base p4-botdiag p4-bottop p4-diag2 p4-topdiag p4-soft p4-stiff p3-base \
  six-structure; do
  screen $v 64 $V/$v.toml
done
for v in p4-damp20 p4-dense p4-long p4-rest15 p4-rest35 p5-base p4-x16; do
  screen $v 32 $V/$v.toml
done
screen t12-base 32 robots/twelve-bar.toml
screen p4-beta4 32 $V/p4-base.toml --set evaluation.ridge.beta=0.0001
python3 docs/bodies-screen.py tally $O sixbar six-structure p4-base p4-botdiag p4-bottop \
  p4-diag2 p4-topdiag p4-soft p4-stiff p4-damp20 p4-dense p4-long p4-rest15 p4-rest35 p3-base \
  p5-base t12-base p4-beta4 p4-x16 > $O/screen.md
# One readout for both targets against one per target, on 32 phenotypes of each body.
for fit in "sixbar -" "six-structure $V/six-structure.toml" "p4-base $V/p4-base.toml" \
  "p3-base $V/p3-base.toml" "p5-base $V/p5-base.toml" "t12-base robots/twelve-bar.toml"; do
  set -- $fit
  t fit-$1 $PY docs/bodies-fit.py $O $1 $2 32 && cat $O/fit-$1.out >> $O/screen.md
done
# Without gravity (no floor contact): the six-bar and the square prism, 12 phenotypes each.
printf '[simulation]\ngravity = 0.0\n' > $V/sixbar-g0.toml
{ cat $V/p4-base.toml; printf '\n[simulation]\ngravity = 0.0\n'; } > $V/p4-g0.toml
t fit-sixbar-g0 $PY docs/bodies-fit.py $O sixbar $V/sixbar-g0.toml 12
t fit-p4-g0 $PY docs/bodies-fit.py $O p4-base $V/p4-g0.toml 12
cat $O/fit-sixbar-g0.out $O/fit-p4-g0.out >> $O/screen.md
# The four-per-node prism against the six-bar on the same 8 phenotypes (the square prism's 8
# are face 1's below).
t fit-p4-x16 $PY docs/bodies-fit.py $O p4-base $V/p4-x16.toml 8
t fit-sixbar-8 $PY docs/bodies-fit.py $O sixbar - 8
cat $O/fit-p4-x16.out $O/fit-sixbar-8.out >> $O/screen.md
# The square prism resting on other faces, 8 phenotypes each.
for face in 1 2 3 5 8 12; do
  FACE=$face t fit-p4-face$face $PY docs/bodies-fit.py $O p4-base $V/p4-base.toml 8
  echo "face $face: $(cat $O/fit-p4-face$face.out)" >> $O/screen.md
done

# The halves do not carry over: every A half of the square prism's runs at 5 000 steps whose
# loop A was classified A, with every B half whose loop B was classified B (250 s, not on an
# idle machine; `t` records this run's own time in $O/timings).
t combos python3 docs/bodies-screen.py combos results/campaigns $O/combos \
  prism4-64x30-t5000 prism4-64x30-t5000-s2 prism4-32x20-t5000
# The 5-bar prism evolved at 64 x 30 (3 708 s, not on an idle machine; `t` records this run's
# own time).
t prism5-64x30-t5000 $B/mfprc evolve --robot $V/p5-base.toml --population 64 --generations 30 \
  --steps 5000 --seed 1 --name prism5-64x30-t5000 --out results/campaigns/prism5-64x30-t5000
# The four-per-node square prism evolved at the one budget (466 s), its best pairs over
# 80 000 closed-loop steps and its faces study (docs/bodies.md, "A pair on another body").
R=results/campaigns/p4-x16-32x20-t5000
t p4-x16-evolve $B/mfprc evolve --robot robots/variants/prism4-x16.toml --population 32 \
  --generations 20 --steps 5000 --seed 1 --name p4-x16-32x20-t5000 --out $R
for id in 360 61 437; do
  t p4-x16-$id-pair $B/mfprc reproduce --from $R:$id --closed-loop-steps 80000 \
    --out results/studies/p4-x16-$id-pair
done
t p4-x16-360-faces $B/mfprc study faces --subject $R:360 --out results/studies/p4-x16-360-faces
echo done >> $O/times.log
