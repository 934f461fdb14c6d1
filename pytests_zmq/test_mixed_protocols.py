"""One ZMQ, one legacy and one native client in lockstep on one world: every
step's world digest equals that of a native-only run of the same commands.

The three youBots of multi_robot each follow the wheel schedule `wheels`
(the same function as client/examples/lockstep_drive.rs, the native
client). The digests are those the server records after every step
(`--record`, server/src/record.rs). Run 1: three native clients. Run 2: the native client on youBot, the unmodified ZMQ client on
youBot#0 (CoppeliaSim's path `/youBot[1]`), the real legacy C client on
youBot#1. Each sets its wheels before every step and steps; the server
holds the first step until all three are synchronous (--sync-clients 3).
"""

import os
import subprocess
import sys
import threading
from pathlib import Path

from conftest import ROOT, Server, server_binary, unavailable

sys.path.insert(0, str(ROOT / "pytests"))
import legacy_client as lc  # noqa: E402  (the legacy tests' ctypes binding)

K = 60
WHEELS = ["fl", "rl", "rr", "fr"]
SUFFIXES = ["", "#0", "#1"]


def wheels(k, index):
    """The wheel targets (fl, rl, rr, fr) of robot `index` before step `k`."""
    forward = 1.0 + 0.25 * ((k // 10 + index) % 4)
    turn = 0.5 if (k // 25 + index) % 2 == 0 else -0.5
    return [-forward + turn, -forward + turn, -forward - turn, -forward - turn]


def drive_binary():
    path = os.environ.get("SIMX_LOCKSTEP_DRIVE")
    if path:
        return Path(path)
    return server_binary().parent / "examples" / "lockstep_drive"


def native(server, index):
    binary = drive_binary()
    if not binary.exists():
        unavailable(f"no lockstep_drive at {binary} (cargo build --release -p simx-client --example lockstep_drive)")
    args = [str(binary), f"127.0.0.1:{server.native_port}", SUFFIXES[index], str(index), str(K)]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def steps_of(proc):
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    return [int(line) for line in out.split()]


def varint(body, at):
    """bincode 2's variable-length integer (its `standard()` configuration)."""
    first = body[at]
    if first < 251:
        return first, at + 1
    width = {251: 2, 252: 4, 253: 8}[first]
    return int.from_bytes(body[at + 1 : at + 1 + width], "little"), at + 1 + width


def recorded_digests(path):
    """(step, digest) of every `RecordEntry::Step` of a record: frames of a
    little-endian u32 length and a bincode body; the first is the header."""
    data, at, out = Path(path).read_bytes(), 0, []
    frames = 0
    while at < len(data):
        n = int.from_bytes(data[at : at + 4], "little")
        body, at = data[at + 4 : at + 4 + n], at + 4 + n
        frames += 1
        if frames == 1:
            continue
        variant, i = varint(body, 0)
        if variant == 1:  # Step { step, digest }
            step, i = varint(body, i)
            digest, _ = varint(body, i)
            out.append((step, digest))
    return out


def zmq_client(server, index, steps_seen):
    sim = server.client().require("sim")
    joints = [sim.getObject(f"/youBot[{index}]/rollingJoint_{w}") for w in WHEELS]
    sim.setStepping(True)
    sim.startSimulation()
    dt = sim.getSimulationTimeStep()
    for k in range(K):
        for joint, v in zip(joints, wheels(k, index)):
            sim.setJointTargetVelocity(joint, v)
        sim.step()
        steps_seen.append(round(sim.getSimulationTime() / dt))


def legacy_client(api, server, index, steps_seen):
    cid = api.start("127.0.0.1", server.legacy_port)
    assert cid >= 0, "simxStart failed"
    try:
        handles = [api.get_object_handle(cid, f"rollingJoint_{w}{SUFFIXES[index]}") for w in WHEELS]
        assert all(rc == lc.OK for rc, _ in handles), handles
        assert api.synchronous(cid, True) == lc.OK
        assert api.start_simulation(cid) == lc.OK
        for k in range(K):
            for (_, joint), v in zip(handles, wheels(k, index)):
                assert api.set_joint_target_velocity(cid, joint, v, lc.BLOCKING) == lc.OK
            assert api.synchronous_trigger(cid) == lc.OK
            assert api.get_ping_time(cid)[0] == lc.OK
            steps_seen.append(api.simxGetLastCmdTime(cid))
    finally:
        api.finish(cid)


def in_thread(fn, *args):
    failures = []

    def run():
        try:
            fn(*args)
        except BaseException as e:  # reported by the caller
            failures.append(repr(e))

    t = threading.Thread(target=run)
    t.start()
    return t, failures


def test_zmq_legacy_and_native_in_lockstep_step_as_native_clients_do(tmp_path):
    path = lc.find_library()
    if path is None:
        unavailable("no legacy remote API library: run scripts/python-env.sh")
    api = lc.LegacyApi(path)
    extra = ["--sync-clients", "3", "--record"]

    reference = Server(scene="multi_robot", extra=[*extra, str(tmp_path / "native.rec")], legacy=True)
    try:
        runs = [native(reference, i) for i in range(3)]
        for p in runs:
            assert steps_of(p) == list(range(1, K + 1))
    finally:
        reference.stop()
    native_only = recorded_digests(tmp_path / "native.rec")
    assert [s for s, _ in native_only] == list(range(1, K + 1))
    assert len({d for _, d in native_only}) == K, "every step changes the world"

    mixed = Server(scene="multi_robot", extra=[*extra, str(tmp_path / "mixed.rec")], legacy=True)
    try:
        zmq_steps, legacy_times = [], []
        proc = native(mixed, 0)
        tz, fz = in_thread(zmq_client, mixed, 1, zmq_steps)
        tl, fl = in_thread(legacy_client, api, mixed, 2, legacy_times)
        assert steps_of(proc) == list(range(1, K + 1))
        tz.join(60)
        tl.join(60)
        assert not tz.is_alive() and not tl.is_alive(), "a client hung"
        assert fz == [] and fl == []
    finally:
        mixed.stop()
    assert zmq_steps == list(range(1, K + 1))
    assert len(legacy_times) == K and len(set(b - a for a, b in zip(legacy_times, legacy_times[1:]))) == 1
    got = recorded_digests(tmp_path / "mixed.rec")
    first = next((k for k, (a, b) in enumerate(zip(got, native_only)) if a != b), None)
    assert first is None, f"step {first + 1}: mixed {got[first]} != native-only {native_only[first]}"
    assert len(got) == K
