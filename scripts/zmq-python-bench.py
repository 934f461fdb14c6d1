#!/usr/bin/env python3
"""Steps per second of the unmodified Python ZMQ client against simx-server,
in stepping mode: per step `sim.step()`, the youBot's pose and both
fastHokuyo sensors' `readVisionSensor` (the issue's benchmark; not a test).

    target/release/simx-server --mode sync --port 0 --legacy-port off &
    .venv/bin/python scripts/zmq-python-bench.py --port 23000 --steps 3000

With --pose split, the pose is getObjectPosition + getObjectOrientation
(what code written for the legacy API does) instead of one getObjectPose.
Prints the steps/s, the median time of each kind of call, and, for
comparison, the median of `sim.getSimulationTime()` (the cheapest call:
almost all of it is the client and the round trip); the last line is JSON.
"""

import argparse
import json
import statistics
import time

from coppeliasim_zmqremoteapi_client import RemoteAPIClient


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=23000)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--pose", choices=["one", "split"], default="one")
    a = ap.parse_args()
    sim = RemoteAPIClient(host=a.host, port=a.port).require("sim")
    robot = sim.getObject("/youBot")
    sensors = [sim.getObject(f"/youBot/fastHokuyo_sensor{i}") for i in (1, 2)]
    sim.setInt32Signal("handle_xy_sensor", 2)  # the scene script's switch for the packets
    sim.setStepping(True)
    sim.startSimulation()
    times = {"step": [], "pose": [], "read": []}
    clock = time.perf_counter
    t0 = clock()
    for _ in range(a.steps):
        t1 = clock()
        sim.step()
        t2 = clock()
        if a.pose == "one":
            sim.getObjectPose(robot, -1)
        else:
            sim.getObjectPosition(robot, -1)
            sim.getObjectOrientation(robot, -1)
        t3 = clock()
        for s in sensors:
            sim.readVisionSensor(s)
        t4 = clock()
        times["step"].append(t2 - t1)
        times["pose"].append(t3 - t2)
        times["read"].append((t4 - t3) / 2)
    elapsed = clock() - t0
    cheap = []
    for _ in range(1000):
        t = clock()
        sim.getSimulationTime()
        cheap.append(clock() - t)
    sim.stopSimulation()
    calls = 1 + (1 if a.pose == "one" else 2) + 2
    med = {k: statistics.median(v) * 1e6 for k, v in times.items()}
    med["getSimulationTime"] = statistics.median(cheap) * 1e6
    rate = a.steps / elapsed
    print(
        f"python zmq client: {a.steps} steps ({calls} calls each) in {elapsed:.3f} s = {rate:.0f} steps/s; "
        + ", ".join(f"{k} {v:.0f} us" for k, v in med.items())
    )
    print(json.dumps({"steps": a.steps, "calls_per_step": calls, "steps_per_s": rate, "median_us": med}))


if __name__ == "__main__":
    main()
