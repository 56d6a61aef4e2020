#!/usr/bin/env bash
# The README's test command: installs what the tests need beyond the Rust toolchain (Chromium
# for the browser tests, tests/replay.rs) and runs the whole workspace's tests in release.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${MFPRC_CHROMIUM:-}" ] && ! command -v chromium >/dev/null 2>&1 \
    && ! command -v chromium-browser >/dev/null 2>&1; then
  echo "== installing chromium (the browser tests need it)"
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
cargo test --release --workspace "$@"
