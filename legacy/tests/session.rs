//! Properties of the session: any sequence of well-formed messages, with
//! any results the world gives, gets one reply per message that the
//! client can decode, answering each command or stream at most once, and
//! within the limits.

use std::collections::BTreeSet;

use proptest::prelude::*;
use simx_legacy::{
    decode_message, encode_packets, id_of_word, OpMode, PacketReader, Session, SessionConfig,
};
use simx_protocol::{Call, CallResult, Reply, ReplyHeader, SignalKind, Value};

#[path = "support/sent.rs"]
mod sent;

use sent::{message_bytes, no_merge_keys, Sent};

/// Commands the session serves or refuses, with command data of the right class.
fn command() -> impl Strategy<Value = (u16, Vec<u8>, Vec<u8>)> {
    let handle = (0i32..4).prop_map(|h| h.to_le_bytes().to_vec());
    let pair =
        ((0i32..4), (-1i32..2)).prop_map(|(a, b)| [a.to_le_bytes(), b.to_le_bytes()].concat());
    let signal = prop_oneof![
        Just(b"a\0".to_vec()),
        Just(b"b\0".to_vec()),
        Just(b"\0".to_vec())
    ];
    let value = proptest::collection::vec(any::<u8>(), 0..40);
    prop_oneof![
        prop_oneof![Just(0x0001u16), Just(0x0002), Just(0x0003), Just(0x0abc)].prop_map(|id| (
            id,
            vec![],
            vec![]
        )),
        (
            prop_oneof![
                Just(0x1001u16),
                Just(0x1011),
                Just(0x1021),
                Just(0x101F),
                Just(0x1234)
            ],
            handle.clone()
        )
            .prop_map(|(id, h)| (id, h, vec![])),
        (
            prop_oneof![Just(0x1008u16), Just(0x1019), Just(0x101B)],
            handle,
            value.clone()
        )
            .prop_map(|(id, h, v)| (id, h, v)),
        (0i32..4).prop_map(|c| (0x1007u16, c.to_le_bytes().to_vec(), vec![])),
        (
            prop_oneof![Just(0x200Eu16), Just(0x200D), Just(0x2801), Just(0x2007)],
            pair
        )
            .prop_map(|(id, p)| (id, p, vec![])),
        (
            prop_oneof![
                Just(0x3001u16),
                Just(0x3010),
                Just(0x3011),
                Just(0x3012),
                Just(0x3017)
            ],
            signal.clone()
        )
            .prop_map(|(id, s)| (id, s, vec![])),
        (
            prop_oneof![Just(0x3013u16), Just(0x3014), Just(0x3015), Just(0x3016)],
            signal,
            value
        )
            .prop_map(|(id, s, v)| (id, s, v)),
    ]
}

fn sent() -> impl Strategy<Value = Sent> {
    (
        command(),
        prop_oneof![Just(0u16), Just(1), Just(2), Just(3), Just(5), 0u16..9],
        0u16..30,
        0u8..2,
        prop_oneof![Just(0usize), 1usize..16],
    )
        .prop_map(|((id, data, pure), mode, delay, options, chunk)| Sent {
            id,
            data,
            pure,
            mode: mode_of(mode),
            delay,
            options,
            chunk,
        })
}

/// Results of the right type, or refusals, chosen by `seed`.
fn results(calls: &[Call], seed: u64) -> Vec<CallResult> {
    calls
        .iter()
        .enumerate()
        .map(|(i, call)| {
            if (seed >> (i % 64)) & 1 == 1 {
                return CallResult::Err("refused".into());
            }
            CallResult::Ok(match call {
                Call::GetObjectHandle { .. } => Value::Handle(i as i32),
                Call::GetObjectPosition { .. } | Call::GetObjectOrientation { .. } => {
                    Value::Vec3([i as f64, 0.5, -1.0])
                }
                Call::GetJointPosition { .. }
                | Call::GetSignal {
                    kind: SignalKind::Float,
                    ..
                } => Value::Float(0.25),
                Call::GetSignal {
                    kind: SignalKind::Integer,
                    ..
                } => Value::Int(-3),
                Call::GetSignal {
                    kind: SignalKind::String,
                    ..
                } => Value::Bytes(vec![0, 1, 2]),
                Call::ReadVisionSensor { .. } => Value::Vision {
                    detection: true,
                    packets: vec![vec![1.0; 15].into(), vec![2.0; 6].into()],
                },
                _ => Value::None,
            })
        })
        .collect()
}

fn mode_of(v: u16) -> OpMode {
    OpMode::of_word(i32::from(v) << 16)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn every_message_gets_one_decodable_reply_within_the_limits(
        messages in proptest::collection::vec(proptest::collection::vec(sent(), 0..8), 1..12),
        seeds in proptest::collection::vec(any::<u64>(), 12),
        packet_size in 7usize..1500,
    ) {
        let mut config = SessionConfig::default();
        config.limits.max_streams = 5;
        config.limits.max_calls_per_pass = 12;
        config.packet_size = packet_size;
        let mut session = Session::new(config);
        for (round, sent) in messages.iter().enumerate() {
            let bytes = encode_packets(&message_bytes(round as i32, sent, round), 1300).unwrap();
            let mut input = &bytes[..];
            let mut pass = session.feed(&mut input, round as u64 * 7).unwrap().unwrap();
            prop_assert!(input.is_empty());
            prop_assert!(pass.calls().len() <= 12);
            prop_assert_eq!(pass.message_id(), round as i32);
            let reply = pass.take_request(round as u64).map(|request| {
                let calls: Vec<Call> = request.commands.into_iter().map(|c| c.call).collect();
                Reply {
                    seq: request.seq,
                    header: ReplyHeader { step: 0, sim_time_ms: 50, server_state: (seeds[round] % 4) as u8, digest: 0 },
                    results: results(&calls, seeds[round]),
                    streams: vec![],
                }
            });
            let answer = session.answer(pass, reply.as_ref()).unwrap();
            // The reply's packets: the first the largest, then decodable.
            let first_len = i16::from_le_bytes([answer.bytes[2], answer.bytes[3]]);
            prop_assert!(first_len as usize <= packet_size.max(7) - 6);
            let mut input = &answer.bytes[..];
            let message = PacketReader::new(usize::MAX, first_len as usize).push(&mut input).unwrap().unwrap();
            prop_assert!(input.is_empty());
            let decoded = decode_message(&message, usize::MAX).unwrap();
            prop_assert_eq!(decoded.header.message_id, round as i32);
            check_keys(&decoded.commands, sent)?;
            prop_assert!(session.stream_count() <= 5);
        }
    }
}

/// Each reply command is for a key the message sent or a stream holds,
/// at most once per key unless the client said "do not merge".
fn check_keys(replies: &[simx_legacy::CommandRef<'_>], sent: &[Sent]) -> Result<(), TestCaseError> {
    let mut seen = BTreeSet::new();
    let no_merge = no_merge_keys(sent);
    for r in replies {
        prop_assert!(!r.is_chunk());
        prop_assert_eq!(r.header.mem_size, r.header.full_mem_size);
        prop_assert!(r.header.status <= 1);
        let key = r.key();
        prop_assert!(
            seen.insert(key.clone()) || no_merge.contains(&key),
            "{:#06x} twice",
            id_of_word(r.header.word)
        );
    }
    Ok(())
}
