#!/usr/bin/env bash
# MCAP files checked by an independent reader: writes a synthetic run with
# view/examples/mcap-demo.rs and reads it with the `mcap` package from PyPI
# (installed in a scratch venv outside the repository: $SIMX_VIEW_VENV, by
# default $TMPDIR/simx-view-venv) through view-mcap-check.py.
# Usage: scripts/view-mcap-check.sh [STEPS]   (CARGO_TARGET_DIR is honoured)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-600}
target=${CARGO_TARGET_DIR:-target}
venv=${SIMX_VIEW_VENV:-${TMPDIR:-/tmp}/simx-view-venv}
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import mcap' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q mcap
fi
cargo build --release -q -p simx-view --example mcap-demo
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
expected=$("$target/release/examples/mcap-demo" "$work/run.mcap" "$steps")
"$venv/bin/python" scripts/view-mcap-check.py "$work/run.mcap" "$expected"
