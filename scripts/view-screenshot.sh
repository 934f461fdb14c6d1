#!/usr/bin/env bash
# The live view in a real browser: runs `simx-explore --view 127.0.0.1:0
# --hold` (a free port; it prints `view listening on ADDR:PORT` on stderr)
# for 60 s of simulated time, so that the page then holds the end of a
# partly explored room; loads the page in headless Chromium (Debian's
# `chromium`, installed when missing), takes a screenshot and checks its
# pixels with view-check-screenshot.py against what the server says: the
# robot drawn where it is, laser hits on walls, the explorer's map partly
# filled.
# Usage: scripts/view-screenshot.sh [OUT.png]   (CARGO_TARGET_DIR is honoured)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-${TMPDIR:-/tmp}/simx-view-screenshot.png}
target=${CARGO_TARGET_DIR:-target}
width=1000 height=800

if ! command -v chromium >/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
cargo build --release -q --bin simx-explore
work=$(mktemp -d)
"$target/release/simx-explore" --view 127.0.0.1:0 --hold --max-sim-time 60 --out "$work/out" \
    >"$work/explore.out" 2>"$work/explore.err" &
explorer=$!
trap 'kill $explorer 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 600); do
    grep -q 'view stays up' "$work/explore.err" && break
    kill -0 $explorer 2>/dev/null || break
    sleep 0.1
done
addr=$(sed -n 's/^view listening on //p' "$work/explore.err")
grep -q 'view stays up' "$work/explore.err" && [ -n "$addr" ] ||
    { echo "view-screenshot: the exploration did not start or end" >&2; cat "$work/explore.err" >&2; exit 1; }

chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --force-device-scale-factor=1 --hide-scrollbars \
    --user-data-dir="$work/profile" --virtual-time-budget=5000 \
    --window-size=$width,$height --screenshot="$out" "http://$addr/?once" 2>"$work/chromium.log" ||
    { cat "$work/chromium.log" >&2; exit 1; }
python3 scripts/view-check-screenshot.py "$out" "http://$addr" $width $height
