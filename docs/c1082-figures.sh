#!/bin/bash
# Regenerates the seven figures of the evolved pair c1082 in docs/figures (docs/evolution.md,
# docs/studies.md): persistence (COM paths, outputs), the 20 faces, their spectra, the touch
# windows, the post-learning stiffness map and the pre-learning region. Run from the
# repository root after `cargo build --release`; paths stay relative to it, so the figures name
# their subject as given (phenotypes/evolved-p64g20-s1-c1082.json). Each study resumes from its
# own database; `times.log` in the output folder collects the wall times.
set -eu
M=${MFPRC_BIN:-target/release}/mfprc
S=phenotypes/evolved-p64g20-s1-c1082.json
O=${OUT:-study-out/c1082}
F=docs/figures
mkdir -p $O
. "$(dirname "$0")/timed.sh"
t persistence $M study persistence --subject $S --final-window 5000 --out $O/persistence
t faces $M study faces --subject $S --out $O/faces
t spectra $M study spectra --of $O/faces --out $O/spectra
t touch $M study touch --subject $S --grid 12 --out $O/touch
t stiffness5 $M study stiffness --grid 5 --subject $S --out $O/stiffness5
t region3 $M study region --grid 3 --subject $S --out $O/region3
cp $O/persistence/persistence_com.png $F/c1082-persistence-com.png
cp $O/persistence/persistence_outputs.png $F/c1082-persistence-outputs.png
cp $O/faces/attractors.png $F/c1082-faces.png
cp $O/spectra/spectra.png $F/c1082-spectra.png
cp $O/touch/touch.png $F/c1082-touch.png
cp $O/stiffness5/stiffness.png $F/c1082-stiffness5.png
cp $O/region3/stiffness.png $F/c1082-region3.png
cat $O/times.log
