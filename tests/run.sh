#!/usr/bin/env bash
# The README's test command: installs what the tests need beyond the Rust toolchain (Chromium
# for the browser tests, tests/replay.rs), runs the whole workspace's tests in release, then
# installs the Python package as the README says (`pip install ./python`, into
# target/python-venv) and runs its tests (python/tests) against the binaries just built.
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

echo "== python: pip install ./python and pytest python/tests"
VENV=target/python-venv
if [ ! -x "$VENV/bin/python" ]; then
  if ! python3 -m venv "$VENV"; then
    # Debian's python3 keeps venv in a package of its own.
    SUDO=""
    if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-venv >/dev/null
    rm -rf "$VENV"
    python3 -m venv "$VENV"
  fi
fi
# The extension must reuse what `cargo test` just compiled (crates/python/Cargo.toml keeps the
# features the same): if maturin recompiles a workspace crate or rapier, the install costs
# about 12 minutes on 2 cores instead of 1, so say so and stop.
PIP_LOG=target/python-install.log
"$VENV/bin/pip" install -v --disable-pip-version-check "./python[test]" >"$PIP_LOG" 2>&1 \
  || { tail -n 40 "$PIP_LOG"; exit 1; }
RECOMPILED=$({ grep -oE 'Compiling (mfprc-[a-z]+|rapier3d|parry3d|faer) ' "$PIP_LOG" || true; } \
  | awk '$2 != "mfprc-python" {print $2}' | sort -u | paste -sd, - | sed 's/,/, /g')
if [ -n "$RECOMPILED" ]; then
  echo "the Python extension's build recompiled what cargo test had built: $RECOMPILED"
  echo "(its dependencies' features differ from the workspace's; see crates/python/Cargo.toml)"
  exit 1
fi
MFPRC_BIN_DIR="$PWD/target/release" "$VENV/bin/pytest" -q -p no:cacheprovider python/tests
