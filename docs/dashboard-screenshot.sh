#!/usr/bin/env bash
# The dashboard figure of docs/dashboard.md: a coordinator with the dashboard and a worker, a
# finished and a running test-problem evolution, and a headless-Chromium screenshot of the
# finished one. Run from the repository root after `cargo build --release` (Chromium:
# `apt-get install chromium`). Writes results/dashboard/dashboard.png.
set -euo pipefail
B=$(realpath target/release)
OUT=$(realpath -m "${OUT:-results/dashboard}")
rm -rf "$OUT" && mkdir -p "$OUT" && cd "$OUT"
export MFPRC_TOKEN=screenshot-token
"$B/mfprc-coordinator" --listen 127.0.0.1:0 --addr-file addr --database db.sqlite \
  --http 127.0.0.1:0 --http-addr-file http > coordinator.log 2>&1 &
COORDINATOR=$!
trap 'kill $COORDINATOR ${WORKER:-} 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -s addr ] && break; sleep 0.1; done
"$B/mfprc-worker" --coordinator "$(cat addr)" --capacity 2 > worker.log 2>&1 &
WORKER=$!
spec() {
  printf 'name = "%s"\nseed = %s\n[evolution]\npopulation_size = 24\ngenerations = %s\n[evaluation]\nkind = "test_problem"\nproblem = "%s"\ncost_ms = 20\n' "$@"
}
spec zdt1-finished 1 15 zdt1 > finished.toml
spec dtlz2-running 2 400 dtlz2 > running.toml
"$B/mfprc" submit finished.toml --coordinator "$(cat addr)"
"$B/mfprc" watch 1 --coordinator "$(cat addr)" > /dev/null
"$B/mfprc" submit running.toml --coordinator "$(cat addr)"
sleep 3
chromium --headless --no-sandbox --window-size=1300,1100 --virtual-time-budget=4000 \
  --user-data-dir="$(mktemp -d)" --screenshot="$OUT/dashboard.png" \
  "http://$(cat http)/?token=$MFPRC_TOKEN#run=1&events_max_s=1" 2>/dev/null
ls -l "$OUT/dashboard.png"
