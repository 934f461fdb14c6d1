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
# pip freeze spells names with underscores and any case; compare normalised.
have="$("$venv/bin/python" -m pip freeze 2>/dev/null | tr '_A-Z' '-a-z')"
for pin in "${want[@]}"; do
    if ! grep -qx -- "$pin" <<<"$have"; then
        "$venv/bin/python" -m pip install --quiet "${want[@]}" >&2
        break
    fi
done
echo "$venv/bin/python"
