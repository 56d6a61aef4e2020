#!/usr/bin/env bash
# Peak RSS of a worker process running two closed loops of 10^6 steps at once (the Table 2
# persistence study with --steps 1000000), sampled from /proc every second.
set -u
R=results/studies/rss2; rm -rf $R; mkdir -p $R
./target/release/mfprc-coordinator --listen 127.0.0.1:0 --database $R/coordinator.sqlite --addr-file $R/addr > $R/coordinator.log 2>&1 &
CPID=$!
while [ ! -s $R/addr ]; do sleep 0.2; done
ADDR=http://$(cat $R/addr)
./target/release/mfprc-worker --coordinator $ADDR --capacity 2 --name rss > $R/worker.log 2>&1 &
WPID=$!
./target/release/mfprc study persistence --steps 1000000 --trace-every 0 --coordinator $ADDR --out $R/study > $R/study.out 2>&1 &
SPID=$!
peak=0
while kill -0 $SPID 2>/dev/null; do
  hwm=$(awk '/VmHWM/{print $2}' /proc/$WPID/status 2>/dev/null || echo 0)
  [ "${hwm:-0}" -gt "$peak" ] && peak=$hwm
  sleep 1
done
hwm=$(awk '/VmHWM/{print $2}' /proc/$WPID/status); [ "$hwm" -gt "$peak" ] && peak=$hwm
echo "worker peak RSS (VmHWM) $peak kB = $((peak / 1024)) MiB"
kill -TERM $WPID; wait $WPID; kill $CPID; wait
