#!/usr/bin/env bash
# Make (or reuse) .venv with the unmodified CoppeliaSim ZMQ remote API client
# and pytest, for pytests_zmq/. Idempotent; prints the venv's python.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/.venv"
python="${PYTHON:-python3.11}"
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv" >&2
fi
# The venv is not part of the repository.
echo '*' > "$venv/.gitignore"
want=(coppeliasim-zmqremoteapi-client==2.0.4 pyzmq==27.1.0 cbor2==5.7.1 pytest==8.4.2)
if ! "$venv/bin/python" -m pip freeze 2>/dev/null | grep -qx 'coppeliasim-zmqremoteapi-client==2.0.4'; then
    "$venv/bin/python" -m pip install --quiet "${want[@]}" >&2
fi
echo "$venv/bin/python"
