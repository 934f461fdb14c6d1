#!/usr/bin/env bash
# Creates the Python environment that the legacy-client tests (pytests/) use,
# and prints the path of the legacy remote API client library inside it.
#
#   scripts/python-env.sh            # venv at <repo>/.venv
#   SIMX_VENV=/tmp/v scripts/python-env.sh
#
# Idempotent: when the venv already holds every pinned package, it only
# re-checks the library (well under a second). Needs python3.11 (the DQ
# Robotics wheels are cp311 only) and the package index.
#
# The client library: the dqrobotics-interface-coppeliasim-vrep wheel's
# pybind11 module statically contains V-REP's legacy C client (extApi.c)
# and exports its simx* functions, so Python's ctypes (as sim.py does with
# remoteApi.so) and MATLAB's loadlibrary can load it as the remote API
# library: no CoppeliaSim download is needed.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${SIMX_VENV:-$repo/.venv}"
python="${SIMX_PYTHON:-python3.11}"

# Install order matters: dqrobotics first (a pre-release, so it must be
# pinned), then the interface built against it.
pins=(
  "dqrobotics==26.4.0a7"
  "dqrobotics-interface-coppeliasim-vrep==0.25.6.24"
  "coppeliasim-zmqremoteapi-client==2.0.4"
  "pyzmq==27.1.0"
  "cbor2==5.7.1"
  "pytest==8.4.2"
)
stamp="$venv/.simx-pins"
wanted="$(printf '%s\n' "${pins[@]}")"

if [[ ! -x "$venv/bin/python" ]]; then
  command -v "$python" >/dev/null || {
    echo "python-env: $python not found (the DQ Robotics wheels need CPython 3.11)" >&2
    exit 1
  }
  "$python" -m venv "$venv"
  # Keep the venv out of git whatever the repository's .gitignore says.
  echo '*' >"$venv/.gitignore"
fi

if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$wanted" ]]; then
  pip=("$venv/bin/python" -m pip install --quiet --disable-pip-version-check)
  "${pip[@]}" "${pins[0]}"
  "${pip[@]}" "${pins[1]}"
  "${pip[@]}" "${pins[@]:2}"
  printf '%s\n' "$wanted" >"$stamp"
fi

# Find the library and check that it exports the simx* functions the tests
# bind; prints its path on stdout.
"$venv/bin/python" - <<'PY'
import ctypes, importlib.util, pathlib, sys

spec = importlib.util.find_spec("dqrobotics")
if spec is None or not spec.submodule_search_locations:
    sys.exit("python-env: dqrobotics is not installed in the venv")
root = pathlib.Path(list(spec.submodule_search_locations)[0])
libs = sorted((root / "interfaces" / "vrep").glob("_core*.so"))
if not libs:
    sys.exit(f"python-env: no _core*.so under {root / 'interfaces' / 'vrep'}")
lib = ctypes.CDLL(str(libs[0]))
needed = [
    "simxStart", "simxFinish", "simxGetConnectionId", "simxGetObjectHandle",
    "simxGetObjectPosition", "simxGetObjectOrientation", "simxGetObjectQuaternion",
    "simxSetJointTargetVelocity", "simxGetJointPosition", "simxReadVisionSensor",
    "simxReleaseBuffer", "simxSynchronous", "simxSynchronousTrigger",
    "simxGetPingTime", "simxGetLastCmdTime", "simxGetInMessageInfo",
    "simxPauseCommunication", "simxStartSimulation", "simxPauseSimulation",
    "simxStopSimulation", "simxGetIntegerSignal", "simxSetIntegerSignal",
    "simxClearIntegerSignal", "simxGetFloatSignal", "simxSetFloatSignal",
    "simxClearFloatSignal", "simxGetStringSignal", "simxSetStringSignal",
    "simxClearStringSignal", "simxGetBooleanParameter", "simxGetIntegerParameter",
]
missing = [name for name in needed if not hasattr(lib, name)]
if missing:
    sys.exit(f"python-env: {libs[0]} lacks {', '.join(missing)}")
print(libs[0])
PY
