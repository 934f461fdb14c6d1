//! Property tests: every message round-trips, and truncated, oversized or
//! garbage frames give errors, never panics or huge allocations.

use proptest::prelude::*;
use simx_protocol::*;

#[path = "support/handle_calls.rs"]
mod handle_calls;

use handle_calls::{handle_calls, HANDLE_CALLS};

/// Any float but NaN (which is not equal to itself, so cannot round-trip
/// through `PartialEq`).
fn number() -> impl Strategy<Value = f64> {
    use prop::num::f64::{INFINITE, NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO | INFINITE
}

fn name() -> impl Strategy<Value = String> {
    "[a-z]{0,11}(#[0-9])?"
}

fn signal_kind() -> impl Strategy<Value = SignalKind> {
    prop_oneof![
        Just(SignalKind::Integer),
        Just(SignalKind::Float),
        Just(SignalKind::String),
    ]
}

fn signal_value() -> impl Strategy<Value = SignalValue> {
    prop_oneof![
        any::<i32>().prop_map(SignalValue::Integer),
        number().prop_map(SignalValue::Float),
        prop::collection::vec(any::<u8>(), 0..40).prop_map(SignalValue::String),
    ]
}

/// Every call, each as likely (but the six without arguments, which share one arm).
fn call() -> impl Strategy<Value = Call> {
    let handle = any::<i32>;
    prop_oneof![
        HANDLE_CALLS => handle_calls(handle, name(), number()),
        1 => (signal_kind(), name()).prop_map(|(kind, name)| Call::GetSignal { kind, name }),
        1 => (name(), signal_value()).prop_map(|(name, value)| Call::SetSignal { name, value }),
        1 => (signal_kind(), name()).prop_map(|(kind, name)| Call::ClearSignal { kind, name }),
        1 => any::<bool>().prop_map(|enable| Call::Synchronous { enable }),
        1 => handle().prop_map(|object| Call::GetObjectVelocity { object }),
        1 => handle().prop_map(|joint| Call::GetJointVelocity { joint }),
        1 => prop_oneof![
            Just(Call::StartSimulation),
            Just(Call::PauseSimulation),
            Just(Call::StopSimulation),
            Just(Call::SynchronousTrigger),
            Just(Call::Ping),
            Just(Call::GetDigest),
        ],
    ]
}

fn command() -> impl Strategy<Value = Command> {
    let mode = prop_oneof![
        Just(WireMode::Once),
        Just(WireMode::Stream),
        Just(WireMode::Discontinue),
    ];
    (call(), mode).prop_map(|(call, mode)| Command { call, mode })
}

fn request() -> impl Strategy<Value = Request> {
    (any::<u64>(), prop::collection::vec(command(), 0..6))
        .prop_map(|(seq, commands)| Request { seq, commands })
}

fn client_frame() -> impl Strategy<Value = ClientFrame> {
    prop_oneof![
        1 => (name(), any::<u32>(), name()).prop_map(|(protocol, version, client_name)| {
            ClientFrame::Hello {
                protocol,
                version,
                client_name,
            }
        }),
        4 => request().prop_map(ClientFrame::Request),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn messages_round_trip(msg in client_frame()) {
        let bytes = encode_frame(&msg).unwrap();
        let (back, used): (ClientFrame, usize) = try_decode(&bytes).unwrap().unwrap();
        prop_assert_eq!(used, bytes.len());
        prop_assert_eq!(&back, &msg);
        let via_reader: ClientFrame = read_frame(&mut &bytes[..]).unwrap().unwrap();
        prop_assert_eq!(via_reader, msg);
    }

    #[test]
    fn truncated_frames_are_incomplete_or_errors(msg in client_frame()) {
        let bytes = encode_frame(&msg).unwrap();
        for cut in 0..bytes.len() {
            // A prefix is never a complete message.
            prop_assert!(try_decode::<ClientFrame>(&bytes[..cut]).unwrap().is_none());
            let res = read_frame::<ClientFrame, _>(&mut &bytes[..cut]);
            if cut == 0 {
                prop_assert!(matches!(res, Ok(None)));
            } else {
                prop_assert!(matches!(res, Err(ProtocolError::Truncated)), "cut {}: {:?}", cut, res);
            }
        }
    }

    #[test]
    fn garbage_bodies_never_panic(body in prop::collection::vec(any::<u8>(), 0..64)) {
        let mut frame = (body.len() as u32).to_le_bytes().to_vec();
        frame.extend_from_slice(&body);
        match try_decode::<ClientFrame>(&frame) {
            Ok(Some((_, used))) => prop_assert_eq!(used, frame.len()),
            Ok(None) => prop_assert!(false, "a whole frame is never incomplete"),
            Err(ProtocolError::Malformed(_)) => {}
            Err(e) => prop_assert!(false, "unexpected {}", e),
        }
    }

    #[test]
    fn command_size_bounds_cover_their_encoding(request in request()) {
        let bound: usize = REQUEST_OVERHEAD
            + request
                .commands
                .iter()
                .map(Command::encoded_len_bound)
                .sum::<usize>();
        let frame = ClientFrame::Request(request);
        let len = encode_frame(&frame).unwrap().len();
        prop_assert!(len <= bound, "{} > {}: {:?}", len, bound, frame);
    }
}

#[test]
fn replies_round_trip() {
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
            packets: vec![vec![1.0; 15].into(), vec![2.0; 1370].into()],
        })],
        streams: vec![(Call::GetDigest, CallResult::Err("no".into()))],
    });
    let bytes = encode_frame(&reply).unwrap();
    assert_eq!(try_decode::<ServerFrame>(&bytes).unwrap().unwrap().0, reply);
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
fn unknown_variants_and_huge_lengths_are_malformed() {
    let frame_of = |body: &[u8]| {
        let mut frame = (body.len() as u32).to_le_bytes().to_vec();
        frame.extend_from_slice(body);
        frame
    };
    // ClientFrame has two variants: tag 2 is none of them.
    assert!(matches!(
        try_decode::<ClientFrame>(&frame_of(&[2])),
        Err(ProtocolError::Malformed(_))
    ));
    // A vector length claiming billions of elements is rejected by the decode limit.
    let mut body = vec![1u8]; // ClientFrame::Request
    body.push(0); // seq = 0
    body.extend_from_slice(&[0xFD, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F]); // u64 varint length
    assert!(try_decode::<ClientFrame>(&frame_of(&body)).is_err());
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
fn a_long_name_and_value_count_in_full_in_the_size_bound() {
    let big = Command {
        call: Call::SetSignal {
            name: "n".repeat(5000),
            value: SignalValue::String(vec![7; 100_000]),
        },
        mode: WireMode::Once,
    };
    let frame = ClientFrame::Request(Request {
        seq: u64::MAX,
        commands: vec![big.clone()],
    });
    assert!(encode_frame(&frame).unwrap().len() <= REQUEST_OVERHEAD + big.encoded_len_bound());
}
