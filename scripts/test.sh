#!/usr/bin/env bash
# Runs every test of dynmesh on a fresh machine: Rust unit, integration and
# end-to-end tests, then the Python client's tests against a real daemon.
# Installs what it needs by itself (a Python venv in .venv with grpcio,
# pytest, numpy, pandas). Needs: cargo, python3 (>= 3.10).
set -euo pipefail
cd "$(dirname "$0")/.."

log() { printf '\n== %s\n' "$*"; }

if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
    log "installing python3-venv"
    if command -v apt-get >/dev/null; then
        (apt-get update -qq && apt-get install -y -qq python3-venv) || { echo "python3-venv is needed" >&2; exit 1; }
    fi
fi
if [ ! -x .venv/bin/python ]; then
    log "creating .venv"
    python3 -m venv .venv
fi
log "installing Python test requirements"
.venv/bin/python -m pip install -q --disable-pip-version-check -r clients/python/requirements-test.txt
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -e clients/python

log "building binaries"
cargo build --locked --bins

log "Rust tests"
cargo test --locked --workspace

log "Python client tests"
DYNMESH_DAEMON_BIN="${CARGO_TARGET_DIR:-$PWD/target}/debug/dynmeshd" .venv/bin/python -m pytest -q clients/python/tests
