#!/usr/bin/env bash
# The replay figure of docs/replay.md and the README: Table 2's procedure with a replay, and a
# headless-Chromium screenshot of closed loop A at t = 150 s. Run from the repository root
# after `cargo build --release` (Chromium: `apt-get install chromium`).
set -euo pipefail
OUT=${OUT:-results/replay}
mkdir -p "$OUT"
target/release/mfprc reproduce --out "$OUT" --replay "$OUT/table2.html"
chromium --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader \
  --window-size=1200,800 --virtual-time-budget=5000 \
  --user-data-dir="$(mktemp -d)" \
  --screenshot="$OUT/table2-closed-a.png" \
  "file://$(realpath "$OUT/table2.html")#segment=2&t=150&play=0" 2>/dev/null
ls -l "$OUT/table2.html" "$OUT/table2-closed-a.png"
