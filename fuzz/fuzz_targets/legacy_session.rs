//! Any sequence of well-formed legacy messages (known and unknown
//! commands, every mode, options, delays, split chunks) through a legacy
//! session, with any results of the right call count: every message gets
//! one reply that decodes, stamped with its id, answering each key at most
//! once (unless the client said "do not merge"), within the limits.
#![no_main]

use std::collections::BTreeSet;

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use simx_legacy::{decode_message, encode_packets, OpMode, PacketReader, Session, SessionConfig};
use simx_protocol::{Call, CallResult, Reply, ReplyHeader, SignalKind, Value};

#[path = "../../legacy/tests/support/sent.rs"]
mod sent;

use sent::{message_bytes, no_merge_keys, Sent};

/// Ids the thesis, the TRS toolbox and DQ send, and a few nobody serves.
const IDS: [u16; 30] = [
    0x0001, 0x0002, 0x0003, 0x000A, 0x0abc, 0x1001, 0x1002, 0x1007, 0x1008, 0x1011, 0x1019, 0x101B,
    0x101F, 0x1021, 0x1801, 0x1fff, 0x2007, 0x200D, 0x200E, 0x2801, 0x3001, 0x3010, 0x3011, 0x3012,
    0x3014, 0x3015, 0x3016, 0x3017, 0x3401, 0x4000,
];

fn name(u: &mut Unstructured<'_>) -> Result<Vec<u8>> {
    let mut n: Vec<u8> = [&b"a"[..], b"b", b"", b"youBot"][u.choose_index(4)?].to_vec();
    n.push(0);
    Ok(n)
}

fn command_data(u: &mut Unstructured<'_>, id: u16) -> Result<Vec<u8>> {
    let int = |u: &mut Unstructured<'_>| -> Result<[u8; 4]> {
        Ok(u.int_in_range(-2i32..=4)?.to_le_bytes())
    };
    Ok(match id {
        0x1001..=0x1fff => int(u)?.to_vec(),
        0x2001..=0x2fff => [int(u)?, int(u)?].concat(),
        0x3001..=0x33ff => name(u)?,
        0x3401..=0x34ff => [int(u)?.to_vec(), name(u)?, name(u)?].concat(),
        _ => vec![],
    })
}

fn sent(u: &mut Unstructured<'_>) -> Result<Sent> {
    let id = IDS[u.choose_index(IDS.len())?];
    let data = command_data(u, id)?;
    let pure_len = u.int_in_range(0usize..=40)?;
    let pure = u.bytes(pure_len)?.to_vec();
    let mode = OpMode::of_word(i32::from(u.int_in_range(0u16..=8)?) << 16);
    let delay = u.int_in_range(0u16..=20)?;
    let options = u.int_in_range(0u8..=1)?;
    let chunk = if u.ratio(1, 5)? {
        u.int_in_range(1usize..=16)?
    } else {
        0
    };
    Ok(Sent {
        id,
        data,
        pure,
        mode,
        delay,
        options,
        chunk,
    })
}

fn result(u: &mut Unstructured<'_>, call: &Call) -> Result<CallResult> {
    if u.ratio(1, 4)? {
        return Ok(CallResult::Err("refused".into()));
    }
    Ok(CallResult::Ok(match call {
        Call::GetObjectHandle { .. } => Value::Handle(u.arbitrary()?),
        Call::GetObjectPosition { .. } | Call::GetObjectOrientation { .. } => {
            Value::Vec3(u.arbitrary()?)
        }
        Call::GetJointPosition { .. }
        | Call::GetSignal {
            kind: SignalKind::Float,
            ..
        } => Value::Float(u.arbitrary()?),
        Call::GetSignal {
            kind: SignalKind::Integer,
            ..
        } => Value::Int(u.arbitrary()?),
        Call::GetSignal {
            kind: SignalKind::String,
            ..
        } => Value::Bytes(u.arbitrary()?),
        Call::ReadVisionSensor { .. } => Value::Vision {
            detection: u.arbitrary()?,
            packets: vec![
                u.arbitrary::<Vec<f32>>()?.into(),
                u.arbitrary::<Vec<f32>>()?.into(),
            ],
        },
        // A value of the wrong type now and then: the session must refuse it, not panic.
        _ if u.ratio(1, 8)? => Value::Int(1),
        _ => Value::None,
    }))
}

fn check_reply(bytes: &[u8], id: i32, sent: &[Sent]) {
    let mut input = bytes;
    let m = PacketReader::new(usize::MAX, 32767)
        .push(&mut input)
        .expect("reply packets")
        .expect("a whole reply");
    assert!(input.is_empty());
    let reply = decode_message(&m, usize::MAX).expect("the reply decodes");
    assert_eq!(reply.header.message_id, id);
    let no_merge = no_merge_keys(sent);
    let mut seen = BTreeSet::new();
    for c in &reply.commands {
        assert!(!c.is_chunk() && c.header.status <= 1);
        assert!(
            seen.insert(c.key()) || no_merge.contains(&c.key()),
            "a key answered twice"
        );
    }
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let mut config = SessionConfig::default();
    config.limits.max_streams = 8;
    config.limits.max_calls_per_pass = 24;
    config.limits.max_pending_splits = 4;
    config.limits.max_split_bytes = 256;
    config.packet_size = u.int_in_range(7usize..=1300)?;
    let mut session = Session::new(config);
    let mut now = 0u64;
    for round in 0..u.int_in_range(1usize..=16)? {
        let count = u.int_in_range(0usize..=8)?;
        let batch: Vec<Sent> = (0..count).map(|_| sent(u)).collect::<Result<_>>()?;
        let bytes = encode_packets(&message_bytes(round as i32, &batch, round % 4), 1300).unwrap();
        now += u64::from(u.int_in_range(0u8..=30)?);
        let mut input = &bytes[..];
        let mut pass = session
            .feed(&mut input, now)
            .expect("well-formed")
            .expect("whole");
        assert!(pass.calls().len() <= 24);
        let reply = match pass.take_request(round as u64) {
            Some(request) => {
                let calls: Vec<Call> = request.commands.into_iter().map(|c| c.call).collect();
                let results = calls.iter().map(|c| result(u, c)).collect::<Result<_>>()?;
                let header = ReplyHeader {
                    step: round as u64,
                    sim_time_ms: u.arbitrary()?,
                    server_state: u.int_in_range(0u8..=3)?,
                    digest: 0,
                };
                Some(Reply {
                    seq: request.seq,
                    header,
                    results,
                    streams: vec![],
                })
            }
            None => None,
        };
        let answer = session
            .answer(pass, reply.as_ref())
            .expect("one result per call");
        check_reply(&answer.bytes, round as i32, &batch);
        assert!(session.stream_count() <= 8 && session.split_count() <= 4);
        if answer.close {
            break;
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
