#!/usr/bin/env bash
# Wall time of c261's studies with and without --early-stop (docs/studies.md, "Early attractor
# identification"): the faces, 5 x 5 stiffness, 12 x 12 basin and bifurcation (k_act 350..400
# by 1 N/m) studies, each run alone, in order; one line per study in $O/times.log. Run from the
# repository root after `cargo build --release` on an otherwise idle machine (the docs' figures
# were taken on 2 cores with the other work of the machine stopped).
set -eu
M=${MFPRC_BIN:-target/release}/mfprc
S=phenotypes/evolved-s1-c261.json
O=${OUT:-study-out/early-stop-timing}
mkdir -p $O
. "$(dirname "$0")/timed.sh"
for mode in full early; do
  flag=()
  [ $mode = early ] && flag=(--early-stop)
  t faces-$mode $M study faces "${flag[@]}" --subject $S --out $O/faces-$mode
  t stiffness5-$mode $M study stiffness --grid 5 "${flag[@]}" --subject $S --out $O/stiffness5-$mode
  t basin12-$mode $M study basin --grid 12 "${flag[@]}" --subject $S --out $O/basin12-$mode
  t bifurcation-$mode $M study bifurcation --k-act 350,400,1 "${flag[@]}" --subject $S \
    --out $O/bifurcation-$mode
done
cat $O/times.log
