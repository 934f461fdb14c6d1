"""Fixtures for the legacy-client tests.

``legacy_api``: the ctypes binding of the legacy C client (skips when the
library is not installed: run scripts/python-env.sh and use its venv).

``legacy_server``: a simx-server on free ports, from the binary named by
SIMX_SERVER, started with ``--port 0 --legacy-port 0``. It yields the
(host, port) of the legacy listener, read from the server's line
``legacy listening on ADDR:PORT``. It skips, saying why, when SIMX_SERVER
is unset or when the server does not print that line (a server without the
legacy listener refuses the flag or never prints it).

With ``SIMX_REQUIRE_LEGACY=1`` (scripts/test.sh sets it) every such skip
is a failure instead, so that a run in which nothing ran cannot pass.
"""

from __future__ import annotations

import os
import queue
import re
import subprocess
import threading

import pytest

from legacy_client import LegacyApi, find_library

NATIVE_LINE = re.compile(r"listening on (\d+\.\d+\.\d+\.\d+):(\d+)")
LEGACY_LINE = re.compile(r"legacy listening on (\d+\.\d+\.\d+\.\d+):(\d+)")
#: How long the server may take to print its legacy address.
STARTUP_S = 10.0


def skip_or_fail(reason: str) -> None:
    """Skip with ``reason``, or fail with it under SIMX_REQUIRE_LEGACY=1."""
    if os.environ.get("SIMX_REQUIRE_LEGACY") == "1":
        pytest.fail(f"SIMX_REQUIRE_LEGACY=1 but {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def legacy_api() -> LegacyApi:
    path = find_library()
    if path is None:
        skip_or_fail("no legacy remote API library: run scripts/python-env.sh and its venv's pytest")
    return LegacyApi(path)


def _lines(stream, out: "queue.Queue[str | None]") -> None:
    for line in iter(stream.readline, ""):
        out.put(line)
    out.put(None)


@pytest.fixture
def legacy_server(simx_server):
    """The (host, port) of a fresh server's legacy listener."""
    return simx_server["legacy"]


@pytest.fixture
def simx_server():
    """A fresh server: ``{"legacy": (host, port), "native": (host, port)}``."""
    binary = os.environ.get("SIMX_SERVER")
    if not binary:
        skip_or_fail("SIMX_SERVER is not set (path of a simx-server binary with the legacy listener)")
    args = [binary, "--port", "0", "--legacy-port", "0", "--mode", "sync"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: "queue.Queue[str | None]" = queue.Queue()
    threading.Thread(target=_lines, args=(proc.stdout, lines), daemon=True).start()
    seen = []
    address = None
    native_address = None
    try:
        while address is None:
            try:
                line = lines.get(timeout=STARTUP_S)
            except queue.Empty:
                break
            if line is None:
                break
            seen.append(line.rstrip())
            native = NATIVE_LINE.match(line)
            if native:
                native_address = (native.group(1), int(native.group(2)))
            match = LEGACY_LINE.search(line)
            if match:
                address = (match.group(1), int(match.group(2)))
        if address is None:
            skip_or_fail(
                "simx-server printed no 'legacy listening on ADDR:PORT' line "
                f"(does it have the legacy listener?); it said: {' | '.join(seen[-5:])}"
            )
        yield {"legacy": address, "native": native_address}
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
