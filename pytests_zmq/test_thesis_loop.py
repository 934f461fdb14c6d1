"""examples/zmq/thesis_loop.py runs against the ZMQ listener."""

import json
import math
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "zmq" / "thesis_loop.py"


def test_thesis_loop_scans_drives_and_steps(server):
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--port", str(server.port), "--steps", "60"],
        capture_output=True, text=True, timeout=120, check=True,
    ).stdout
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["steps"] == 60
    assert math.isclose(summary["sim_time"], 60 * 0.05, abs_tol=1e-9)
    assert summary["cells_seen"] > 10, "the lasers saw walls"
    x, y, _ = summary["pose"]
    assert math.isfinite(x) and math.isfinite(y)
    assert summary["turning_steps"] < 60, "it drove some of the time"
