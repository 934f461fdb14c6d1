"""Sixteen unmodified ZMQ clients in stepping mode, one youBot each, each
in its own thread: the steps go in lockstep, none missed or repeated."""

import math
import threading

from conftest import Server

CLIENTS = 16
K = 100
WHEELS = ["fl", "rl", "rr", "fr"]


def sixteen_youbots(path):
    """A 12 m x 12 m room with 16 youBots on a 4 x 4 grid, 2.5 m apart,
    named as CoppeliaSim names copies of a model: youBot, youBot#0, …"""
    lines = [
        'name = "sixteen_youbots"',
        "[world]",
        "min = [-7.0, -7.0]",
        "max = [7.0, 7.0]",
        "time_step = 0.05",
        "seed = 1",
        "[[wall]]",
        'name = "OuterWall"',
        "points = [[-6.0, -6.0], [6.0, -6.0], [6.0, 6.0], [-6.0, 6.0], [-6.0, -6.0]]",
        "thickness = 0.1",
    ]
    for k in range(CLIENTS):
        name = "youBot" if k == 0 else f"youBot#{k - 1}"
        x, y = -3.75 + 2.5 * (k % 4), -3.75 + 2.5 * (k // 4)
        lines += ["[[robot]]", 'model = "youbot"', f'name = "{name}"', f"pose = [{x}, {y}, 0.0]"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_sixteen_stepping_clients_see_every_step_once(tmp_path):
    server = Server(scene=str(sixteen_youbots(tmp_path / "sixteen.toml")))
    try:
        sims = [server.client().require("sim") for _ in range(CLIENTS)]
        for sim in sims:
            sim.setStepping(True)
        robots = [sim.getObject(f"/youBot[{k}]") for k, sim in enumerate(sims)]
        assert len(set(robots)) == CLIENTS, "each client has a youBot of its own"
        starts = [sim.getObjectPosition(h, -1) for sim, h in zip(sims, robots)]
        sims[0].startSimulation()
        dt = sims[0].getSimulationTimeStep()
        seen = [[] for _ in range(CLIENTS)]
        failures = []

        def run(k):
            sim, robot = sims[k], robots[k]
            try:
                for w in WHEELS:
                    sim.setJointTargetVelocity(sim.getObject(f"/youBot[{k}]/rollingJoint_{w}"), -2.0)
                for _ in range(K):
                    sim.step()
                    seen[k].append(sim.getSimulationTime() / dt)
            except Exception as e:  # reported below, not lost in the thread
                failures.append((k, repr(e)))

        threads = [threading.Thread(target=run, args=(k,)) for k in range(CLIENTS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        assert not any(t.is_alive() for t in threads), "a client hung"
        assert failures == []
        for k in range(CLIENTS):
            steps = [round(s) for s in seen[k]]
            assert steps == list(range(1, K + 1)), (k, steps)
            assert all(math.isclose(s, round(s), abs_tol=1e-6) for s in seen[k]), (k, seen[k])
        # Every robot drove: each client's wheel targets reached its own youBot.
        for k, (sim, h) in enumerate(zip(sims, robots)):
            end = sim.getObjectPosition(h, -1)
            assert math.hypot(end[0] - starts[k][0], end[1] - starts[k][1]) > 0.05, k
        sims[0].stopSimulation()
    finally:
        server.stop()
