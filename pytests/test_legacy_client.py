"""The legacy C client loads through ctypes, and behaves as V-REP's does
when no server listens."""

import ctypes
import socket
import time

import legacy_client


def closed_port() -> int:
    """A port on 127.0.0.1 that nothing listens on (just released by us)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_library_exports_every_bound_function(legacy_api):
    for name in legacy_client.PROTOTYPES:
        assert hasattr(legacy_api.lib, name), name
    # A known C entry point with the declared types answers as in extApi.c:
    # no simxStart for this id, so the connection id is -1.
    assert legacy_api.lib.simxGetConnectionId(3) == -1


def test_simx_start_to_a_closed_port_returns_minus_one_within_its_timeout(legacy_api):
    port = closed_port()
    timeout_ms = 500
    begin = time.monotonic()
    # As DQ connects: wait for the connection, do not retry once it failed.
    cid = legacy_api.start("127.0.0.1", port, wait=True, no_reconnect=True,
                           timeout_ms=timeout_ms, cycle_ms=5)
    elapsed = time.monotonic() - begin
    try:
        assert cid == -1
        assert elapsed < timeout_ms / 1000 + 1.0, f"took {elapsed:.2f} s"
    finally:
        legacy_api.finish(-1)


def test_calls_on_an_unstarted_client_return_the_initialize_error(legacy_api):
    handle = ctypes.c_int32(7)
    ret = legacy_api.lib.simxGetObjectHandle(0, b"youBot", ctypes.byref(handle),
                                             legacy_client.BLOCKING)
    assert ret == legacy_client.INITIALIZE_ERROR
    assert handle.value == 7
