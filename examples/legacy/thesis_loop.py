"""The skeleton of the 2018 thesis's chapter 6 loop (scan, drive, trigger),
through V-REP's unmodified legacy C client, against simx-server's legacy
listener:

    .venv/bin/python examples/legacy/thesis_loop.py --port 19997

What it sends is what the TRS youBot toolbox sends (youbot_init.m,
youbot_hokuyo_init.m, youbot_hokuyo.m, youbot_drive.m): the handles, the
Hokuyo's ``handle_xy_sensor`` signal, stepping mode, the pose and both
Hokuyo sensors streamed, then per step the four wheel velocities in one
paused-communication batch, a trigger, a ping, and buffer reads of the
pose and both sensors. It prints one line: steps, steps/s, final pose.
Exits 0 when every call answered as it should, 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "pytests"))

import legacy_client as lc  # noqa: E402

WHEELS = ("rollingJoint_fl", "rollingJoint_rl", "rollingJoint_rr", "rollingJoint_fr")


class LoopError(RuntimeError):
    """A call that did not answer as the toolbox expects."""


def check(ret: int, what: str) -> None:
    if ret != lc.OK:
        raise LoopError(f"{what}: return code {ret}")


def youbot_init(api: lc.LegacyApi, cid: int) -> dict:
    """Handles, streams and the Hokuyo signal, as youbot_init.m does."""
    handles = {}
    for name in ("youBot_ref", "fastHokuyo_sensor1", "fastHokuyo_sensor2") + WHEELS:
        ret, handles[name] = api.get_object_handle(cid, name)
        check(ret, f"handle of {name}")
    # The Hokuyo sends its points in the robot's frame (youbot_hokuyo_init.m).
    check(api.set_integer_signal(cid, "handle_xy_sensor", 2, lc.BLOCKING), "handle_xy_sensor")
    ref = handles["youBot_ref"]
    api.get_object_position(cid, ref, -1, lc.STREAMING)
    api.get_object_orientation(cid, ref, -1, lc.STREAMING)
    for sensor in ("fastHokuyo_sensor1", "fastHokuyo_sensor2"):
        api.read_vision_sensor(cid, handles[sensor], lc.STREAMING)
    return handles


def drive(api: lc.LegacyApi, cid: int, handles: dict, forw_back: float, left_right: float,
          rot: float) -> None:
    """youbot_drive.m: the four wheel velocities in one message."""
    velocities = (
        -forw_back - left_right + rot,
        -forw_back + left_right + rot,
        -forw_back - left_right - rot,
        -forw_back + left_right - rot,
    )
    api.simxPauseCommunication(cid, 1)
    for wheel, velocity in zip(WHEELS, velocities):
        api.set_joint_target_velocity(cid, handles[wheel], velocity, lc.ONESHOT)
    api.simxPauseCommunication(cid, 0)


def scan(api: lc.LegacyApi, cid: int, handles: dict) -> int:
    """youbot_hokuyo.m: both sensors from the buffer; the number of points."""
    points = 0
    for sensor in ("fastHokuyo_sensor1", "fastHokuyo_sensor2"):
        ret, _, packets = api.read_vision_sensor(cid, handles[sensor], lc.BUFFER)
        check(ret, f"buffer read of {sensor}")
        if len(packets) != 2 or len(packets[1]) < 2:
            raise LoopError(f"{sensor}: packets of sizes {[len(p) for p in packets]}")
        width, height = int(packets[1][0]), int(packets[1][1])
        points += width * height
    return points


def pose(api: lc.LegacyApi, cid: int, handles: dict) -> tuple[list, list]:
    """The robot's streamed position and orientation."""
    ret, position = api.get_object_position(cid, handles["youBot_ref"], -1, lc.BUFFER)
    check(ret, "buffer read of the position")
    ret, orientation = api.get_object_orientation(cid, handles["youBot_ref"], -1, lc.BUFFER)
    check(ret, "buffer read of the orientation")
    return position, orientation


def run(host: str, port: int, steps: int, forw_back: float, rot: float, cycle_ms: int = 5) -> dict:
    """The loop; returns steps, steps/s and the final pose."""
    api = lc.LegacyApi()
    cid = api.start(host, port, wait=True, no_reconnect=True, timeout_ms=5000,
                    cycle_ms=cycle_ms)
    if cid < 0:
        raise LoopError(f"simxStart to {host}:{port} failed")
    try:
        handles = youbot_init(api, cid)
        check(api.synchronous(cid, True), "simxSynchronous")
        check(api.start_simulation(cid), "simxStartSimulation")
        started = time.perf_counter()
        for _ in range(steps):
            drive(api, cid, handles, forw_back, 0.0, rot)
            check(api.synchronous_trigger(cid), "simxSynchronousTrigger")
            check(api.get_ping_time(cid)[0], "simxGetPingTime")
            scan(api, cid, handles)
            pose(api, cid, handles)
        elapsed = time.perf_counter() - started
        position, orientation = pose(api, cid, handles)
        api.stop_simulation(cid)
        return {
            "steps": steps,
            "steps_per_s": steps / elapsed if elapsed > 0 else float("inf"),
            "position": position,
            "orientation": orientation,
        }
    finally:
        api.finish(cid)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=19997, help="the legacy listener's port")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--forw-back", type=float, default=2.0, help="wheel speed, rad/s")
    parser.add_argument("--rot", type=float, default=0.5, help="wheel speed, rad/s")
    parser.add_argument("--cycle-ms", type=int, default=5,
                        help="the client's communication cycle (simxStart's last argument)")
    args = parser.parse_args()
    try:
        out = run(args.host, args.port, args.steps, args.forw_back, args.rot, args.cycle_ms)
    except (LoopError, OSError) as e:
        print(f"thesis_loop: {e}", file=sys.stderr)
        return 1
    x, y, _ = out["position"]
    print(f"{out['steps']} steps, {out['steps_per_s']:.0f} steps/s, "
          f"final position ({x:.4f}, {y:.4f}) m, heading {out['orientation'][2]:.4f} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
