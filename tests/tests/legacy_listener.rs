//! The legacy listener against a real server on port 0: bytes built and
//! replies decoded with `simx_legacy::client`; bad input,
//! lockstep of many legacy clients, and legacy beside native clients.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::{Arc, Barrier};
use std::time::Duration;

use simx_client::{OpMode as NativeMode, ReturnCode};
use simx_legacy::client::{ClientCodec, ClientCommand};
use simx_legacy::ids::{
    GET_OBJECT_HANDLE, GET_OBJECT_POSITION, GET_STRING_SIGNAL, SET_JOINT_TARGET_VELOCITY,
    SET_STRING_SIGNAL, SIMULATION_CONTROL, SYNCHRONOUS_ENABLE, SYNCHRONOUS_TRIGGER,
};
use simx_legacy::OpMode;
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

/// The scene's time step, ms.
const STEP_MS: i32 = 50;

fn server(tweak: impl FnOnce(&mut ServerConfig)) -> EmbeddedServer {
    let scene = Arc::new(simx_scenes::builtin("thesis_room").expect("shipped scene"));
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    config.sim.client_timeout = Duration::from_secs(5);
    tweak(&mut config);
    EmbeddedServer::start_with_legacy(config).expect("server starts")
}

/// One command of a request: id, mode, command data, pure data.
struct Cmd<'a>(u16, OpMode, &'a [u8], &'a [u8]);

/// A command's reply: status and pure data, and its simulation time.
#[derive(Debug)]
struct Answered {
    id: u16,
    ok: bool,
    pure: Vec<u8>,
    sim_time: i32,
}

/// A legacy client speaking bytes (`simx_legacy::client` encodes and decodes).
struct Legacy {
    s: TcpStream,
    codec: ClientCodec,
}

impl Legacy {
    /// Connect and send the header-only first message (what simxStart's
    /// communication thread sends), reading its reply.
    fn connect(addr: SocketAddr) -> Legacy {
        let s = TcpStream::connect(addr).expect("connects");
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let mut c = Legacy {
            s,
            codec: ClientCodec::default(),
        };
        c.call(&[]);
        c
    }

    fn message(&mut self, commands: &[Cmd<'_>]) -> Vec<u8> {
        let commands: Vec<ClientCommand<'_>> = commands
            .iter()
            .map(|Cmd(id, mode, data, pure)| ClientCommand::new(*id, *mode, data, pure))
            .collect();
        self.codec.encode(&commands)
    }

    fn send(&mut self, commands: &[Cmd<'_>]) {
        let bytes = self.message(commands);
        self.s.write_all(&bytes).expect("sends");
    }

    fn receive(&mut self) -> Vec<Answered> {
        let mut buf = [0u8; 65536];
        loop {
            let n = self.s.read(&mut buf).expect("reads a reply");
            assert!(n > 0, "the server closed the connection");
            let mut input = &buf[..n];
            if let Some(reply) = self.codec.feed(&mut input).expect("a decodable reply") {
                assert!(input.is_empty(), "one reply per message");
                return reply
                    .commands
                    .into_iter()
                    .map(|c| Answered {
                        id: c.id,
                        ok: c.ok,
                        pure: c.pure,
                        sim_time: c.sim_time,
                    })
                    .collect();
            }
        }
    }

    fn call(&mut self, commands: &[Cmd<'_>]) -> Vec<Answered> {
        self.send(commands);
        self.receive()
    }

    fn handle(&mut self, name: &str) -> i32 {
        let data = [name.as_bytes(), &[0]].concat();
        let r = self.call(&[Cmd(GET_OBJECT_HANDLE, OpMode::Blocking, &data, &[])]);
        assert!(r[0].ok, "handle of {name}");
        i32::from_le_bytes(r[0].pure[..4].try_into().unwrap())
    }

    /// The position of `object` and the simulation time it was read at.
    fn position(&mut self, object: i32) -> ([f32; 3], i32) {
        let data = [object.to_le_bytes(), (-1i32).to_le_bytes()].concat();
        let r = self.call(&[Cmd(GET_OBJECT_POSITION, OpMode::Blocking, &data, &[])]);
        let r = r.iter().find(|a| a.id == GET_OBJECT_POSITION).unwrap();
        assert!(r.ok);
        let f = |i: usize| f32::from_le_bytes(r.pure[4 * i..4 * i + 4].try_into().unwrap());
        ([f(0), f(1), f(2)], r.sim_time)
    }

    fn synchronous(&mut self) {
        let r = self.call(&[Cmd(SYNCHRONOUS_ENABLE, OpMode::Blocking, &[], &[])]);
        assert!(r[0].ok);
    }

    fn start_simulation(&mut self) {
        let r = self.call(&[Cmd(
            SIMULATION_CONTROL,
            OpMode::Blocking,
            &0i32.to_le_bytes(),
            &[],
        )]);
        assert!(r[0].ok);
    }

    fn trigger(&mut self) {
        let r = self.call(&[Cmd(SYNCHRONOUS_TRIGGER, OpMode::Blocking, &[], &[])]);
        assert!(r[0].ok, "trigger accepted");
    }

    /// True once the server has closed the connection (reads to its end).
    fn closed_by_server(&mut self) -> bool {
        let mut buf = [0u8; 65536];
        loop {
            match self.s.read(&mut buf) {
                Ok(0) => return true,
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => return true,
                Err(_) => return false, // time-out: still open
            }
        }
    }
}

fn packet(marker: u16, len: i16, left: i16, payload: &[u8]) -> Vec<u8> {
    [
        &marker.to_le_bytes()[..],
        &len.to_le_bytes(),
        &left.to_le_bytes(),
        payload,
    ]
    .concat()
}

/// A raw connection that sends `bytes` and must then be closed by the server.
fn assert_closed_after(addr: SocketAddr, bytes: &[u8], what: &str) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(bytes).unwrap();
    let mut buf = [0u8; 4096];
    let closed = loop {
        match s.read(&mut buf) {
            Ok(0) => break true,
            Ok(_) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => break true,
            Err(_) => break false,
        }
    };
    assert!(closed, "{what}: the connection stays open");
}

#[test]
fn bad_input_closes_that_connection_and_the_others_are_served() {
    let server = server(|c| c.stall_timeout = Duration::from_millis(500));
    let addr = server.legacy_addr().unwrap();
    let mut good = Legacy::connect(addr);
    let youbot = good.handle("youBot");

    assert_closed_after(addr, &packet(2, 4, 0, b"abcd"), "wrong marker");
    assert_closed_after(addr, &packet(1, i16::MIN, 0, &[]), "length past 32,767");
    assert_closed_after(addr, &packet(1, 100, 0, &[0; 10]), "truncated packet");
    let mut no_nul = Legacy::connect(addr);
    let unterminated = no_nul.message(&[Cmd(GET_OBJECT_HANDLE, OpMode::Blocking, b"youBot", &[])]);
    no_nul.s.write_all(&unterminated).unwrap();
    assert!(no_nul.closed_by_server(), "command data without NUL");
    let mut many = Legacy::connect(addr);
    let absurd: Vec<Cmd<'_>> = (0..5000)
        .map(|_| Cmd(SYNCHRONOUS_ENABLE, OpMode::Blocking, &[], &[]))
        .collect();
    many.send(&absurd);
    assert!(many.closed_by_server(), "5,000 commands in a message");
    // A stranger's first message is capped before the handshake.
    let mut big_first = Vec::new();
    for left in (0..10).rev() {
        big_first.extend(packet(1, 1294, left, &[0; 1294]));
    }
    assert_closed_after(addr, &big_first, "a 13 kB first message");

    assert_eq!(
        good.handle("youBot"),
        youbot,
        "the good client is still served"
    );
    server.stop().unwrap();
}

#[test]
fn a_connection_that_sends_no_message_is_closed_at_the_handshake_time_out() {
    let server = server(|c| c.handshake_timeout = Duration::from_millis(300));
    let addr = server.legacy_addr().unwrap();
    let mut silent = TcpStream::connect(addr).unwrap();
    silent
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let started = std::time::Instant::now();
    let mut buf = [0u8; 16];
    assert_eq!(
        silent.read(&mut buf).unwrap_or(0),
        0,
        "closed without a word"
    );
    assert!(started.elapsed() < Duration::from_secs(5));
    // Half a message, then nothing: also a stranger that never finished.
    assert_closed_after(addr, &packet(1, 20, 0, &[0; 5]), "half a first message");
    let mut good = Legacy::connect(addr);
    good.handle("youBot");
    server.stop().unwrap();
}

#[test]
fn a_client_that_stops_reading_is_dropped_and_the_others_are_served() {
    let server = server(|c| c.stall_timeout = Duration::from_millis(300));
    let addr = server.legacy_addr().unwrap();
    let mut good = Legacy::connect(addr);
    let mut reader = Legacy::connect(addr);
    let value = vec![7u8; 60_000];
    let r = reader.call(&[Cmd(SET_STRING_SIGNAL, OpMode::Blocking, b"big\0", &value)]);
    assert!(r[0].ok);
    // 400 requests whose replies (24 MB) no socket buffer holds, never read.
    let requests = 400;
    for _ in 0..requests {
        reader.send(&[Cmd(GET_STRING_SIGNAL, OpMode::Blocking, b"big\0", &[])]);
    }
    // Not reading for several stall time-outs is what is tested here.
    std::thread::sleep(Duration::from_secs(2));
    let mut reader_bytes = 0usize;
    let mut buf = vec![0u8; 1 << 16];
    loop {
        match reader.s.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => reader_bytes += n,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => break,
            Err(e) => panic!("the stalled connection was not closed: {e}"),
        }
    }
    let replies = reader_bytes / 60_000;
    assert!(
        replies < requests,
        "{replies} replies: the server kept writing"
    );
    good.handle("youBot");
    server.stop().unwrap();
}

#[test]
fn sixteen_legacy_clients_step_in_lockstep_without_missing_or_repeating_a_step() {
    let (clients, steps) = (16, 40);
    let server = server(|c| {
        let scene = c.sim.scene.with_robots(clients, 7).expect("16 robots fit");
        c.sim.scene = Arc::new(scene);
    });
    let addr = server.legacy_addr().unwrap();
    let ready = Arc::new(Barrier::new(clients + 1));
    let started = Arc::new(Barrier::new(clients + 1));
    let threads: Vec<_> = (0..clients)
        .map(|k| {
            let (ready, started) = (ready.clone(), started.clone());
            std::thread::spawn(move || {
                let mut c = Legacy::connect(addr);
                // One robot each: youBot, youBot#0, youBot#1, …
                let name = match k {
                    0 => "youBot".to_string(),
                    k => format!("youBot#{}", k - 1),
                };
                let robot = c.handle(&name);
                c.synchronous();
                ready.wait();
                started.wait();
                (0..steps)
                    .map(|_| {
                        c.trigger();
                        c.position(robot).1
                    })
                    .collect::<Vec<i32>>()
            })
        })
        .collect();
    ready.wait();
    let mut starter = Legacy::connect(addr);
    starter.start_simulation();
    started.wait();
    let times: Vec<Vec<i32>> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    let expected: Vec<i32> = (1..=steps).map(|k| k * STEP_MS).collect();
    for t in &times {
        assert_eq!(t, &expected, "one step per trigger, for every client");
    }
    server.stop().unwrap();
}

#[test]
fn legacy_and_native_clients_step_one_world_and_read_the_same_pose() {
    let server = server(|_| {});
    let addr = server.legacy_addr().unwrap();
    let mut legacy = Legacy::connect(addr);
    let mut native = simx_tests::connect(&server, "native");
    let robot = legacy.handle("youBot");
    let (_, native_robot) = native.get_object_handle("youBot", NativeMode::OneshotWait);
    legacy.synchronous();
    assert_eq!(native.synchronous(true), ReturnCode::OK);
    legacy.start_simulation();
    for (k, wheel) in ["fl", "rl", "rr", "fr"].iter().enumerate() {
        let joint = legacy.handle(&format!("rollingJoint_{wheel}"));
        let velocity = -2.0f32 - k as f32 * 0.5;
        let r = legacy.call(&[Cmd(
            SET_JOINT_TARGET_VELOCITY,
            OpMode::Blocking,
            &joint.to_le_bytes(),
            &velocity.to_le_bytes(),
        )]);
        assert!(r[0].ok);
    }
    let steps = 30;
    let native_side = std::thread::spawn(move || {
        for _ in 0..steps {
            assert_eq!(native.synchronous_trigger(), ReturnCode::OK);
        }
        let (rc, p) = native.get_object_position(native_robot, -1, NativeMode::OneshotWait);
        assert_eq!(rc, ReturnCode::OK);
        (p, native)
    });
    let (start, _) = Legacy::connect(addr).position(robot);
    for _ in 0..steps {
        legacy.trigger();
    }
    let (native_pose, _native) = native_side.join().unwrap();
    let (pose, time) = legacy.position(robot);
    assert_eq!(time, steps * STEP_MS, "both triggers made each step");
    let moved = ((pose[0] - start[0]).powi(2) + (pose[1] - start[1]).powi(2)).sqrt();
    assert!(moved > 0.05, "the robot moved {moved} m");
    for i in 0..3 {
        assert!(
            (f64::from(pose[i]) - native_pose[i]).abs() < 1e-6,
            "legacy {pose:?} and native {native_pose:?}"
        );
    }
    server.stop().unwrap();
}

/// Steps per second of one legacy client in lockstep, the thesis's step
/// sequence in bytes (four wheel velocities, a trigger, a ping, both
/// Hokuyo sensors and the pose): `cargo test --release -p simx-tests
/// --test legacy_listener -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement, not a check"]
fn legacy_lockstep_steps_per_second() {
    use simx_legacy::ids::{READ_VISION_SENSOR, SET_INTEGER_SIGNAL};
    let server = server(|_| {});
    let mut c = Legacy::connect(server.legacy_addr().unwrap());
    let xy = 2i32.to_le_bytes();
    let r = c.call(&[Cmd(
        SET_INTEGER_SIGNAL,
        OpMode::Blocking,
        b"handle_xy_sensor\0",
        &xy,
    )]);
    assert!(r[0].ok);
    let wheels: Vec<i32> = ["fl", "rl", "rr", "fr"]
        .iter()
        .map(|w| c.handle(&format!("rollingJoint_{w}")))
        .collect();
    let sensors = [
        c.handle("fastHokuyo_sensor1"),
        c.handle("fastHokuyo_sensor2"),
    ];
    let robot = c.handle("youBot");
    c.synchronous();
    c.start_simulation();
    let steps = 2000;
    let started = std::time::Instant::now();
    for k in 0..steps {
        let velocity = (k % 7) as f32;
        let data: Vec<[u8; 4]> = wheels.iter().map(|w| w.to_le_bytes()).collect();
        let pure = velocity.to_le_bytes();
        let drive: Vec<Cmd<'_>> = data
            .iter()
            .map(|d| Cmd(SET_JOINT_TARGET_VELOCITY, OpMode::Oneshot, d, &pure))
            .collect();
        c.call(&drive);
        c.trigger();
        c.call(&[]);
        for s in sensors {
            let r = c.call(&[Cmd(
                READ_VISION_SENSOR,
                OpMode::Blocking,
                &s.to_le_bytes(),
                &[],
            )]);
            assert!(r[0].ok);
        }
        c.position(robot);
    }
    let rate = f64::from(steps) / started.elapsed().as_secs_f64();
    println!("legacy lockstep: {steps} steps, {rate:.0} steps/s (6 round trips a step)");
    server.stop().unwrap();
}
