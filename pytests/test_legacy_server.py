"""The legacy C client, unmodified, against simx-server's legacy listener
(skipped until SIMX_SERVER names a server that has one; see conftest.py).
The calls are those of the TRS youBot toolbox and of DQ Robotics."""


import pytest

import legacy_client as lc


@pytest.fixture
def client(legacy_api, legacy_server):
    host, port = legacy_server
    cid = legacy_api.start(host, port, wait=True, no_reconnect=True, timeout_ms=2000, cycle_ms=5)
    assert cid >= 0, "simxStart failed"
    yield legacy_api, cid
    legacy_api.finish(cid)


def test_handles_are_found_and_a_missing_name_is_a_remote_error(client):
    api, cid = client
    ret, handle = api.get_object_handle(cid, "youBot")
    assert ret == lc.OK and handle >= 0
    assert api.get_object_handle(cid, "no such object")[0] == lc.REMOTE_ERROR


def test_a_stream_answers_from_the_buffer_until_discontinued(client):
    api, cid = client
    _, robot = api.get_object_handle(cid, "youBot")
    assert api.get_object_position(cid, robot, -1, lc.STREAMING)[0] == lc.NOVALUE
    api.get_ping_time(cid)  # one round trip: the stream has delivered
    ret, position = api.get_object_position(cid, robot, -1, lc.BUFFER)
    assert ret == lc.OK and position == api.get_object_position(cid, robot, -1)[1]
    api.get_object_position(cid, robot, -1, lc.DISCONTINUE)
    api.get_ping_time(cid)
    assert api.get_object_position(cid, robot, -1, lc.BUFFER)[0] == lc.NOVALUE


def test_each_trigger_runs_one_step_and_the_ping_brings_its_values(client):
    api, cid = client
    _, wheel = api.get_object_handle(cid, "rollingJoint_fl")
    assert api.synchronous(cid, True) == lc.OK
    assert api.start_simulation(cid) == lc.OK
    assert api.get_boolean_parameter(cid, 45) == (lc.OK, True)
    assert api.set_joint_target_velocity(cid, wheel, 1.0, lc.BLOCKING) == lc.OK
    api.get_joint_position(cid, wheel, lc.STREAMING)
    times = []
    for _ in range(3):
        assert api.synchronous_trigger(cid) == lc.OK
        assert api.get_ping_time(cid)[0] == lc.OK
        assert api.get_joint_position(cid, wheel, lc.BUFFER)[0] == lc.OK
        times.append(api.simxGetLastCmdTime(cid))
    steps = [b - a for a, b in zip(times, times[1:])]
    assert len(set(steps)) == 1 and steps[0] > 0, times
    assert api.get_in_message_info(cid, 17) == (1, 1), "running"
    assert api.stop_simulation(cid) == lc.OK


def test_the_hokuyo_sensors_give_15_and_1370_values(client):
    api, cid = client
    assert api.set_integer_signal(cid, "handle_xy_sensor", 2, lc.BLOCKING) == lc.OK
    _, sensor = api.get_object_handle(cid, "fastHokuyo_sensor1")
    # The server runs in --mode sync: one triggered step takes the first scan.
    assert api.synchronous(cid, True) == lc.OK
    assert api.start_simulation(cid) == lc.OK
    assert api.synchronous_trigger(cid) == lc.OK
    assert api.get_ping_time(cid)[0] == lc.OK
    ret, _, packets = api.read_vision_sensor(cid, sensor)
    assert ret == lc.OK
    assert [len(p) for p in packets] == [15, 1370]
    assert packets[1][:2] == [342.0, 1.0]
    api.stop_simulation(cid)


def test_signals_round_trip_including_nul_bytes_and_multi_packet_values(client):
    api, cid = client
    assert api.set_float_signal(cid, "f", 2.5, lc.BLOCKING) == lc.OK
    assert api.get_float_signal(cid, "f") == (lc.OK, 2.5)
    value = bytes(range(256)) * 20  # 5,120 bytes: several packets each way
    assert api.set_string_signal(cid, "s", value, lc.BLOCKING) == lc.OK
    assert api.get_string_signal(cid, "s") == (lc.OK, value)
    assert api.get_integer_signal(cid, "never set")[0] == lc.REMOTE_ERROR
