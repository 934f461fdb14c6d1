"""Fixtures: a real simx-server with its ZMQ listener on a free port.

The server binary is $SIMX_SERVER (default: target/release/simx-server).
Without it the tests skip, unless SIMX_REQUIRE_ZMQ=1, when they fail.
"""

import os
import subprocess
import threading
from pathlib import Path

import pytest
from coppeliasim_zmqremoteapi_client import RemoteAPIClient

ROOT = Path(__file__).resolve().parent.parent
REQUIRED = os.environ.get("SIMX_REQUIRE_ZMQ") == "1"


def server_binary():
    path = os.environ.get("SIMX_SERVER")
    if path:
        return Path(path)
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    return Path(target) / "release" / "simx-server"


def unavailable(why):
    if REQUIRED:
        pytest.fail(f"SIMX_REQUIRE_ZMQ=1: {why}")
    pytest.skip(why)


class Server:
    """A running simx-server; `port` is its ZMQ port."""

    def __init__(self, scene="thesis_room", extra=(), legacy=False):
        binary = server_binary()
        if not binary.exists():
            unavailable(f"no simx-server at {binary}")
        args = [str(binary), "--scene", scene, "--port", "0", "--zmq-port", "0", "--mode", "sync", *extra]
        help_text = subprocess.run([str(binary), "--help"], capture_output=True, text=True).stdout
        if "--legacy-port" in help_text:
            args += ["--legacy-port", "0" if legacy else "off"]
        elif legacy:
            unavailable("this simx-server has no legacy listener")
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.port = None  # ZMQ
        self.native_port = None
        self.legacy_port = None
        found = threading.Event()

        def read():
            for line in self.proc.stdout:
                port = int(line.rsplit(":", 1)[1]) if ":" in line else None
                if line.startswith("listening on "):
                    self.native_port = port
                elif line.startswith("legacy listening on "):
                    self.legacy_port = port
                elif line.startswith("zmq listening on "):
                    self.port = port
                if self.port and self.native_port and (self.legacy_port or not legacy):
                    found.set()

        threading.Thread(target=read, daemon=True).start()
        if not found.wait(20):
            self.stop()
            unavailable("the server printed no `zmq listening on` line within 20 s")

    def client(self):
        return RemoteAPIClient(host="127.0.0.1", port=self.port)

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


@pytest.fixture
def server():
    s = Server()
    yield s
    s.stop()


@pytest.fixture
def sim(server):
    return server.client().require("sim")
