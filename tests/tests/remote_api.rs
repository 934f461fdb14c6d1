//! Every call and opmode against a real server over TCP.

use std::io::{Read, Write};
use std::time::Duration;

use simx_client::trs::{youbot_drive, youbot_hokuyo, youbot_hokuyo_init, youbot_init};
use simx_client::{OpMode, ReturnCode, Simx};
use simx_protocol::{encode_frame, ClientFrame, ServerFrame};
use simx_tests::{connect, spawn_server};

/// For fake servers: accept one client, read its Hello and welcome it.
fn accept_and_welcome(listener: &std::net::TcpListener) -> std::net::TcpStream {
    let (mut s, _) = listener.accept().unwrap();
    let _hello: ClientFrame = simx_protocol::read_frame(&mut s).unwrap().unwrap();
    let welcome = ServerFrame::Welcome {
        version: simx_protocol::PROTOCOL_VERSION,
        client_id: 1,
        scene: "fake".into(),
        time_step: 0.05,
    };
    s.write_all(&encode_frame(&welcome).unwrap()).unwrap();
    s
}

#[test]
fn handles_positions_and_orientations() {
    let server = spawn_server("multi_robot");
    let mut c = connect(&server, "t");
    let (rc, robot) = c.get_object_handle("youBot#0", OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    let (rc, p) = c.get_object_position(robot, -1, OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    assert!((p[0] - 3.5).abs() < 1e-9 && p[1].abs() < 1e-9, "{p:?}");
    let (_, e) = c.get_object_orientation(robot, -1, OpMode::OneshotWait);
    let scene_yaw = simx_scenes::builtin("multi_robot").unwrap().robots[1]
        .start
        .yaw;
    assert!((e[2] - scene_yaw).abs() < 1e-9);
    let (_, center) = c.get_object_handle("youBot_center", OpMode::OneshotWait);
    let (_, s2) = c.get_object_handle("fastHokuyo_sensor2", OpMode::OneshotWait);
    let (rc, e) = c.get_object_orientation(s2, center, OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    assert!(
        (e[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-9
            && (e[1] - std::f64::consts::FRAC_PI_3).abs() < 1e-9
    );
    // Paths as CoppeliaSim 4.3+ clients send them.
    assert_eq!(
        c.get_object_handle("/youBot#0", OpMode::OneshotWait).1,
        robot
    );
}

#[test]
fn unknown_handles_and_wrong_kinds_are_remote_errors_and_the_connection_stays_usable() {
    let server = spawn_server("empty_room");
    let mut c = connect(&server, "t");
    assert_eq!(
        c.get_object_handle("noSuchThing", OpMode::OneshotWait).0,
        ReturnCode::REMOTE_ERROR
    );
    assert_eq!(
        c.get_object_position(12345, -1, OpMode::OneshotWait).0,
        ReturnCode::REMOTE_ERROR
    );
    let (_, center) = c.get_object_handle("youBot_center", OpMode::OneshotWait);
    assert_eq!(
        c.set_joint_target_velocity(center, 1.0, OpMode::OneshotWait),
        ReturnCode::REMOTE_ERROR
    );
    assert_eq!(
        c.read_vision_sensor(center, OpMode::OneshotWait).0,
        ReturnCode::REMOTE_ERROR
    );
    let (_, fl) = c.get_object_handle("rollingJoint_fl", OpMode::OneshotWait);
    assert_eq!(
        c.set_joint_target_velocity(fl, f64::NAN, OpMode::OneshotWait),
        ReturnCode::REMOTE_ERROR
    );
    assert_eq!(
        c.get_integer_signal("missing", OpMode::OneshotWait).0,
        ReturnCode::REMOTE_ERROR
    );
    // Still usable.
    assert_eq!(c.get_ping_time().0, ReturnCode::OK);
    assert_eq!(
        c.get_object_position(center, -1, OpMode::OneshotWait).0,
        ReturnCode::OK
    );
}

#[test]
fn oneshot_streaming_buffer_discontinue_remove() {
    let server = spawn_server("empty_room");
    let mut c = connect(&server, "t");
    let (_, center) = c.get_object_handle("youBot_center", OpMode::OneshotWait);
    // novalue before the first stream value has arrived.
    assert_eq!(
        c.get_object_position(center, -1, OpMode::Buffer).0,
        ReturnCode::NOVALUE
    );
    // A first streaming call usually returns novalue; after one blocking round trip the value is in.
    let first = c.get_object_position(center, -1, OpMode::Streaming).0;
    assert!(first == ReturnCode::NOVALUE || first == ReturnCode::OK);
    assert_eq!(c.get_ping_time().0, ReturnCode::OK);
    assert_eq!(
        c.get_object_position(center, -1, OpMode::Buffer).0,
        ReturnCode::OK
    );
    // A oneshot set returns novalue the first time (no earlier reply), ok once one has arrived.
    let (_, fl) = c.get_object_handle("rollingJoint_fl", OpMode::OneshotWait);
    assert_eq!(
        c.set_joint_target_velocity(fl, 0.0, OpMode::Oneshot),
        ReturnCode::NOVALUE
    );
    c.get_ping_time();
    assert_eq!(
        c.set_joint_target_velocity(fl, 0.0, OpMode::Oneshot),
        ReturnCode::OK
    );
    // Discontinue drops the value; remove says whether there was one.
    assert_eq!(
        c.get_object_position(center, -1, OpMode::Discontinue).0,
        ReturnCode::OK
    );
    assert_eq!(
        c.get_object_position(center, -1, OpMode::Buffer).0,
        ReturnCode::NOVALUE
    );
    assert_eq!(
        c.get_object_position(center, -1, OpMode::Remove).0,
        ReturnCode::NOVALUE
    );
    assert_eq!(
        c.get_joint_position(fl, OpMode::Streaming).0,
        ReturnCode::NOVALUE
    );
    c.get_ping_time();
    assert_eq!(c.get_joint_position(fl, OpMode::Remove).0, ReturnCode::OK);
    // Signals, all three kinds.
    assert_eq!(
        c.set_integer_signal("i", 7, OpMode::OneshotWait),
        ReturnCode::OK
    );
    assert_eq!(
        c.get_integer_signal("i", OpMode::OneshotWait),
        (ReturnCode::OK, 7)
    );
    c.set_float_signal("f", 2.5, OpMode::OneshotWait);
    assert_eq!(
        c.get_float_signal("f", OpMode::OneshotWait),
        (ReturnCode::OK, 2.5)
    );
    c.set_string_signal("s", b"hello", OpMode::OneshotWait);
    assert_eq!(
        c.get_string_signal("s", OpMode::OneshotWait),
        (ReturnCode::OK, b"hello".to_vec())
    );
    c.clear_integer_signal("", OpMode::OneshotWait);
    c.clear_float_signal("f", OpMode::OneshotWait);
    c.clear_string_signal("s", OpMode::OneshotWait);
    assert_eq!(
        c.get_integer_signal("i", OpMode::OneshotWait).0,
        ReturnCode::REMOTE_ERROR
    );
    assert_eq!(
        c.get_string_signal("s", OpMode::OneshotWait).0,
        ReturnCode::REMOTE_ERROR
    );
}

#[test]
fn trs_helpers_drive_and_scan_in_lockstep() {
    let server = spawn_server("empty_room");
    let mut c = connect(&server, "thesis");
    assert_eq!(
        c.synchronous_trigger(),
        ReturnCode::REMOTE_ERROR,
        "not synchronous yet"
    );
    assert_eq!(c.start_simulation(OpMode::OneshotWait), ReturnCode::OK);
    let h = youbot_init(&mut c, "").unwrap();
    let mut h = youbot_hokuyo_init(&mut c, h).unwrap();
    assert!((h.hokuyo1_pose.0[1] + 0.23).abs() < 1e-9);
    assert_eq!(c.synchronous(true), ReturnCode::OK);
    let (_, start) = c.get_object_position(h.reference, -1, OpMode::Buffer);
    for _ in 0..40 {
        h = youbot_drive(&mut c, h, -0.2, 0.0, 0.0).unwrap();
        assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
        assert_eq!(c.get_ping_time().0, ReturnCode::OK);
    }
    let (rc, p) = c.get_object_position(h.reference, -1, OpMode::Buffer);
    assert_eq!(rc, ReturnCode::OK);
    // Negative forwBackVel drives towards the sensors: along −y at yaw 0.
    assert!(p[1] < start[1] - 0.2, "{p:?} vs {start:?}");
    assert_eq!(c.get_last_cmd_time(), 40 * 50);
    let (pts, contacts) = youbot_hokuyo(&mut c, &h, OpMode::Buffer, None);
    assert_eq!(pts.len(), 684);
    // The 8 m room's corners are more than 5 m away: those beams see nothing.
    let hits = contacts.iter().filter(|c| **c).count();
    assert!(hits > 600 && hits < 684, "{hits}");
    let (rc, _, aux, sizes) = c.read_vision_sensor(h.hokuyo1, OpMode::Buffer);
    assert_eq!(rc, ReturnCode::OK);
    assert_eq!(sizes, vec![15, 1370]);
    assert_eq!(aux[15], 342.0);
    // The velocity is the latest step's pose change over its 50 ms.
    let (_, before) = c.get_object_position(h.reference, -1, OpMode::OneshotWait);
    assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
    let (_, after) = c.get_object_position(h.reference, -1, OpMode::OneshotWait);
    let (rc, linear, angular) = c.get_object_velocity(h.reference, OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    for k in 0..3 {
        assert!(
            (linear[k] * 0.05 - (after[k] - before[k])).abs() < 1e-12,
            "{linear:?}"
        );
    }
    assert!(
        linear[1] < -0.1 && angular == [0.0; 3],
        "{linear:?} {angular:?}"
    );
    let (rc, w) = c.get_joint_velocity(h.wheel_joints[0], OpMode::OneshotWait);
    assert!(rc == ReturnCode::OK && w > 0.0, "{rc:?} {w}");
    let (rc, scan) = c.read_hokuyo(h.hokuyo1, OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    assert_eq!(scan.unwrap().ranges.len(), 684);
    let info = c.get_in_message_info().unwrap();
    assert_eq!(info.step, 41);
    assert_eq!(info.server_state, 1);
    assert_eq!(c.pause_simulation(OpMode::OneshotWait), ReturnCode::OK);
    assert_eq!(c.synchronous_trigger(), ReturnCode::REMOTE_ERROR, "paused");
    assert_eq!(c.stop_simulation(OpMode::OneshotWait), ReturnCode::OK);
    let (_, p) = c.get_object_position(h.reference, -1, OpMode::OneshotWait);
    assert_eq!([p[0], p[1]], [0.0, 0.0], "stop restores the start pose");
}

/// Drive `steps` steps forward, each with one trigger (`split`: sent,
/// then a buffer read and a ping-free wait, then awaited), and return the
/// scan and the pose after them.
fn drive_with_triggers(split: bool, steps: u32) -> (Vec<[f64; 3]>, [f64; 3], u64) {
    let server = spawn_server("empty_room");
    let mut c = connect(&server, "split");
    assert_eq!(c.start_simulation(OpMode::OneshotWait), ReturnCode::OK);
    let h = youbot_init(&mut c, "").unwrap();
    let mut h = youbot_hokuyo_init(&mut c, h).unwrap();
    assert_eq!(c.synchronous(true), ReturnCode::OK);
    for _ in 0..steps {
        h = youbot_drive(&mut c, h, -0.2, 0.1, 0.3).unwrap();
        if split {
            assert_eq!(c.send_synchronous_trigger(), ReturnCode::OK);
            // Work between the halves: the previous step's buffers are still there.
            let (rc, _) = c.get_object_position(h.reference, -1, OpMode::Buffer);
            assert_eq!(rc, ReturnCode::OK);
            assert_eq!(c.await_synchronous_trigger(), ReturnCode::OK);
        } else {
            assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
        }
    }
    let (pts, _) = youbot_hokuyo(&mut c, &h, OpMode::Buffer, None);
    let (_, p) = c.get_object_position(h.reference, -1, OpMode::Buffer);
    (pts, p, c.get_in_message_info().unwrap().step)
}

#[test]
fn a_trigger_sent_and_awaited_in_two_halves_steps_as_one_trigger_does() {
    let whole = drive_with_triggers(false, 30);
    let halves = drive_with_triggers(true, 30);
    assert_eq!(whole.2, 30);
    assert_eq!(halves, whole, "same steps, pose and scan, bit for bit");
}

#[test]
fn trigger_halves_out_of_order_are_local_errors_and_the_connection_stays_usable() {
    let server = spawn_server("empty_room");
    let mut c = connect(&server, "split");
    assert_eq!(c.start_simulation(OpMode::OneshotWait), ReturnCode::OK);
    assert_eq!(c.synchronous(true), ReturnCode::OK);
    assert_eq!(c.await_synchronous_trigger(), ReturnCode::LOCAL_ERROR);
    assert!(c
        .last_failure()
        .unwrap()
        .reason
        .contains("no trigger was sent"));
    assert_eq!(c.send_synchronous_trigger(), ReturnCode::OK);
    assert_eq!(c.send_synchronous_trigger(), ReturnCode::LOCAL_ERROR);
    assert!(c
        .last_failure()
        .unwrap()
        .reason
        .contains("not been awaited"));
    assert_eq!(c.await_synchronous_trigger(), ReturnCode::OK);
    assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
    assert_eq!(c.get_in_message_info().unwrap().step, 2);
    // A long gap between the halves, as a program working: the
    // communication thread may take the reply in first, and the await
    // still finds it.
    assert_eq!(c.send_synchronous_trigger(), ReturnCode::OK);
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(c.await_synchronous_trigger(), ReturnCode::OK);
    assert_eq!(c.get_in_message_info().unwrap().step, 3);
}

#[test]
fn handshake_mismatch_and_garbage_get_clear_errors() {
    let server = spawn_server("empty_room");
    let mut other = connect(&server, "bystander");
    // Wrong version.
    let mut s = std::net::TcpStream::connect(server.addr()).unwrap();
    let hello = ClientFrame::Hello {
        protocol: "simx".into(),
        version: 99,
        client_name: "old".into(),
    };
    s.write_all(&encode_frame(&hello).unwrap()).unwrap();
    let reply: ServerFrame = simx_protocol::read_frame(&mut s).unwrap().unwrap();
    match reply {
        ServerFrame::Refused { reason } => assert!(reason.contains("version 99"), "{reason}"),
        r => panic!("{r:?}"),
    }
    // A request before any Hello.
    let mut s = std::net::TcpStream::connect(server.addr()).unwrap();
    let early = ClientFrame::Request(simx_protocol::Request {
        seq: 1,
        commands: vec![],
    });
    s.write_all(&encode_frame(&early).unwrap()).unwrap();
    let reply: ServerFrame = simx_protocol::read_frame(&mut s).unwrap().unwrap();
    match reply {
        ServerFrame::Refused { reason } => assert!(reason.contains("Hello"), "{reason}"),
        r => panic!("{r:?}"),
    }
    // Garbage after a good handshake: a Fatal frame, then the connection closes.
    let mut s = simx_tests::raw_connect(&server, "g");
    s.write_all(&[5, 0, 0, 0, 0xff, 0xff, 0xff, 0xff, 0xff])
        .unwrap();
    let fatal: ServerFrame = simx_protocol::read_frame(&mut s).unwrap().unwrap();
    assert!(matches!(fatal, ServerFrame::Fatal { .. }), "{fatal:?}");
    let mut rest = Vec::new();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    assert_eq!(s.read_to_end(&mut rest).unwrap(), 0, "closed");
    // An absurd length is refused without allocating.
    let mut s = std::net::TcpStream::connect(server.addr()).unwrap();
    s.write_all(&u32::MAX.to_le_bytes()).unwrap();
    let fatal: ServerFrame = simx_protocol::read_frame(&mut s).unwrap().unwrap();
    assert!(matches!(fatal, ServerFrame::Fatal { reason } if reason.contains("exceeds")));
    // The other client never noticed.
    assert_eq!(other.get_ping_time().0, ReturnCode::OK);
}

#[test]
fn blocking_call_times_out_cleanly_on_a_stalled_server() {
    // A fake server that shakes hands and then never answers.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let fake = std::thread::spawn(move || {
        let mut s = accept_and_welcome(&listener);
        let mut sink = [0u8; 1024];
        while let Ok(n) = s.read(&mut sink) {
            if n == 0 {
                break;
            }
        }
    });
    let mut c = Simx::start(&addr.to_string(), false, Duration::from_millis(300), "t").unwrap();
    let t = std::time::Instant::now();
    let rc = c.get_ping_time().0;
    assert_eq!(rc, ReturnCode::TIMEOUT.with(ReturnCode::NOVALUE));
    assert!(t.elapsed() >= Duration::from_millis(300) && t.elapsed() < Duration::from_secs(3));
    c.finish();
    fake.join().unwrap();
    // And no server at all: start fails with a clear error.
    let err = Simx::start(&addr.to_string(), false, Duration::from_millis(200), "t").unwrap_err();
    assert!(err.to_string().contains("cannot connect"), "{err}");
}

#[test]
fn real_time_streams_refresh_buffer_reads_without_blocking_calls() {
    // A V-REP real-time loop: start streaming once, then only buffer reads.
    // The client's communication cycle keeps fetching fresh values, as
    // V-REP's communication thread does.
    let server = simx_tests::spawn_with("empty_room", |c| {
        c.sim.pacing = simx_server::Pacing::RealTime;
        c.sim.autostart = true;
    });
    let mut c = connect(&server, "t");
    let (_, center) = c.get_object_handle("youBot_center", OpMode::OneshotWait);
    let (_, fl) = c.get_object_handle("rollingJoint_fl", OpMode::OneshotWait);
    c.get_object_position(center, -1, OpMode::Streaming);
    c.get_joint_position(fl, OpMode::Streaming);
    // A oneshot command, with no blocking call after it, still reaches the server.
    assert_eq!(
        c.set_joint_target_velocity(fl, 2.0, OpMode::Oneshot),
        ReturnCode::NOVALUE
    );
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let mut first = None;
    loop {
        let (rc, angle) = c.get_joint_position(fl, OpMode::Buffer);
        if rc == ReturnCode::OK {
            let t = c.get_last_cmd_time();
            let (t0, a0) = *first.get_or_insert((t, angle));
            // Ten steps (0.5 s) of sim time later, the wheel has turned.
            if t >= t0 + 500 {
                assert!((angle - a0).abs() > 0.1, "wheel at {angle} after {a0}");
                break;
            }
        }
        assert!(
            std::time::Instant::now() < deadline,
            "buffer reads never saw the simulation advance"
        );
        std::thread::yield_now();
    }
}

#[test]
fn pipelined_requests_are_answered_in_order_then_a_bad_frame_ends_cleanly() {
    use simx_protocol::{Call, Command, Request, WireMode};
    let server = spawn_server("empty_room");
    let mut s = simx_tests::raw_connect(&server, "pipeline");
    let hello = ClientFrame::Hello {
        protocol: "simx".into(),
        version: simx_protocol::PROTOCOL_VERSION,
        client_name: "again".into(),
    };
    // Three requests in one write, then a second Hello (a protocol error).
    let request = |seq, call| {
        ClientFrame::Request(Request {
            seq,
            commands: vec![Command {
                call,
                mode: WireMode::Once,
            }],
        })
    };
    let mut bytes = Vec::new();
    for (seq, name) in [(1, "youBot"), (2, "noSuchThing"), (3, "youBot_center")] {
        let call = Call::GetObjectHandle { name: name.into() };
        bytes.extend(encode_frame(&request(seq, call)).unwrap());
    }
    bytes.extend(encode_frame(&hello).unwrap());
    s.write_all(&bytes).unwrap();
    for want in 1..=3u64 {
        match simx_protocol::read_frame::<ServerFrame, _>(&mut s)
            .unwrap()
            .unwrap()
        {
            ServerFrame::Reply(r) => {
                assert_eq!(r.seq, want);
                let ok = matches!(r.results[0], simx_protocol::CallResult::Ok(_));
                assert_eq!(ok, want != 2, "{:?}", r.results);
            }
            f => panic!("reply {want}: {f:?}"),
        }
    }
    let last: ServerFrame = simx_protocol::read_frame(&mut s).unwrap().unwrap();
    assert!(
        matches!(last, ServerFrame::Fatal { ref reason } if reason.contains("Hello")),
        "{last:?}"
    );
}

#[test]
fn a_lying_server_gives_error_codes_not_panics() {
    use simx_protocol::{CallResult, Reply, ReplyHeader, Value};
    // One fake server; each connection gets a different bad answer to its first request.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let header = ReplyHeader {
        step: 0,
        sim_time_ms: 0,
        server_state: 1,
        digest: 0,
    };
    let answers: Vec<Vec<u8>> = vec![
        // Bytes that are no frame at all.
        vec![
            9, 0, 0, 0, 0xde, 0xad, 0xbe, 0xef, 0xff, 0xff, 0xff, 0xff, 0xff,
        ],
        // A reply to a request never made.
        encode_frame(&ServerFrame::Reply(Reply {
            seq: 999_999,
            header,
            results: vec![CallResult::Ok(Value::None)],
            streams: vec![],
        }))
        .unwrap(),
        // Too many results, of the wrong kind.
        encode_frame(&ServerFrame::Reply(Reply {
            seq: 1,
            header,
            results: vec![CallResult::Ok(Value::Bytes(vec![1, 2])); 5],
            streams: vec![],
        }))
        .unwrap(),
        // A frame the client never expects after the handshake.
        encode_frame(&ServerFrame::Welcome {
            version: 2,
            client_id: 7,
            scene: "again".into(),
            time_step: 0.05,
        })
        .unwrap(),
        // A length prefix promising more than the limit.
        u32::MAX.to_le_bytes().to_vec(),
    ];
    let n = answers.len();
    let fake = std::thread::spawn(move || {
        for answer in answers {
            let mut s = accept_and_welcome(&listener);
            let _request: Option<ClientFrame> = simx_protocol::read_frame(&mut s).ok().flatten();
            let _ = s.write_all(&answer);
            // Keep the connection open until the client hangs up.
            let mut sink = [0u8; 1024];
            while matches!(s.read(&mut sink), Ok(k) if k > 0) {}
        }
    });
    for k in 0..n {
        let mut c = Simx::start(&addr.to_string(), false, Duration::from_millis(500), "t").unwrap();
        let (rc, p) = c.get_object_position(3, -1, OpMode::OneshotWait);
        assert!(!rc.is_ok(), "answer {k}: {rc:?}");
        assert_eq!(p, [0.0; 3], "answer {k}");
        // Whatever happened, later calls fail cleanly too.
        assert!(!c.get_ping_time().0.is_ok(), "answer {k}");
        c.finish();
    }
    fake.join().unwrap();
}

#[test]
fn queued_commands_go_out_while_the_program_sleeps() {
    // A real-time script that sets the wheels with non-waiting calls and then
    // sleeps, as MATLAB scripts `pause`: as in V-REP, the communication
    // thread sends them within a cycle, so the robot drives during the sleep.
    // (The sleep is the behaviour under test, not a stand-in for waiting.)
    let server = simx_tests::spawn_with("empty_room", |c| {
        c.sim.pacing = simx_server::Pacing::RealTime
    });
    let mut c = connect(&server, "sleeper");
    assert_eq!(c.start_simulation(OpMode::OneshotWait), ReturnCode::OK);
    let (_, reference) = c.get_object_handle("youBot_ref", OpMode::OneshotWait);
    let wheels: Vec<i32> = ["fl", "rl", "rr", "fr"]
        .iter()
        .map(|w| {
            c.get_object_handle(&format!("rollingJoint_{w}"), OpMode::OneshotWait)
                .1
        })
        .collect();
    let (_, before) = c.get_object_position(reference, -1, OpMode::OneshotWait);
    for w in &wheels {
        c.set_joint_target_velocity(*w, 5.0, OpMode::Oneshot);
    }
    std::thread::sleep(Duration::from_millis(600));
    // This blocking read would carry the queued commands itself if nothing
    // had sent them: the robot would not have moved yet.
    let (rc, after) = c.get_object_position(reference, -1, OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    let moved = libm::hypot(after[0] - before[0], after[1] - before[1]);
    assert!(moved > 0.02, "moved {moved} m during the sleep");
}

/// A batch longer than a request may hold goes out as several requests,
/// in order, and queueing it stays cheap (each call replaces a queued one
/// with the same key in constant time).
#[test]
fn a_paused_batch_longer_than_a_request_arrives_whole_and_in_order() {
    let server = spawn_server("empty_room");
    let mut c = connect(&server, "batcher");
    let n = 3 * simx_protocol::MAX_COMMANDS_PER_REQUEST + 5;
    assert_eq!(c.pause_communication(true), ReturnCode::OK);
    for k in 0..n {
        // Each signal is set twice; the second value replaces the first in the outbox.
        let name = format!("s{k}");
        assert_eq!(
            c.set_integer_signal(&name, -1, OpMode::Oneshot),
            ReturnCode::NOVALUE
        );
        assert_eq!(
            c.set_integer_signal(&name, k as i32, OpMode::Oneshot),
            ReturnCode::NOVALUE
        );
    }
    // The last write of one signal wins, so order within the batch shows too.
    assert_eq!(
        c.set_integer_signal("order", 1, OpMode::Oneshot),
        ReturnCode::NOVALUE
    );
    assert_eq!(
        c.clear_integer_signal("order", OpMode::Oneshot),
        ReturnCode::NOVALUE
    );
    assert_eq!(
        c.set_integer_signal("order", 2, OpMode::Oneshot),
        ReturnCode::NOVALUE
    );
    assert_eq!(c.pause_communication(false), ReturnCode::OK);
    // A blocking call's reply comes after those of every request sent before it.
    assert_eq!(c.get_ping_time().0, ReturnCode::OK, "still connected");
    let mut check = connect(&server, "checker");
    for k in [0, 1, n / 2, n - 1] {
        assert_eq!(
            check.get_integer_signal(&format!("s{k}"), OpMode::OneshotWait),
            (ReturnCode::OK, k as i32)
        );
    }
    assert_eq!(
        check.get_integer_signal("order", OpMode::OneshotWait),
        (ReturnCode::OK, 2)
    );
}

/// Large values both ways at once: the server writes a reply before it
/// reads the next request, so a client writing a 12 MiB request while a
/// 12 MiB reply comes back must take the reply in as it writes. Queued
/// together, two 12 MiB values go out as two requests, each within a frame.
#[test]
fn large_values_both_ways_at_once_neither_block_nor_lose_the_connection() {
    let server = spawn_server("empty_room");
    let mut c = connect(&server, "big");
    let value = vec![9u8; 12 << 20];
    assert_eq!(
        c.set_string_signal("big", &value, OpMode::OneshotWait),
        ReturnCode::OK
    );
    for k in 0..3 {
        c.get_string_signal("big", OpMode::Oneshot);
        c.set_string_signal(&format!("copy{k}"), &value, OpMode::Oneshot);
    }
    assert_eq!(c.get_ping_time().0, ReturnCode::OK, "still connected");
    assert_eq!(
        c.get_string_signal("big", OpMode::Buffer),
        (ReturnCode::OK, value.clone())
    );
    let mut check = connect(&server, "check");
    for k in 0..3 {
        let (rc, copy) = check.get_string_signal(&format!("copy{k}"), OpMode::OneshotWait);
        assert_eq!(rc, ReturnCode::OK);
        assert!(copy == value, "copy{k} differs");
    }
    // A value no frame can hold is refused here, and the connection stays.
    let huge = vec![0u8; 16 << 20];
    assert_eq!(
        c.set_string_signal("huge", &huge, OpMode::OneshotWait),
        ReturnCode::LOCAL_ERROR
    );
    assert_eq!(c.get_ping_time().0, ReturnCode::OK);
}

/// A server that never reads: a large request gives up after the
/// connection's time-out (at least 1 s) instead of blocking for ever.
#[test]
fn a_large_request_to_a_server_that_never_reads_gives_up() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
    let fake = std::thread::spawn(move || {
        let _s = accept_and_welcome(&listener);
        // Hold the connection open, reading nothing, until the test is done.
        let _ = done_rx.recv();
    });
    let mut c = Simx::start(&addr.to_string(), false, Duration::from_millis(300), "t").unwrap();
    let t = std::time::Instant::now();
    let rc = c.set_string_signal("big", &vec![0u8; 15 << 20], OpMode::OneshotWait);
    let waited = t.elapsed();
    assert_eq!(rc, ReturnCode::LOCAL_ERROR);
    assert!(
        waited >= Duration::from_secs(1) && waited < Duration::from_secs(10),
        "{waited:?}"
    );
    assert_eq!(
        c.get_ping_time().0,
        ReturnCode::LOCAL_ERROR,
        "the connection is gone"
    );
    done_tx.send(()).unwrap();
    fake.join().unwrap();
}
