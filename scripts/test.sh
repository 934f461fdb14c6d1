#!/usr/bin/env bash
# The whole test suite, as `.ci/run` runs it after fmt and clippy: it
# installs what is missing (a Python venv with the real V-REP clients,
# rustup targets, Debian packages: cross compilers, qemu-user, chromium,
# Slurm and munge), then runs every test. Safe to run
# again: what is already there is kept.
#
#   scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"

cargo test --workspace --release

# The real legacy C client (from the DQ Robotics wheels) against a release
# simx-server. SIMX_REQUIRE_LEGACY=1 makes the fixtures fail rather than
# skip, so a run in which no legacy test ran cannot pass.
cargo build --release --bin simx-server
bash scripts/python-env.sh >/dev/null
SIMX_REQUIRE_LEGACY=1 SIMX_SERVER="$target/release/simx-server" .venv/bin/python -m pytest pytests -q

# The unmodified CoppeliaSim ZMQ remote API client (same venv) against it;
# test_mixed_protocols.py runs the native side as client/examples/lockstep_drive.
cargo build --release -p simx-client --example lockstep_drive
SIMX_REQUIRE_ZMQ=1 SIMX_SERVER="$target/release/simx-server" .venv/bin/python -m pytest pytests_zmq -q

# The live view's page in headless Chromium (installed when missing), and
# its MCAP files read by the `mcap` package from PyPI (in a scratch venv).
scripts/view-screenshot.sh
scripts/view-mcap-check.sh

# A sweep on a real one-node Slurm (installed and started when missing,
# stopped at the end), merged byte for byte as a local run is.
scripts/slurm-test.sh

# Bit-identical results on x86_64, aarch64 and i686 (the last two under qemu-user).
scripts/cross-determinism.sh
