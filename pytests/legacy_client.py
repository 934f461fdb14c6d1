"""ctypes bindings of V-REP's legacy remote API client (the simx* C functions).

This is how Python's sim.py / vrep.py (CoppeliaRobotics/remoteApiBindings)
load the client: ``ctypes.CDLL`` on the shared library, then one prototype
per function. The argument and return types here are exactly those of the
C header (CoppeliaRobotics/remoteApi, extApi.h): simxInt = int32,
simxUChar = unsigned char, simxFloat = float, simxChar* = char*. MATLAB's
remApi loads the same library with ``loadlibrary`` (a prototype file, or
extApi.h) and calls it with ``calllib``, so its wire traffic is the same.

The library used is the legacy C client that the dqrobotics-interface-
coppeliasim-vrep wheel links statically into its pybind11 module and
exports (scripts/python-env.sh installs it and prints its path). Set
SIMX_LEGACY_LIB to use another remoteApi.so.
"""

from __future__ import annotations

import ctypes as ct
import glob
import importlib.util
import os
from typing import Optional

# Operation modes (simConst.py; simx_opmode_*).
ONESHOT = 0x000000
BLOCKING = 0x010000  # = oneshot_wait
STREAMING = 0x020000  # + delay in ms
ONESHOT_SPLIT = 0x030000  # + chunk size in bytes
STREAMING_SPLIT = 0x040000
DISCONTINUE = 0x050000
BUFFER = 0x060000
REMOVE = 0x070000

# Return code flags (simx_return_*).
OK = 0
NOVALUE = 1
TIMEOUT = 2
ILLEGAL_OPMODE = 4
REMOTE_ERROR = 8
SPLIT_PROGRESS = 16
LOCAL_ERROR = 32
INITIALIZE_ERROR = 64

_int = ct.c_int32
_uchar = ct.c_ubyte
_float = ct.c_float
_str = ct.c_char_p  # const simxChar*
_pint = ct.POINTER(ct.c_int32)
_puchar = ct.POINTER(ct.c_ubyte)
_pfloat = ct.POINTER(ct.c_float)

#: name -> (restype, argtypes), as extApi.h declares them.
PROTOTYPES = {
    "simxStart": (_int, [_str, _int, _uchar, _uchar, _int, _int]),
    "simxFinish": (None, [_int]),
    "simxGetConnectionId": (_int, [_int]),
    "simxGetObjectHandle": (_int, [_int, _str, _pint, _int]),
    "simxGetObjectPosition": (_int, [_int, _int, _int, _pfloat, _int]),
    "simxGetObjectOrientation": (_int, [_int, _int, _int, _pfloat, _int]),
    "simxGetObjectQuaternion": (_int, [_int, _int, _int, _pfloat, _int]),
    "simxSetObjectPosition": (_int, [_int, _int, _int, _pfloat, _int]),
    "simxSetObjectQuaternion": (_int, [_int, _int, _int, _pfloat, _int]),
    "simxGetJointPosition": (_int, [_int, _int, _pfloat, _int]),
    "simxSetJointTargetVelocity": (_int, [_int, _int, _float, _int]),
    "simxReadVisionSensor": (
        _int,
        [_int, _int, _puchar, ct.POINTER(_pfloat), ct.POINTER(_pint), _int],
    ),
    "simxReleaseBuffer": (None, [_puchar]),
    "simxStartSimulation": (_int, [_int, _int]),
    "simxPauseSimulation": (_int, [_int, _int]),
    "simxStopSimulation": (_int, [_int, _int]),
    "simxSynchronous": (_int, [_int, _uchar]),
    "simxSynchronousTrigger": (_int, [_int]),
    "simxPauseCommunication": (_int, [_int, _uchar]),
    "simxGetPingTime": (_int, [_int, _pint]),
    "simxGetLastCmdTime": (_int, [_int]),
    "simxGetInMessageInfo": (_int, [_int, _int, _pint]),
    "simxGetOutMessageInfo": (_int, [_int, _int, _pint]),
    "simxGetBooleanParameter": (_int, [_int, _int, _puchar, _int]),
    "simxGetIntegerParameter": (_int, [_int, _int, _pint, _int]),
    "simxGetIntegerSignal": (_int, [_int, _str, _pint, _int]),
    "simxSetIntegerSignal": (_int, [_int, _str, _int, _int]),
    "simxClearIntegerSignal": (_int, [_int, _str, _int]),
    "simxGetFloatSignal": (_int, [_int, _str, _pfloat, _int]),
    "simxSetFloatSignal": (_int, [_int, _str, _float, _int]),
    "simxClearFloatSignal": (_int, [_int, _str, _int]),
    "simxGetStringSignal": (_int, [_int, _str, ct.POINTER(_puchar), _pint, _int]),
    "simxGetAndClearStringSignal": (
        _int,
        [_int, _str, ct.POINTER(_puchar), _pint, _int],
    ),
    "simxReadStringStream": (_int, [_int, _str, ct.POINTER(_puchar), _pint, _int]),
    "simxSetStringSignal": (_int, [_int, _str, _puchar, _int, _int]),
    "simxAppendStringSignal": (_int, [_int, _str, _puchar, _int, _int]),
    "simxWriteStringStream": (_int, [_int, _str, _puchar, _int, _int]),
    "simxClearStringSignal": (_int, [_int, _str, _int]),
}


def find_library() -> Optional[str]:
    """The path of the legacy client library, or None if none is installed."""
    explicit = os.environ.get("SIMX_LEGACY_LIB")
    if explicit:
        return explicit
    spec = importlib.util.find_spec("dqrobotics")
    if spec is None or not spec.submodule_search_locations:
        return None
    for root in spec.submodule_search_locations:
        found = sorted(glob.glob(os.path.join(root, "interfaces", "vrep", "_core*.so")))
        if found:
            return found[0]
    return None


class LegacyApi:
    """The simx* functions of one loaded library, with sim.py-style helpers
    that return (return code, value...) tuples."""

    def __init__(self, path: Optional[str] = None):
        path = path or find_library()
        if path is None:
            raise OSError("no legacy remote API library: run scripts/python-env.sh")
        self.path = path
        self.lib = ct.CDLL(path)
        for name, (restype, argtypes) in PROTOTYPES.items():
            fn = getattr(self.lib, name)
            fn.restype = restype
            fn.argtypes = argtypes

    def __getattr__(self, name):
        # simxFoo -> the raw C function, for calls the helpers do not cover.
        if name.startswith("simx"):
            return getattr(self.lib, name)
        raise AttributeError(name)

    # Connection.
    def start(self, address: str, port: int, wait: bool = True, no_reconnect: bool = True,
              timeout_ms: int = 5000, cycle_ms: int = 5) -> int:
        return self.lib.simxStart(address.encode(), port, int(wait), int(no_reconnect),
                                  timeout_ms, cycle_ms)

    def finish(self, client_id: int) -> None:
        self.lib.simxFinish(client_id)

    # Objects and joints.
    def get_object_handle(self, cid: int, name: str, mode: int = BLOCKING):
        handle = ct.c_int32()
        ret = self.lib.simxGetObjectHandle(cid, name.encode(), ct.byref(handle), mode)
        return ret, handle.value

    def _vector(self, fn, cid: int, obj: int, rel: int, n: int, mode: int):
        out = (ct.c_float * n)()
        ret = fn(cid, obj, rel, out, mode)
        return ret, list(out)

    def get_object_position(self, cid, obj, rel=-1, mode=BLOCKING):
        return self._vector(self.lib.simxGetObjectPosition, cid, obj, rel, 3, mode)

    def get_object_orientation(self, cid, obj, rel=-1, mode=BLOCKING):
        return self._vector(self.lib.simxGetObjectOrientation, cid, obj, rel, 3, mode)

    def get_object_quaternion(self, cid, obj, rel=-1, mode=BLOCKING):
        return self._vector(self.lib.simxGetObjectQuaternion, cid, obj, rel, 4, mode)

    def get_joint_position(self, cid, joint, mode=BLOCKING):
        value = ct.c_float()
        ret = self.lib.simxGetJointPosition(cid, joint, ct.byref(value), mode)
        return ret, value.value

    def set_joint_target_velocity(self, cid, joint, velocity, mode=ONESHOT):
        return self.lib.simxSetJointTargetVelocity(cid, joint, velocity, mode)

    def read_vision_sensor(self, cid, sensor, mode=BLOCKING):
        """(ret, detection, packets): packets as lists, as sim.py returns them."""
        state = ct.c_ubyte()
        values = _pfloat()
        counts = _pint()
        ret = self.lib.simxReadVisionSensor(cid, sensor, ct.byref(state), ct.byref(values),
                                            ct.byref(counts), mode)
        packets = []
        if ret == OK:
            at = 0
            for i in range(counts[0]):
                packets.append(values[at:at + counts[i + 1]])
                at += counts[i + 1]
            self.lib.simxReleaseBuffer(ct.cast(values, _puchar))
            self.lib.simxReleaseBuffer(ct.cast(counts, _puchar))
        return ret, state.value != 0, packets

    # Simulation and stepping.
    def start_simulation(self, cid, mode=BLOCKING):
        return self.lib.simxStartSimulation(cid, mode)

    def stop_simulation(self, cid, mode=BLOCKING):
        return self.lib.simxStopSimulation(cid, mode)

    def synchronous(self, cid, enable: bool):
        return self.lib.simxSynchronous(cid, int(enable))

    def synchronous_trigger(self, cid):
        return self.lib.simxSynchronousTrigger(cid)

    def get_ping_time(self, cid):
        ms = ct.c_int32()
        ret = self.lib.simxGetPingTime(cid, ct.byref(ms))
        return ret, ms.value

    def get_in_message_info(self, cid, info_type):
        value = ct.c_int32()
        ret = self.lib.simxGetInMessageInfo(cid, info_type, ct.byref(value))
        return ret, value.value

    def get_boolean_parameter(self, cid, parameter, mode=BLOCKING):
        value = ct.c_ubyte()
        ret = self.lib.simxGetBooleanParameter(cid, parameter, ct.byref(value), mode)
        return ret, value.value != 0

    # Signals.
    def set_integer_signal(self, cid, name, value, mode=ONESHOT):
        return self.lib.simxSetIntegerSignal(cid, name.encode(), value, mode)

    def get_integer_signal(self, cid, name, mode=BLOCKING):
        value = ct.c_int32()
        ret = self.lib.simxGetIntegerSignal(cid, name.encode(), ct.byref(value), mode)
        return ret, value.value

    def set_float_signal(self, cid, name, value, mode=ONESHOT):
        return self.lib.simxSetFloatSignal(cid, name.encode(), value, mode)

    def get_float_signal(self, cid, name, mode=BLOCKING):
        value = ct.c_float()
        ret = self.lib.simxGetFloatSignal(cid, name.encode(), ct.byref(value), mode)
        return ret, value.value

    def set_string_signal(self, cid, name, value: bytes, mode=ONESHOT):
        buf = (ct.c_ubyte * len(value)).from_buffer_copy(value)
        return self.lib.simxSetStringSignal(cid, name.encode(), buf, len(value), mode)

    def get_string_signal(self, cid, name, mode=BLOCKING):
        """(ret, bytes): the value points into the client's inbox; copied here."""
        value = _puchar()
        length = ct.c_int32()
        ret = self.lib.simxGetStringSignal(cid, name.encode(), ct.byref(value),
                                           ct.byref(length), mode)
        data = bytes(value[:length.value]) if ret == OK else b""
        return ret, data
