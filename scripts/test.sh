#!/usr/bin/env bash
# The whole test suite: the Rust tests, then the legacy-client tests
# (pytests/) with the real legacy C client against a release simx-server.
# SIMX_REQUIRE_LEGACY=1 makes the Python fixtures fail rather than skip,
# so a run in which no legacy test ran cannot pass.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
cargo test --workspace --release
cargo build --release --bin simx-server
bash scripts/python-env.sh >/dev/null
SIMX_REQUIRE_LEGACY=1 SIMX_SERVER="$target/release/simx-server" .venv/bin/python -m pytest pytests -q
