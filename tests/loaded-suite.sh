#!/usr/bin/env bash
# The README's test command N times (default 5) with a CPU-bound load beside it (one `yes`
# per core), to find tests that depend on timing; prints one line per run with the tests that
# failed. docs/cluster.md ("Tests") has the figures.
#     bash tests/loaded-suite.sh [N]
set -u
cd "$(dirname "$0")/.."
runs=${1:-5}
load=()
for _ in $(seq "$(nproc)"); do
    yes > /dev/null &
    load+=($!)
done
trap 'kill "${load[@]}" 2>/dev/null' EXIT
for i in $(seq "$runs"); do
    start=$(date +%s)
    log=$(mktemp)
    bash tests/run.sh --no-fail-fast > "$log" 2>&1
    rc=$?
    failed=$(grep -E '^test .* FAILED$' "$log" | sed 's/ \.\.\. FAILED//; s/^test //' | tr '\n' ' ')
    echo "run $i: exit $rc, $(( $(date +%s) - start )) s, failed: ${failed:-none} (log $log)"
done
