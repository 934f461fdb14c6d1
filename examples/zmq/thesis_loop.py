#!/usr/bin/env python3
"""The skeleton of the thesis's chapter 6 loop ("Robotic application of
navigation", 2018) against the ZMQ remote API: every step, scan with both
fastHokuyo sensors, mark the hits in a coarse occupancy set, drive (ahead
while the way is clear, else turn on the spot), and step.

Run against a simx server (or CoppeliaSim with the TRS scene):

    simx-server --mode sync &          # ZMQ on port 23000
    python3 examples/zmq/thesis_loop.py --steps 200

It prints one JSON line: steps, simulated time, the final pose, cells seen.
The wheel mixing and limits are TRS's youbot_drive.m (ULgRobotics/trs);
the Hokuyo signal and the two sub-sensors are youbot_hokuyo_init.m's.
"""

import argparse
import json
import math

from coppeliasim_zmqremoteapi_client import RemoteAPIClient

WHEELS = ["fl", "rl", "rr", "fr"]
CELL = 0.25  # m, occupancy cell size
CLEAR = 0.8  # m, free range needed ahead to drive on
NO_HIT = 4.9999  # m, a distance at or past this is no contact


def handles(sim, robot):
    """The youBot's wheel joints, its centre frame and the two laser halves."""
    return {
        "wheels": [sim.getObject(f"/{robot}/rollingJoint_{w}") for w in WHEELS],
        "ref": sim.getObject(f"/{robot}/youBot_center"),
        "hokuyo": [sim.getObject(f"/{robot}/fastHokuyo_sensor{i}") for i in (1, 2)],
    }


def drive(sim, h, forw_back, left_right, rot):
    """youbot_drive without its ramp: scaled, clamped, mixed onto the wheels."""
    f, l, r = 20 * forw_back, 20 * left_right, 10 * rot
    norm = math.hypot(f, l)
    if norm > 12:
        f, l = f * 12 / norm, l * 12 / norm
    r = max(-4.0, min(4.0, r))
    targets = [-f - l + r, -f + l + r, -f - l - r, -f + l - r]
    for joint, v in zip(h["wheels"], targets):
        sim.setJointTargetVelocity(joint, v)


def rotate(q, v):
    """`v` rotated by the unit quaternion `q` = [x, y, z, w] (CoppeliaSim's order)."""
    x, y, z, w = q
    tx, ty, tz = 2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])
    return (
        v[0] + w * tx + y * tz - z * ty,
        v[1] + w * ty + z * tx - x * tz,
        v[2] + w * tz + x * ty - y * tx,
    )


def scan(sim, h):
    """Both halves' contacts as world (x, y), and the nearest range ahead
    (rays within 15° of the driving direction, the sensors' shared edge)."""
    hits, ahead = [], math.inf
    for k, sensor in enumerate(h["hokuyo"]):
        res = sim.readVisionSensor(sensor)
        if not isinstance(res, (list, tuple)) or len(res) < 3:
            continue
        packet = res[2]
        pos = sim.getObjectPosition(sensor, -1)
        q = sim.getObjectQuaternion(sensor, -1)
        rays = list(range(2, len(packet) - 3, 4))
        # Sensor 1 sweeps towards −y, sensor 2 away from it: the edge rays look ahead.
        edge = rays[-len(rays) // 8:] if k == 0 else rays[: len(rays) // 8]
        for i in rays:
            point, dist = packet[i : i + 3], packet[i + 3]
            if dist < NO_HIT:
                wx, wy, _ = rotate(q, point)
                hits.append((pos[0] + wx, pos[1] + wy))
            if i in edge:
                ahead = min(ahead, dist)
    return hits, ahead


def run(port, steps, robot="youBot"):
    sim = RemoteAPIClient(host="127.0.0.1", port=port).require("sim")
    sim.setInt32Signal("handle_xy_sensor", 2)
    h = handles(sim, robot)
    sim.setStepping(True)
    sim.startSimulation()
    seen = set()
    turns = 0
    for _ in range(steps):
        hits, ahead = scan(sim, h)
        seen.update((math.floor(x / CELL), math.floor(y / CELL)) for x, y in hits)
        if ahead > CLEAR:
            drive(sim, h, -0.3, 0.0, 0.0)  # the Hokuyo looks along −y: forward is negative
        else:
            drive(sim, h, 0.0, 0.0, 0.4)
            turns += 1
        sim.step()
    pose = sim.getObjectPosition(h["ref"], -1)
    yaw = sim.getObjectOrientation(h["ref"], -1)[2]
    summary = {
        "steps": steps,
        "sim_time": sim.getSimulationTime(),
        "pose": [pose[0], pose[1], yaw],
        "cells_seen": len(seen),
        "turning_steps": turns,
    }
    sim.stopSimulation()
    return summary


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--port", type=int, default=23000)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    print(json.dumps(run(args.port, args.steps)))


if __name__ == "__main__":
    main()
