#!/bin/bash
# The measurements of docs/studies.md for the body-parameter studies, Fig. 10 spectra and Fig. 12
# touch windows: run from the repository root after `cargo build --release` (about 20 min on
# 2 cores). Every study resumes from its own database; `times.log` collects the wall times and
# the embedded-vs-cluster comparison of the stiffness and region CSVs.
set -u
# Paths stay relative to the repository root: the figures name their subject as given.
B=${MFPRC_BIN:-target/release}
O=${OUT:-study-out/body}
C1082=phenotypes/evolved-p64g20-s1-c1082.json
mkdir -p $O
. "$(dirname "$0")/timed.sh"
t c1082-faces $B/mfprc study faces --subject $C1082 --out $O/c1082-faces
t c1082-spectra $B/mfprc study spectra --of $O/c1082-faces
t table2-faces $B/mfprc study faces --out $O/table2-faces
t table2-spectra $B/mfprc study spectra --of $O/table2-faces
t c1082-touch $B/mfprc study touch --subject $C1082 --grid 12 --out $O/c1082-touch
t table2-touch-fig12 $B/mfprc study touch --p 0.67,0.68 --q 0.34,0.35 --grid 12 --out $O/table2-touch-fig12
t table2-bifurcation $B/mfprc study bifurcation --k-pas 375 --k-act 350,400,1.25 --examples 360,376.25,390,400 --out $O/table2-bifurcation
t c1082-stiffness5-embedded $B/mfprc study stiffness --grid 5 --subject $C1082 --out $O/c1082-stiffness5-embedded
t c1082-region3-embedded $B/mfprc study region --grid 3 --subject $C1082 --out $O/c1082-region3-embedded
# The same two through a coordinator with 2 worker processes.
rm -f $O/addr
$B/mfprc-coordinator --listen 127.0.0.1:0 --addr-file $O/addr --database $O/cluster.sqlite > $O/coordinator.log 2>&1 &
CPID=$!
for i in $(seq 50); do [ -s $O/addr ] && break; sleep 0.2; done
ADDR=$(cat $O/addr)
$B/mfprc-worker --coordinator $ADDR --capacity 1 --name w1 > $O/w1.log 2>&1 &
W1=$!
$B/mfprc-worker --coordinator $ADDR --capacity 1 --name w2 > $O/w2.log 2>&1 &
W2=$!
t c1082-stiffness5-cluster $B/mfprc study stiffness --grid 5 --subject $C1082 --coordinator $ADDR --out $O/c1082-stiffness5-cluster
t c1082-region3-cluster $B/mfprc study region --grid 3 --subject $C1082 --coordinator $ADDR --out $O/c1082-region3-cluster
kill $W1 $W2; sleep 1; kill $CPID
for s in stiffness5 region3; do
  if cmp $O/c1082-$s-embedded/study.csv $O/c1082-$s-cluster/study.csv; then echo "$s study.csv identical" >> $O/times.log; else echo "$s study.csv DIFFER" >> $O/times.log; fi
done
echo done >> $O/times.log
