#!/usr/bin/env bash
# The live view in a real browser: serves a synthetic scene with
# view/examples/view-demo.rs, loads the page in headless Chromium (Debian's
# `chromium`, installed when missing), takes a screenshot and checks its
# pixels with view-check-screenshot.py: the robot drawn where the server
# says, laser hits on walls, the explorer's map partly filled.
# Usage: scripts/view-screenshot.sh [OUT.png]   (CARGO_TARGET_DIR is honoured)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-${TMPDIR:-/tmp}/simx-view-screenshot.png}
target=${CARGO_TARGET_DIR:-target}
width=1000 height=800

if ! command -v chromium >/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
cargo build --release -q -p simx-view --example view-demo
work=$(mktemp -d)
"$target/release/examples/view-demo" thesis_room 0 --still >"$work/demo.out" &
demo=$!
trap 'kill $demo 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 100); do
    grep -q '^listening on ' "$work/demo.out" && break
    sleep 0.1
done
addr=$(sed -n 's/^listening on //p' "$work/demo.out")
[ -n "$addr" ] || { echo "view-screenshot: the demo did not start" >&2; exit 1; }

chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --force-device-scale-factor=1 --hide-scrollbars \
    --user-data-dir="$work/profile" --virtual-time-budget=5000 \
    --window-size=$width,$height --screenshot="$out" "http://$addr/?once" 2>"$work/chromium.log" ||
    { cat "$work/chromium.log" >&2; exit 1; }
python3 scripts/view-check-screenshot.py "$out" "http://$addr" $width $height
