"""The unmodified CoppeliaSim ZMQ remote API client against simx."""

import math
import threading
import time

from conftest import Server

K = 20
WHEELS = ["fl", "rl", "rr", "fr"]


def drive(sim, robot="/youBot", speed=-2.0):
    for w in WHEELS:
        sim.setJointTargetVelocity(sim.getObject(f"{robot}/rollingJoint_{w}"), speed)


def drive_k_steps(sim):
    """Start in stepping mode, drive the youBot for K steps; its handle and start position."""
    robot = sim.getObject("/youBot")
    start = sim.getObjectPosition(robot, -1)
    sim.setStepping(True)
    sim.startSimulation()
    drive(sim)
    for _ in range(K):
        sim.step()
    return robot, start


def test_bootstrap(sim):
    assert sim.getSimulationTimeStep() > 0
    assert sim.getObject("/youBot") >= 0


def test_youbot_driven_in_stepping_mode(sim):
    robot, start = drive_k_steps(sim)
    dt = sim.getSimulationTimeStep()
    assert math.isclose(sim.getSimulationTime(), K * dt, abs_tol=1e-9)
    end = sim.getObjectPosition(robot, -1)
    assert math.hypot(end[0] - start[0], end[1] - start[1]) > 0.01
    sim.stopSimulation()


def test_velocities_are_the_pose_change_over_the_step(sim):
    robot = sim.getObject("/youBot")
    wheel = sim.getObject("/youBot/rollingJoint_fl")
    sim.setStepping(True)
    sim.startSimulation()
    assert sim.getObjectVelocity(robot) == ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    drive(sim)
    for _ in range(K):
        sim.step()
    before = sim.getObjectPosition(robot, -1)
    sim.step()
    after = sim.getObjectPosition(robot, -1)
    dt = sim.getSimulationTimeStep()
    linear, angular = sim.getObjectVelocity(robot)
    assert linear == sim.getVelocity(robot)[0]
    for k in range(3):
        assert math.isclose(linear[k] * dt, after[k] - before[k], abs_tol=1e-12)
    assert math.hypot(linear[0], linear[1]) > 0.05
    assert angular == [0.0, 0.0, 0.0]
    assert sim.getJointVelocity(wheel) == -2.0
    sim.stopSimulation()


def test_read_vision_sensor_on_both_hokuyo_sensors(sim):
    # The thesis's scene script fills the packets only with this signal set.
    sim.setInt32Signal("handle_xy_sensor", 2)
    sim.setStepping(True)
    sim.startSimulation()
    sim.step()
    for name in ["/youBot/fastHokuyo_sensor1", "/youBot/fastHokuyo_sensor2"]:
        result, packet1, packet2 = sim.readVisionSensor(sim.getObject(name))
        assert len(packet1) == 15
        assert len(packet2) > 4
        assert (len(packet2) - 2) % 4 == 0
    sim.stopSimulation()


def test_signals(sim):
    sim.setInt32Signal("handle_xy_sensor", 2)
    assert sim.getInt32Signal("handle_xy_sensor") == 2
    sim.setFloatSignal("f", 1.5)
    assert sim.getFloatSignal("f") == 1.5
    sim.setStringSignal("s", "hello")
    assert sim.getStringSignal("s") == "hello"
    sim.clearInt32Signal("handle_xy_sensor")
    assert sim.getInt32Signal("handle_xy_sensor") is None


def test_start_stop_start_is_a_fresh_world_and_stepping_again(sim):
    robot, start = drive_k_steps(sim)
    assert sim.getObjectPosition(robot, -1) != start
    sim.stopSimulation()
    assert sim.setStepping(True) == 0, "a stop switches stepping off"
    sim.startSimulation()
    assert sim.getSimulationTime() == 0.0
    assert sim.getObjectPosition(robot, -1) == start, "the world is fresh"
    sim.step()
    assert math.isclose(sim.getSimulationTime(), sim.getSimulationTimeStep())
    sim.stopSimulation()


def stepping_pair(server):
    """Two clients in stepping mode, the simulation started by the second."""
    stalled = server.client().require("sim")
    going = server.client().require("sim")
    stalled.setStepping(True)
    going.setStepping(True)
    going.startSimulation()
    return stalled, going


def test_two_zmq_clients_in_lockstep(server):
    b, a = stepping_pair(server)
    seen = []

    def run(sim, tag):
        for _ in range(K):
            sim.step()
            seen.append((tag, round(sim.getSimulationTime() / sim.getSimulationTimeStep())))

    ta = threading.Thread(target=run, args=(a, "a"))
    tb = threading.Thread(target=run, args=(b, "b"))
    ta.start()
    tb.start()
    ta.join(30)
    tb.join(30)
    assert not ta.is_alive() and not tb.is_alive()
    for tag in "ab":
        steps = [s for t, s in seen if t == tag]
        assert steps == list(range(1, K + 1)), (tag, steps)
    a.stopSimulation()


def test_a_stalled_stepping_client_is_dropped_after_the_client_timeout():
    server = Server(extra=["--client-timeout", "1"])
    try:
        stalled, going = stepping_pair(server)
        started = time.monotonic()
        going.step()  # waits for `stalled` until the server drops it
        waited = time.monotonic() - started
        assert 0.5 < waited < 5, waited
        for _ in range(K):
            going.step()
        assert round(going.getSimulationTime() / going.getSimulationTimeStep()) == K + 1
    finally:
        server.stop()


def test_a_dropped_client_is_told_and_then_served_anew():
    server = Server(extra=["--client-timeout", "1"])
    try:
        stalled, going = stepping_pair(server)
        going.step()
        try:
            stalled.getSimulationTime()
            told = False
        except Exception as e:  # the client raises the server's error text
            told = "no sim.step within the client time-out" in str(e)
        assert told, "the dropped client's next call says why"
        assert stalled.getSimulationTime() >= 0, "then its uuid is a new session"
    finally:
        server.stop()
