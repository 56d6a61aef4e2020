#!/usr/bin/env bash
# The measurements behind docs/studies.md, in order (run from the repository root after
# `cargo build --release`; about 50 minutes on 2 cores). Outputs go to results/studies/.
set -u
M=./target/release/mfprc
R=results/studies
log() { echo "[$(date +%T)] $*"; }
log "the evolution the evolved subject comes from (265 s before the physics work)"
$M evolve --population 32 --generations 10 --steps 5000 --preset default --seed 1 --out results/evolve-p32g10
log "screening its (A, B) candidates: retrained with T = 20 000, 80 000 closed-loop steps"
for c in 261 86 77 50 199 236; do
  $M study persistence --subject results/evolve-p32g10:$c --train-steps 20000 --out $R/screen/c$c-t20000
done
log "table2 faces"; $M study faces --out $R/table2-faces > $R/table2-faces.out 2>&1
log "evolved faces"; $M study faces --subject phenotypes/evolved-s1-c261.json --out $R/evolved-faces > $R/evolved-faces.out 2>&1
log "table2 persistence"; $M study persistence --out $R/table2-persistence > $R/table2-persistence.out 2>&1
log "table2 basin grid 12 embedded"; /usr/bin/time -v $M study basin --grid 12 --out $R/table2-basin-embedded > $R/table2-basin-embedded.out 2>&1
log "table2 basin grid 12 on a coordinator, 2 workers, one SIGKILLed"
rm -rf $R/cluster; mkdir -p $R/cluster
./target/release/mfprc-coordinator --listen 127.0.0.1:0 --database $R/cluster/coordinator.sqlite --addr-file $R/cluster/addr > $R/cluster/coordinator.log 2>&1 &
CPID=$!
while [ ! -s $R/cluster/addr ]; do sleep 0.2; done
ADDR=http://$(cat $R/cluster/addr)
./target/release/mfprc-worker --coordinator $ADDR --capacity 1 --name victim > $R/cluster/victim.log 2>&1 &
VPID=$!
./target/release/mfprc-worker --coordinator $ADDR --capacity 1 --name survivor > $R/cluster/survivor.log 2>&1 &
SPID=$!
$M study basin --grid 12 --coordinator $ADDR --out $R/table2-basin-cluster > $R/table2-basin-cluster.out 2>&1 &
STUDY=$!
sleep 240; log "SIGKILL victim worker $VPID"; kill -9 $VPID
wait $STUDY; log "cluster study exit $?"
kill $SPID $CPID; wait
if cmp $R/table2-basin-embedded/study.csv $R/table2-basin-cluster/study.csv; then log "study.csv identical"; else log "study.csv DIFFERS"; fi
sha256sum $R/table2-basin-embedded/study.csv $R/table2-basin-cluster/study.csv
log "worker RSS at N = 10^6"; bash docs/studies-rss.sh
log "evolved basin grid 12, one zoom level"; $M study basin --grid 12 --zoom 1 --subject phenotypes/evolved-s1-c261.json --out $R/evolved-basin > $R/evolved-basin.out 2>&1
log "switch search and switch"
cargo run --release -p mfprc-attractor --example switch_search -- phenotypes/evolved-s1-c261.json b a 10000 > $R/switch_search.out
$M study switch --subject phenotypes/evolved-s1-c261.json --from b --push 1000:7:0,12,0 --out $R/evolved-switch
$M study persistence --subject phenotypes/evolved-s1-c261.json --out $R/evolved-persistence
log done
