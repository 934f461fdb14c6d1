"""The 2018 thesis's step sequence, two legacy clients in lockstep, and DQ
Robotics' DQ_VrepInterface, through the unmodified legacy C client against
simx-server (skipped, or failed under SIMX_REQUIRE_LEGACY=1, without one;
see conftest.py). Values are checked, not only return codes."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

import legacy_client as lc

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "examples", "legacy"))

import thesis_loop  # noqa: E402

#: The scene's time step, ms (thesis_room: 50 ms, V-REP's default).
STEP_MS = 50
WHEELS = thesis_loop.WHEELS


def connect(api, address, cycle_ms=5):
    cid = api.start(address[0], address[1], wait=True, no_reconnect=True, timeout_ms=2000,
                    cycle_ms=cycle_ms)
    assert cid >= 0, "simxStart failed"
    return cid


def test_the_thesis_loop_drives_the_robot_and_is_deterministic(simx_server, legacy_api):
    host, port = simx_server["legacy"]
    first = thesis_loop.run(host, port, steps=40, forw_back=2.0, rot=0.5)
    again = thesis_loop.run(host, port, steps=40, forw_back=2.0, rot=0.5)
    # simxStopSimulation restores the scene: the second run repeats the first.
    assert first["position"] == again["position"]
    assert first["orientation"] == again["orientation"]
    still = thesis_loop.run(host, port, steps=40, forw_back=0.0, rot=0.0)
    moved = sum((a - b) ** 2 for a, b in zip(first["position"], still["position"])) ** 0.5
    assert moved > 0.05, (first, still)


def test_the_example_runs_as_a_script(simx_server, legacy_api):
    _, port = simx_server["legacy"]
    script = os.path.join(REPO, "examples", "legacy", "thesis_loop.py")
    out = subprocess.run([sys.executable, script, "--port", str(port), "--steps", "20"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("20 steps, "), out.stdout


def test_each_step_advances_the_simulation_time_by_one_time_step(simx_server, legacy_api):
    api = legacy_api
    cid = connect(api, simx_server["legacy"])
    try:
        handles = thesis_loop.youbot_init(api, cid)
        assert api.synchronous(cid, True) == lc.OK
        assert api.start_simulation(cid) == lc.OK
        times = []
        for _ in range(5):
            thesis_loop.drive(api, cid, handles, 1.0, 0.0, 0.0)
            assert api.synchronous_trigger(cid) == lc.OK
            assert api.get_ping_time(cid)[0] == lc.OK
            assert thesis_loop.scan(api, cid, handles) > 0
            times.append(api.simxGetLastCmdTime(cid))
        assert [b - a for a, b in zip(times, times[1:])] == [STEP_MS] * 4, times
    finally:
        api.finish(cid)


#: One lockstep client in a process of its own (the C client keeps one
#: connection per address and port per process): synchronous, then
#: trigger and ping N times, printing the simulation time after each.
STEPPER = """
import json, sys
import legacy_client as lc
api = lc.LegacyApi()
cid = api.start(sys.argv[1], int(sys.argv[2]), True, True, 2000, 5)
assert cid >= 0, "simxStart failed"
assert api.synchronous(cid, True) == lc.OK
print("ready", flush=True)
sys.stdin.readline()
times = []
for _ in range(int(sys.argv[3])):
    assert api.synchronous_trigger(cid) == lc.OK
    assert api.get_ping_time(cid)[0] == lc.OK
    times.append(api.simxGetLastCmdTime(cid))
print(json.dumps(times), flush=True)
api.finish(cid)
"""


def test_two_legacy_clients_step_in_lockstep(simx_server, legacy_api):
    import json

    host, port = simx_server["legacy"]
    steps = 10
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.abspath(__file__)))
    procs = [subprocess.Popen([sys.executable, "-c", STEPPER, host, str(port), str(steps)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
             for _ in range(2)]
    try:
        for p in procs:
            assert p.stdout.readline().strip() == "ready"
        # Both are stepping before the start: the barrier holds every step for both.
        cid = connect(legacy_api, (host, port))
        assert legacy_api.start_simulation(cid) == lc.OK
        legacy_api.finish(cid)
        for p in procs:
            p.stdin.write("go\n")
            p.stdin.flush()
        got = [json.loads(p.communicate(timeout=30)[0]) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    # Every trigger is one step, none missed or repeated, the same for both.
    for times in got:
        assert [y - x for x, y in zip(times, times[1:])] == [STEP_MS] * (steps - 1), times
    assert got[0] == got[1]
    assert all(p.returncode == 0 for p in procs)


def c_client_pose_after(api, address, steps, velocity):
    """The youBot's position after `steps` steps of every wheel at `velocity`."""
    cid = connect(api, address)
    try:
        handles = {w: api.get_object_handle(cid, w)[1] for w in WHEELS}
        _, robot = api.get_object_handle(cid, "youBot")
        assert api.synchronous(cid, True) == lc.OK
        assert api.start_simulation(cid) == lc.OK
        for w in WHEELS:
            assert api.set_joint_target_velocity(cid, handles[w], velocity, lc.BLOCKING) == lc.OK
        for _ in range(steps):
            assert api.synchronous_trigger(cid) == lc.OK
            assert api.get_ping_time(cid)[0] == lc.OK
        ret, position = api.get_object_position(cid, robot, -1)
        assert ret == lc.OK
        assert api.stop_simulation(cid) == lc.OK
        return position
    finally:
        api.finish(cid)


def test_dq_vrep_interface_drives_the_youbot_as_the_c_client_does(simx_server, legacy_api):
    vrep = pytest.importorskip("dqrobotics.interfaces.vrep")
    host, port = simx_server["legacy"]
    steps, velocity = 20, -3.0
    vi = vrep.DQ_VrepInterface()
    assert vi.connect(host, port, 100, 10), "DQ_VrepInterface.connect failed"
    try:
        vi.set_synchronous(True)
        vi.start_simulation()
        start = vi.get_object_pose("youBot")
        vi.set_joint_target_velocities(list(WHEELS), [velocity] * 4)
        for _ in range(steps):
            vi.trigger_next_simulation_step()
            vi.wait_for_simulation_step_to_end()
        pose = vi.get_object_pose("youBot")
        vi.stop_simulation()
    finally:
        vi.disconnect()
    # The translation of a unit dual quaternion pose, as a pure quaternion.
    t0 = start.translation().vec3()
    t = pose.translation().vec3()
    assert abs(t[0] - t0[0]) + abs(t[1] - t0[1]) > 0.05, (t0, t)
    expected = c_client_pose_after(legacy_api, simx_server["legacy"], steps, velocity)
    assert t[0] == pytest.approx(expected[0], abs=1e-5)
    assert t[1] == pytest.approx(expected[1], abs=1e-5)
