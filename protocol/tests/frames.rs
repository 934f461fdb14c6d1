//! Randomised property tests: every message round-trips, and truncated,
//! oversized or garbage frames give errors, never panics or huge allocations.

use simx_protocol::*;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn int(&mut self) -> i32 {
        self.next() as i32
    }
    fn float(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 40) as f64 - 4096.0
    }
    fn name(&mut self) -> String {
        let n = (self.next() % 12) as usize;
        (0..n)
            .map(|_| char::from(b'a' + (self.next() % 26) as u8))
            .collect::<String>()
            + "#0"
    }
}

fn random_call(r: &mut Rng) -> Call {
    match r.next() % 14 {
        0 => Call::GetObjectHandle { name: r.name() },
        1 => Call::GetObjectPosition {
            object: r.int(),
            relative_to: r.int(),
        },
        2 => Call::GetObjectOrientation {
            object: r.int(),
            relative_to: -1,
        },
        3 => Call::SetJointTargetVelocity {
            joint: r.int(),
            velocity: r.float(),
        },
        4 => Call::ReadVisionSensor { sensor: r.int() },
        5 => Call::SetIntegerSignal {
            name: r.name(),
            value: r.int(),
        },
        6 => Call::SetStringSignal {
            name: r.name(),
            value: r.name().into_bytes(),
        },
        7 => Call::SetFloatSignal {
            name: r.name(),
            value: r.float(),
        },
        8 => Call::SynchronousTrigger,
        9 => Call::Synchronous {
            enable: r.next() % 2 == 0,
        },
        10 => Call::ClaimRobot { robot: r.int() },
        11 => Call::GetDigest,
        12 => Call::ReadHokuyo { sensor: r.int() },
        _ => Call::StopSimulation,
    }
}

fn random_frame(r: &mut Rng) -> ClientFrame {
    if r.next() % 5 == 0 {
        return ClientFrame::Hello {
            protocol: r.name(),
            version: r.next() as u32,
            client_name: r.name(),
        };
    }
    let n = (r.next() % 6) as usize;
    let modes = [WireMode::Once, WireMode::Stream, WireMode::Discontinue];
    ClientFrame::Request(Request {
        seq: r.next(),
        commands: (0..n)
            .map(|_| Command {
                call: random_call(r),
                mode: modes[(r.next() % 3) as usize],
            })
            .collect(),
    })
}

#[test]
fn random_messages_round_trip() {
    let mut r = Rng(0x9E37_79B9_7F4A_7C15);
    for _ in 0..5000 {
        let msg = random_frame(&mut r);
        let bytes = encode_frame(&msg).unwrap();
        let (back, used): (ClientFrame, usize) = try_decode(&bytes).unwrap().unwrap();
        assert_eq!(used, bytes.len());
        assert_eq!(back, msg);
        let via_reader: ClientFrame = read_frame(&mut &bytes[..]).unwrap().unwrap();
        assert_eq!(via_reader, msg);
    }
    let reply = ServerFrame::Reply(Reply {
        seq: 7,
        header: ReplyHeader {
            step: 3,
            sim_time_ms: 150,
            server_state: 1,
            digest: 42,
        },
        results: vec![CallResult::Ok(Value::Vision {
            detection: false,
            packets: vec![vec![1.0; 15], vec![2.0; 1370]],
        })],
        streams: vec![(Call::GetDigest, CallResult::Err("no".into()))],
    });
    let bytes = encode_frame(&reply).unwrap();
    assert_eq!(try_decode::<ServerFrame>(&bytes).unwrap().unwrap().0, reply);
}

#[test]
fn truncated_frames_are_incomplete_or_errors() {
    let mut r = Rng(42);
    for _ in 0..500 {
        let bytes = encode_frame(&random_frame(&mut r)).unwrap();
        for cut in 0..bytes.len() {
            // A prefix is never a complete message.
            assert!(try_decode::<ClientFrame>(&bytes[..cut]).unwrap().is_none());
            let res = read_frame::<ClientFrame, _>(&mut &bytes[..cut]);
            if cut == 0 {
                assert!(matches!(res, Ok(None)));
            } else {
                assert!(
                    matches!(res, Err(ProtocolError::Truncated)),
                    "cut {cut}: {res:?}"
                );
            }
        }
    }
}

#[test]
fn oversized_length_is_refused_before_allocating() {
    let mut bytes = (MAX_FRAME_LEN + 1).to_le_bytes().to_vec();
    bytes.extend_from_slice(&[0; 16]);
    assert!(matches!(
        try_decode::<ClientFrame>(&bytes),
        Err(ProtocolError::FrameTooLarge { .. })
    ));
    assert!(matches!(
        read_frame::<ClientFrame, _>(&mut &bytes[..]),
        Err(ProtocolError::FrameTooLarge { .. })
    ));
    let huge = u32::MAX.to_le_bytes();
    assert!(matches!(
        try_decode::<ClientFrame>(&huge),
        Err(ProtocolError::FrameTooLarge { .. })
    ));
}

#[test]
fn garbage_bodies_never_panic() {
    let mut r = Rng(7);
    let mut errors = 0;
    for _ in 0..20_000 {
        let n = (r.next() % 64) as usize;
        let body: Vec<u8> = (0..n).map(|_| r.next() as u8).collect();
        let mut frame = (n as u32).to_le_bytes().to_vec();
        frame.extend_from_slice(&body);
        match try_decode::<ClientFrame>(&frame) {
            Ok(Some((_, used))) => assert_eq!(used, frame.len()),
            Ok(None) => panic!("a whole frame is never incomplete"),
            Err(ProtocolError::Malformed(_)) => errors += 1,
            Err(e) => panic!("unexpected {e}"),
        }
    }
    assert!(errors > 10_000, "most garbage is rejected ({errors})");
    // A vector length claiming billions of elements is rejected by the decode limit.
    let mut body = vec![1u8]; // ClientFrame::Request
    body.push(0); // seq = 0
    body.extend_from_slice(&[0xFD, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F]); // u64 varint length
    let mut frame = (body.len() as u32).to_le_bytes().to_vec();
    frame.extend_from_slice(&body);
    assert!(try_decode::<ClientFrame>(&frame).is_err());
}

#[test]
fn buffers_give_back_what_a_large_frame_took() {
    use simx_protocol::{shrink_after_burst, BUFFER_KEEP};
    let mut buf: Vec<u8> = Vec::with_capacity(16 << 20);
    buf.extend_from_slice(&[1, 2, 3]);
    shrink_after_burst(&mut buf);
    assert!(buf.capacity() < 4 * BUFFER_KEEP, "{}", buf.capacity());
    assert_eq!(buf, [1, 2, 3]);
    // Still holding the start of a large frame: kept as it is.
    let mut partial = vec![0u8; 1 << 20];
    partial.reserve(15 << 20);
    let cap = partial.capacity();
    shrink_after_burst(&mut partial);
    assert_eq!(partial.capacity(), cap);
}

#[test]
fn command_size_bounds_cover_their_encoding() {
    let mut r = Rng(0x2545_F491_4F6C_DD1D);
    for _ in 0..5000 {
        if let ClientFrame::Request(request) = random_frame(&mut r) {
            let bound: usize = REQUEST_OVERHEAD
                + request
                    .commands
                    .iter()
                    .map(Command::encoded_len_bound)
                    .sum::<usize>();
            let frame = ClientFrame::Request(request);
            let len = encode_frame(&frame).unwrap().len();
            assert!(len <= bound, "{len} > {bound}: {frame:?}");
        }
    }
    // A long name and a long value count in full.
    let big = Command {
        call: Call::SetStringSignal {
            name: "n".repeat(5000),
            value: vec![7; 100_000],
        },
        mode: WireMode::Once,
    };
    let frame = ClientFrame::Request(Request {
        seq: u64::MAX,
        commands: vec![big.clone()],
    });
    assert!(encode_frame(&frame).unwrap().len() <= REQUEST_OVERHEAD + big.encoded_len_bound());
}
