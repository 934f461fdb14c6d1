//! The server's guards on connections: a handshake time-out, a cap on
//! clients, and dropping a client that stops reading its replies. Each
//! leaves the other clients served.

use std::io::Read;
use std::time::{Duration, Instant};

use simx_client::{OpMode, ReturnCode};
use simx_protocol::{
    read_frame, Call, CallResult, ProtocolError, ServerFrame, SignalKind, SignalValue, WireMode,
};
use simx_tests::{connect, raw_connect, read_results, send_request, spawn_with};

/// Read frames until the server closes the connection; the frames read.
/// A reset (the server closed with our requests unread) ends it too.
fn frames_until_closed(s: &mut std::net::TcpStream) -> Vec<ServerFrame> {
    let mut frames = Vec::new();
    loop {
        match read_frame::<ServerFrame, _>(s) {
            Ok(Some(f)) => frames.push(f),
            Ok(None) => return frames,
            Err(ProtocolError::Truncated) => return frames,
            Err(ProtocolError::Io(e)) if e.kind() == std::io::ErrorKind::ConnectionReset => {
                return frames
            }
            Err(e) => panic!("the connection must end, not fail otherwise: {e}"),
        }
    }
}

#[test]
fn a_silent_connection_gets_a_fatal_frame_after_the_handshake_time_out() {
    let server = spawn_with("empty_room", |c| {
        c.handshake_timeout = Duration::from_millis(300)
    });
    let mut bystander = connect(&server, "bystander");
    let mut silent = std::net::TcpStream::connect(server.addr()).unwrap();
    silent
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let asked = Instant::now();
    let frames = frames_until_closed(&mut silent);
    assert!(asked.elapsed() >= Duration::from_millis(300));
    match frames.as_slice() {
        [ServerFrame::Fatal { reason }] => assert!(reason.contains("handshake"), "{reason}"),
        other => panic!("expected one Fatal frame, got {other:?}"),
    }
    assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
}

#[test]
fn a_full_server_refuses_with_a_reason_and_frees_the_slot_of_a_leaver() {
    let server = spawn_with("empty_room", |c| c.max_clients = 2);
    let mut first = connect(&server, "first");
    let mut second = connect(&server, "second");
    let mut third = std::net::TcpStream::connect(server.addr()).unwrap();
    third
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    match frames_until_closed(&mut third).as_slice() {
        [ServerFrame::Refused { reason }] => assert!(reason.contains("server full"), "{reason}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert_eq!(first.get_ping_time().0, ReturnCode::OK);
    second.finish();
    // The slot is free once the leaver's task has ended, which follows its
    // socket's close by a moment: retry until served, within a deadline.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        match simx_client::Simx::start(
            &server.addr().to_string(),
            true,
            Duration::from_secs(5),
            "late",
        ) {
            Ok(mut late) => {
                assert_eq!(late.get_ping_time().0, ReturnCode::OK);
                break;
            }
            Err(e) => {
                assert!(e.to_string().contains("server full"), "{e}");
                assert!(
                    Instant::now() < deadline,
                    "the leaver's slot was never freed"
                );
                std::thread::yield_now();
            }
        }
    }
}

#[test]
fn a_client_that_stops_reading_is_dropped_and_its_claim_released() {
    let stall = Duration::from_millis(300);
    let server = spawn_with("empty_room", |c| c.stall_timeout = stall);
    let mut bystander = connect(&server, "bystander");
    let (_, robot) = bystander.get_object_handle("youBot", OpMode::OneshotWait);

    let mut stuck = raw_connect(&server, "stuck");
    let claim_and_fill = vec![
        Call::ClaimRobot { robot },
        Call::SetSignal {
            name: "big".into(),
            value: SignalValue::String(vec![3; 1 << 20]),
        },
    ];
    send_request(&mut stuck, 1, claim_and_fill, WireMode::Once);
    let results = read_results(&mut stuck, 1);
    assert!(
        results.iter().all(|r| matches!(r, CallResult::Ok(_))),
        "{results:?}"
    );
    assert_ne!(
        bystander.claim_robot(robot),
        ReturnCode::OK,
        "claimed by the stuck client"
    );

    // 64 MiB of replies asked for, far more than the sockets buffer, and none read.
    const ASKED: usize = 64;
    for seq in 0..ASKED as u64 {
        let get = Call::GetSignal {
            kind: SignalKind::String,
            name: "big".into(),
        };
        send_request(&mut stuck, 10 + seq, vec![get], WireMode::Once);
    }

    // The bystander is served meanwhile, and gets the robot once the stuck
    // client has been dropped.
    let deadline = Instant::now() + Duration::from_secs(20);
    while bystander.claim_robot(robot) != ReturnCode::OK {
        assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
        assert!(
            Instant::now() < deadline,
            "the client that stopped reading was never dropped"
        );
    }
    let replies = frames_until_closed(&mut stuck)
        .iter()
        .filter(|f| matches!(f, ServerFrame::Reply(_)))
        .count();
    assert!(replies < ASKED, "all {replies} replies arrived");
    let mut rest = Vec::new();
    assert!(matches!(stuck.read_to_end(&mut rest), Ok(0) | Err(_)));
}

/// Write the first `sent` bytes of a request frame whose body is `len` bytes.
fn start_a_large_frame(s: &mut std::net::TcpStream, len: usize, sent: usize) {
    use std::io::Write;
    let mut bytes = (len as u32).to_le_bytes().to_vec();
    bytes.resize(4 + sent, 0);
    s.write_all(&bytes).unwrap();
}

#[test]
fn large_frames_share_a_memory_budget_and_a_stalled_one_is_dropped() {
    let stall = Duration::from_millis(800);
    let server = spawn_with("empty_room", |c| {
        c.stall_timeout = stall;
        c.frame_memory = 20 << 20;
    });
    let mut bystander = connect(&server, "bystander");

    // A client announces a 15 MiB frame, sends 1 MiB of it and stops.
    let mut staller = raw_connect(&server, "staller");
    start_a_large_frame(&mut staller, 15 << 20, 1 << 20);
    // Loopback delivers those bytes at once; the server's thread, which
    // runs every connection, wakes the staller's task on its next turn,
    // and takes its room before anything else it reads. Round trips on
    // another connection give it those turns.
    for _ in 0..200 {
        assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
    }

    // A 10 MiB request does not fit beside it: it waits for the staller to go.
    let mut s = raw_connect(&server, "big");
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let big = std::thread::spawn(move || {
        let set = Call::SetSignal {
            name: "big".into(),
            value: SignalValue::String(vec![1; 10 << 20]),
        };
        let asked = Instant::now();
        send_request(&mut s, 1, vec![set], WireMode::Once);
        let results = read_results(&mut s, 1);
        (asked.elapsed(), results)
    });
    // Small calls do not wait.
    assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
    assert!(!big.is_finished(), "the large request waits for room");

    // The staller is dropped when its frame is overdue, and the large request goes through.
    match frames_until_closed(&mut staller).as_slice() {
        [ServerFrame::Fatal { reason }] => {
            assert!(reason.contains("did not arrive whole"), "{reason}")
        }
        other => panic!("expected one Fatal frame, got {other:?}"),
    }
    let (waited, results) = big.join().unwrap();
    assert!(matches!(&results[..], [CallResult::Ok(_)]), "{results:?}");
    assert!(
        waited >= stall / 4,
        "answered after {waited:?}, before the staller left"
    );

    // A frame larger than all the frame memory is refused at once.
    let server = spawn_with("empty_room", |c| c.frame_memory = 4 << 20);
    let mut s = raw_connect(&server, "too big");
    start_a_large_frame(&mut s, 5 << 20, 0);
    match frames_until_closed(&mut s).as_slice() {
        [ServerFrame::Fatal { reason }] => assert!(
            reason.contains("larger than the server's memory"),
            "{reason}"
        ),
        other => panic!("expected one Fatal frame, got {other:?}"),
    }
}

/// Connections that announce a 16 MiB frame before saying Hello (only the
/// four bytes `00 00 00 01`) would each hold 16 MiB of the shared frame
/// memory until their handshake time-out; 64 of them would hold it all.
/// A stranger's frames are capped instead, and a real client's large
/// request beside a hundred of them is answered at once.
#[test]
fn strangers_cannot_reserve_the_memory_of_large_requests() {
    use std::io::Write;
    const STRANGERS: usize = 100;
    let server = spawn_with("empty_room", |_| {});
    let mut bystander = connect(&server, "bystander");
    let strangers: Vec<std::net::TcpStream> = (0..STRANGERS)
        .map(|_| {
            let mut s = std::net::TcpStream::connect(server.addr()).unwrap();
            s.write_all(&[0, 0, 0, 1]).unwrap();
            s
        })
        .collect();
    // Round trips on another connection give the server's thread the turns
    // in which it reads the strangers' bytes.
    for _ in 0..200 {
        assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
    }

    // 80 calls with names of 1000 bytes: a frame over 64 KiB, which needs room.
    let mut s = raw_connect(&server, "large request");
    let calls: Vec<Call> = (0..80)
        .map(|k| Call::GetObjectHandle {
            name: format!("{k:04}{}", "x".repeat(996)),
        })
        .collect();
    let asked = Instant::now();
    send_request(&mut s, 1, calls, WireMode::Once);
    let results = read_results(&mut s, 1);
    let waited = asked.elapsed();
    assert_eq!(results.len(), 80);
    assert!(
        waited < Duration::from_secs(2),
        "the large request waited {waited:?} beside the strangers"
    );

    for mut stranger in strangers {
        stranger
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        match frames_until_closed(&mut stranger).as_slice() {
            [ServerFrame::Fatal { reason }] => {
                assert!(reason.contains("before the handshake"), "{reason}")
            }
            other => panic!("expected one Fatal frame, got {other:?}"),
        }
    }
}

/// A connection that never said Hello, holding a half-sent frame, does
/// not hold up the server's shutdown.
#[test]
fn shutdown_does_not_wait_for_a_stranger() {
    use std::io::Write;
    let server = spawn_with("empty_room", |c| {
        c.handshake_timeout = Duration::from_secs(60);
        c.stall_timeout = Duration::from_secs(60);
    });
    let mut bystander = connect(&server, "bystander");
    let mut stranger = std::net::TcpStream::connect(server.addr()).unwrap();
    // A frame of 1000 bytes announced, 10 of them sent.
    let mut half = 1000u32.to_le_bytes().to_vec();
    half.extend_from_slice(&[0; 10]);
    stranger.write_all(&half).unwrap();
    for _ in 0..200 {
        assert_eq!(bystander.get_ping_time().0, ReturnCode::OK);
    }

    let asked = Instant::now();
    server.stop().unwrap();
    let took = asked.elapsed();
    assert!(
        took < Duration::from_secs(2),
        "shutdown waited {took:?} for the stranger"
    );
    stranger
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    assert!(
        frames_until_closed(&mut stranger).is_empty(),
        "a stranger is closed without a word"
    );
}
