//! Hostile clients: well-formed requests full of bad values (unknown and
//! negative handles, NaN and infinite velocities, empty and huge names,
//! megabyte signals, other clients' robots), from several connections at
//! once, while a lockstep client drives its claimed robots.

use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use simx_client::{OpMode, ReturnCode};
use simx_protocol::{
    encode_frame, read_frame, Call, CallResult, ClientFrame, Command, Request, ServerFrame,
    SignalKind, SignalValue, Value, WireMode,
};
use simx_tests::{connect, raw_connect, read_results, send_request, spawn_server};

#[path = "../../protocol/tests/support/handle_calls.rs"]
mod handle_calls;

use handle_calls::{handle_calls, HANDLE_CALLS};

/// A handle: mostly near the real ones (0 to a few dozen), sometimes anything.
fn handle() -> impl Strategy<Value = i32> {
    prop_oneof![3 => -5..75i32, 1 => any::<i32>()]
}

/// A velocity or float signal: half of them NaN, infinite, huge or tiny.
fn value() -> impl Strategy<Value = f64> {
    let specials = vec![
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        -1e308,
        -0.0,
        5e-324,
    ];
    prop_oneof![
        prop::sample::select(specials),
        (-1000..=1000i32).prop_map(|tenths| tenths as f64 / 10.0),
    ]
}

/// Names that are empty, odd, someone else's, or far too long. Not the
/// Hokuyo's switch: that one is the lockstep client's.
fn name() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        String::new(),
        "/".into(),
        "#".into(),
        "youBot".into(),
        "youBot#99".into(),
        "rollingJoint_fl#-1".into(),
        "fastHokuyo_sensor1#0".into(),
        "\u{fffd}\u{0}ünïcode".into(),
        "x".repeat(10_000),
    ])
}

/// A string signal's value: mostly 3 bytes, sometimes 1 MiB.
fn bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![7 => Just(vec![0xAB; 3]), 1 => Just(vec![0xAB; 1 << 20])]
}

/// A hostile call: each kind as likely.
fn hostile_call() -> impl Strategy<Value = Call> {
    prop_oneof![
        HANDLE_CALLS => handle_calls(handle, name(), value()),
        1 => (name(), any::<i32>()).prop_map(|(name, v)| Call::SetSignal {
            name,
            value: SignalValue::Integer(v)
        }),
        1 => (name(), value()).prop_map(|(name, v)| Call::SetSignal {
            name,
            value: SignalValue::Float(v)
        }),
        1 => (name(), bytes()).prop_map(|(name, v)| Call::SetSignal {
            name,
            value: SignalValue::String(v)
        }),
        1 => name().prop_map(|name| Call::GetSignal {
            kind: SignalKind::String,
            name
        }),
        1 => name().prop_map(|name| Call::ClearSignal {
            kind: SignalKind::Integer,
            name
        }),
        1 => Just(Call::GetDigest),
    ]
}

/// One to six hostile calls, each in any wire mode.
fn hostile_request() -> impl Strategy<Value = Vec<Command>> {
    let mode = prop::sample::select(vec![
        WireMode::Once,
        WireMode::Stream,
        WireMode::Discontinue,
    ]);
    let command = (hostile_call(), mode).prop_map(|(call, mode)| Command { call, mode });
    prop::collection::vec(command, 1..=6)
}

/// Send hostile requests until `stop`; every one must be answered in order,
/// with one result per command. Returns how many were answered.
fn harass(
    server: &simx_server::EmbeddedServer,
    seed: u64,
    answered: &AtomicUsize,
    stop: &AtomicBool,
) -> usize {
    let mut s = raw_connect(server, &format!("hostile{seed}"));
    // Requests drawn one by one from a seeded runner: the same for every run.
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[seed as u8; 32]);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    let requests = hostile_request();
    let mut count = 0;
    for seq in 1.. {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let commands = requests.new_tree(&mut runner).expect("a request").current();
        let n = commands.len();
        let frame = ClientFrame::Request(Request { seq, commands });
        s.write_all(&encode_frame(&frame).unwrap()).unwrap();
        match read_frame::<ServerFrame, _>(&mut s) {
            Ok(Some(ServerFrame::Reply(reply))) => {
                assert_eq!(reply.seq, seq);
                assert_eq!(reply.results.len(), n);
            }
            other => panic!("request {seq} of hostile{seed}: {other:?}"),
        }
        count += 1;
        answered.fetch_add(1, Ordering::Relaxed);
    }
    count
}

/// Sets its flag when dropped.
struct StopOnDrop<'a>(&'a AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The pose of `youBot` after each of `steps` scripted lockstep steps, with
/// `hostile` hostile clients harassing the server all the while.
fn drive(hostile: u64, steps: usize) -> Vec<[f64; 3]> {
    let server = spawn_server("multi_robot");
    let answered = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        // However the driver ends, even by a failed assertion, the harassers stop.
        let _stop_them = StopOnDrop(&stop);
        let mut c = connect(&server, "driver");
        assert_eq!(c.start_simulation(OpMode::OneshotWait), ReturnCode::OK);
        let mut wheels = Vec::new();
        for suffix in ["", "#0", "#1"] {
            let (_, robot) = c.get_object_handle(&format!("youBot{suffix}"), OpMode::OneshotWait);
            assert_eq!(c.claim_robot(robot), ReturnCode::OK);
            for w in ["fl", "rl", "rr", "fr"] {
                wheels.push(
                    c.get_object_handle(&format!("rollingJoint_{w}{suffix}"), OpMode::OneshotWait)
                        .1,
                );
            }
        }
        let (_, reference) = c.get_object_handle("youBot_ref", OpMode::OneshotWait);
        assert_eq!(c.synchronous(true), ReturnCode::OK);
        // The claims are made: let the harassers loose, and drive once all are under way.
        let harassers: Vec<_> = (0..hostile)
            .map(|k| {
                let (server, answered, stop) = (&server, &answered, &stop);
                scope.spawn(move || harass(server, k, answered, stop))
            })
            .collect();
        while answered.load(Ordering::Relaxed) < 5 * hostile as usize {
            std::thread::yield_now();
        }
        let mut poses = Vec::new();
        for k in 0..steps {
            for (j, w) in wheels.iter().enumerate() {
                let v = libm::sin((k + j) as f64 * 0.07) * 6.0;
                assert_eq!(
                    c.set_joint_target_velocity(*w, v, OpMode::OneshotWait),
                    ReturnCode::OK
                );
            }
            assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
            let (rc, p) = c.get_object_position(reference, -1, OpMode::OneshotWait);
            assert_eq!(rc, ReturnCode::OK);
            let (rc, e) = c.get_object_orientation(reference, -1, OpMode::OneshotWait);
            assert_eq!(rc, ReturnCode::OK);
            poses.push([p[0], p[1], e[2]]);
        }
        drop(_stop_them);
        for h in harassers {
            let n = h.join().expect("a hostile client saw a wrong answer");
            assert!(n >= 5, "only {n} hostile requests answered");
        }
        // The server still takes newcomers.
        let mut late = connect(&server, "late");
        assert_eq!(late.get_ping_time().0, ReturnCode::OK);
        poses
    })
}

#[test]
fn hostile_clients_are_answered_and_cannot_move_a_claimed_robot() {
    let quiet = drive(0, 150);
    let harassed = drive(3, 150);
    assert_eq!(quiet, harassed);
    // The robot did move: the comparison means something.
    let (a, b) = (quiet[0], quiet[quiet.len() - 1]);
    assert!(libm::hypot(a[0] - b[0], a[1] - b[1]) > 0.1, "{a:?} {b:?}");
}

/// Send one request of `calls` (all in `mode`) and return its results.
fn ask(s: &mut std::net::TcpStream, seq: u64, calls: Vec<Call>, mode: WireMode) -> Vec<CallResult> {
    send_request(s, seq, calls, mode);
    read_results(s, seq)
}

fn refusal(r: &CallResult) -> &str {
    match r {
        CallResult::Err(why) => why,
        CallResult::Ok(v) => panic!("expected a refusal, got {v:?}"),
    }
}

#[test]
fn memory_floods_are_refused_with_reasons() {
    let server = spawn_server("empty_room");
    let mut bystander = connect(&server, "bystander");
    let mut s = raw_connect(&server, "flood");
    let big = vec![7u8; 10 << 20];
    let set = |name: &str, value: &Vec<u8>| Call::SetSignal {
        name: name.into(),
        value: SignalValue::String(value.clone()),
    };
    let r = ask(&mut s, 1, vec![set("big", &big)], WireMode::Once);
    assert!(matches!(r[0], CallResult::Ok(_)), "{r:?}");

    // Forty copies of a 10 MiB value in one reply: the first fits, the rest are refused.
    let get = Call::GetSignal {
        kind: SignalKind::String,
        name: "big".into(),
    };
    let r = ask(&mut s, 2, vec![get; 40], WireMode::Once);
    assert_eq!(r.len(), 40);
    assert!(matches!(&r[0], CallResult::Ok(Value::Bytes(b)) if b.len() == 10 << 20));
    for x in &r[1..] {
        assert!(refusal(x).contains("MiB"), "{x:?}");
    }

    // Signal storage stops at 64 MiB: the big one and five more 9 MiB ones fit, not a sixth.
    let nine = vec![1u8; 9 << 20];
    let mut refused_at = None;
    for k in 0..8 {
        let r = ask(
            &mut s,
            10 + k,
            vec![set(&format!("s{k}"), &nine)],
            WireMode::Once,
        );
        if let CallResult::Err(why) = &r[0] {
            assert!(why.contains("more than the server's"), "{why}");
            refused_at = Some(k);
            break;
        }
    }
    assert_eq!(refused_at, Some(5));
    // Replacing a value with a smaller one is always allowed.
    let r = ask(&mut s, 30, vec![set("big", &vec![0u8; 3])], WireMode::Once);
    assert!(matches!(r[0], CallResult::Ok(_)), "{r:?}");

    // At most 1024 streams per client.
    let streams: Vec<Call> = (0..1100)
        .map(|k| Call::GetSignal {
            kind: SignalKind::Integer,
            name: format!("n{k}"),
        })
        .collect();
    let r = ask(&mut s, 31, streams, WireMode::Stream);
    assert!(!refusal(&r[1023]).contains("at most"), "{:?}", r[1023]);
    assert!(refusal(&r[1024]).contains("at most 1024"), "{:?}", r[1024]);

    // Nobody else noticed.
    assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
    assert_eq!(
        bystander.get_string_signal("big", OpMode::OneshotWait),
        (ReturnCode::OK, vec![0u8; 3])
    );
}

#[test]
fn oversized_requests_and_names_are_refused() {
    use simx_protocol::{MAX_COMMANDS_PER_REQUEST, MAX_NAME_LEN};
    let server = spawn_server("empty_room");
    let mut bystander = connect(&server, "bystander");

    // One call more than a request may hold: refused before any of it runs.
    let mut s = raw_connect(&server, "long request");
    let mut calls = vec![Call::SetSignal {
        name: "ran".into(),
        value: SignalValue::Integer(1),
    }];
    calls.extend(std::iter::repeat_n(Call::Ping, MAX_COMMANDS_PER_REQUEST));
    send_request(&mut s, 1, calls, WireMode::Once);
    match read_frame::<ServerFrame, _>(&mut s) {
        Ok(Some(ServerFrame::Fatal { reason })) => {
            assert!(reason.contains("at most 8192"), "{reason}")
        }
        other => panic!("expected a Fatal frame, got {other:?}"),
    }
    assert_eq!(
        bystander.get_integer_signal("ran", OpMode::OneshotWait).0,
        ReturnCode::REMOTE_ERROR,
        "no call of a refused request runs"
    );

    // Names: up to MAX_NAME_LEN bytes.
    let mut s = raw_connect(&server, "names");
    let set = |name: String| Call::SetSignal {
        name,
        value: SignalValue::Integer(7),
    };
    let r = ask(
        &mut s,
        1,
        vec![
            set("n".repeat(MAX_NAME_LEN)),
            set("n".repeat(MAX_NAME_LEN + 1)),
        ],
        WireMode::Once,
    );
    assert!(matches!(r[0], CallResult::Ok(_)), "{r:?}");
    assert!(refusal(&r[1]).contains("at most 1024 bytes"), "{:?}", r[1]);
    assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
}

/// The largest reply: the most streams, each of the longest name and with
/// an error, a value that nearly fills the budget, then pings to the most
/// calls a request may hold. All in one request of a new connection, so
/// that its reply carries the streams too (they go out once per step and
/// connection).
#[test]
fn the_largest_reply_fits_a_frame() {
    use simx_protocol::{MAX_COMMANDS_PER_REQUEST, MAX_NAME_LEN};
    const FILL: usize = 12 << 20;
    let server = spawn_server("empty_room");
    let mut bystander = connect(&server, "bystander");
    let mut s = raw_connect(&server, "filler");
    let r = ask(
        &mut s,
        1,
        vec![Call::SetSignal {
            name: "fill".into(),
            value: SignalValue::String(vec![5u8; FILL]),
        }],
        WireMode::Once,
    );
    assert!(matches!(r[0], CallResult::Ok(_)), "{r:?}");
    let mut s = raw_connect(&server, "largest reply");
    let once = |call| Command {
        call,
        mode: WireMode::Once,
    };
    let mut full: Vec<Command> = (0..1024)
        .map(|k| Command {
            call: Call::GetSignal {
                kind: SignalKind::Integer,
                name: format!("{k:04}{}", "m".repeat(MAX_NAME_LEN - 4)),
            },
            mode: WireMode::Stream,
        })
        .collect();
    full.push(once(Call::GetSignal {
        kind: SignalKind::String,
        name: "fill".into(),
    }));
    full.resize_with(MAX_COMMANDS_PER_REQUEST, || once(Call::Ping));
    let frame = ClientFrame::Request(Request {
        seq: 4,
        commands: full,
    });
    s.write_all(&encode_frame(&frame).unwrap()).unwrap();
    match read_frame::<ServerFrame, _>(&mut s) {
        Ok(Some(ServerFrame::Reply(reply))) => {
            assert_eq!(reply.results.len(), MAX_COMMANDS_PER_REQUEST);
            assert!(
                matches!(&reply.results[1024], CallResult::Ok(Value::Bytes(b)) if b.len() == FILL),
                "{:?}",
                reply.results[1024]
            );
            assert_eq!(reply.streams.len(), 1024);
            let (_, last_stream) = reply.streams.last().unwrap();
            assert!(
                refusal(last_stream).contains("MiB"),
                "the budget ran out before the last stream"
            );
        }
        other => panic!("expected the reply, got {other:?}"),
    }
    assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
}
