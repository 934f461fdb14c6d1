#!/usr/bin/env bash
# MCAP files checked by an independent reader, the `mcap` package from PyPI
# (installed in a scratch venv outside the repository: $SIMX_VIEW_VENV, by
# default $TMPDIR/simx-view-venv): a synthetic run written by
# view/examples/mcap-demo.rs (view-mcap-check.py), then a real thesis_room
# exploration, `simx-explore --mcap`, whose message counts and time span
# must match its summary (view-mcap-explore.py).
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
cargo build --release -q --bin simx-explore
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
expected=$("$target/release/examples/mcap-demo" "$work/run.mcap" "$steps")
"$venv/bin/python" scripts/view-mcap-check.py "$work/run.mcap" "$expected"
"$target/release/simx-explore" --scene thesis_room --mcap "$work/explore.mcap" --out "$work/out" --json >/dev/null 2>"$work/explore.err"
"$venv/bin/python" scripts/view-mcap-explore.py "$work/explore.mcap" "$work/out/summary.json"
