#!/usr/bin/env bash
# The whole test suite, as `.ci/run` runs it after fmt and clippy: it
# installs what is missing (rustup targets, Debian packages), then runs
# every test. Safe to run again: what is already there is kept.
#
#   scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --workspace --release
# The unmodified CoppeliaSim ZMQ remote API client against the real server.
cargo build --release -p simx-server --bin simx-server
python="$(scripts/python-zmq-env.sh)"
target="${CARGO_TARGET_DIR:-target}"
SIMX_SERVER="$target/release/simx-server" SIMX_REQUIRE_ZMQ=1 "$python" -m pytest -q pytests_zmq
# Bit-identical results on x86_64, aarch64 and i686 (the last two under qemu-user).
scripts/cross-determinism.sh
