//! Properties of the codec: what is encoded decodes to the same, however
//! the bytes are cut; truncated or corrupted input gives an error or an
//! incomplete read, never a panic; lengths past the limits are refused.

use proptest::prelude::*;
use simx_legacy::{
    decode_message, encode_packets, Block, LegacyError, MessageHeader, OpMode, PacketReader,
    MESSAGE_HEADER_LEN,
};

/// A command as the client would send it.
#[derive(Debug, Clone)]
struct Spec {
    word: i32,
    data: Vec<u8>,
    pure: Vec<u8>,
    delay: u16,
    options: u8,
}

fn name() -> impl Strategy<Value = Vec<u8>> {
    // Any bytes but NUL, then the NUL.
    proptest::collection::vec(1u8..=255, 0..24).prop_map(|mut v| {
        v.push(0);
        v
    })
}

fn id_and_data() -> impl Strategy<Value = (u16, Vec<u8>)> {
    let bytes = |n| proptest::collection::vec(any::<u8>(), n);
    prop_oneof![
        (0x0001u16..0x1000).prop_map(|id| (id, vec![])),
        (0x1001u16..0x2000, bytes(4)),
        (0x2001u16..0x3000, bytes(8)),
        (0x3001u16..0x3400, name()),
        (0x3401u16..0x3500, bytes(4), name(), name())
            .prop_map(|(id, i, a, b)| (id, [i, a, b].concat())),
        prop_oneof![Just(0u16), Just(0x1000), Just(0x3400), 0x3500u16..]
            .prop_map(|id| (id, vec![])),
    ]
}

fn spec() -> impl Strategy<Value = Spec> {
    (
        id_and_data(),
        0u16..12,
        proptest::collection::vec(any::<u8>(), 0..300),
        any::<u16>(),
        any::<u8>(),
    )
        .prop_map(|((id, data), mode, pure, delay, options)| Spec {
            word: i32::from(id) | (i32::from(mode) << 16),
            data,
            pure,
            delay,
            options,
        })
}

fn header() -> impl Strategy<Value = MessageHeader> {
    (any::<i32>(), any::<i32>(), any::<u8>()).prop_map(|(message_id, client_time, version)| {
        MessageHeader {
            version,
            message_id,
            client_time,
            ..MessageHeader::default()
        }
    })
}

fn encode(header: &MessageHeader, specs: &[Spec]) -> Vec<u8> {
    let mut m = Vec::new();
    header.encode(&mut m);
    for s in specs {
        Block {
            word: s.word,
            data: &s.data,
            pure: &s.pure,
            delay_or_split: s.delay,
            sim_time: 0,
            status: s.options,
        }
        .encode(&mut m);
    }
    m
}

/// Feed `bytes` to a reader in pieces cut at `cuts` (fractions of the length).
fn read_in_pieces(bytes: &[u8], cuts: &[f64], max_len: usize) -> Result<Vec<Vec<u8>>, LegacyError> {
    let mut points: Vec<usize> = cuts
        .iter()
        .map(|c| (c * bytes.len() as f64) as usize)
        .collect();
    points.push(bytes.len());
    points.sort_unstable();
    let mut reader = PacketReader::new(max_len, 32767);
    let (mut messages, mut from) = (Vec::new(), 0);
    for to in points {
        let mut input = &bytes[from..to];
        while let Some(m) = reader.push(&mut input)? {
            messages.push(m);
        }
        from = to;
    }
    Ok(messages)
}

proptest! {
    #[test]
    fn what_is_encoded_decodes_to_the_same(
        header in header(),
        specs in proptest::collection::vec(spec(), 0..12),
        packet_size in 7usize..2000,
        cuts in proptest::collection::vec(0.0f64..1.0, 0..6),
    ) {
        let message = encode(&header, &specs);
        let packets = encode_packets(&message, packet_size).unwrap();
        let read = read_in_pieces(&packets, &cuts, 1 << 20).unwrap();
        prop_assert_eq!(&read, &vec![message.clone()]);
        let decoded = decode_message(&read[0], 64).unwrap();
        prop_assert_eq!(decoded.header, header);
        prop_assert_eq!(decoded.commands.len(), specs.len());
        for (c, s) in decoded.commands.iter().zip(&specs) {
            prop_assert_eq!(c.header.word, s.word);
            prop_assert_eq!(c.data, &s.data[..]);
            prop_assert_eq!(c.pure, &s.pure[..]);
            prop_assert_eq!((c.header.delay_or_split, c.header.status), (s.delay, s.options));
            prop_assert!(!c.is_chunk());
            prop_assert_eq!(c.mode(), OpMode::of_word(s.word));
        }
    }

    #[test]
    fn packets_cut_short_are_an_incomplete_read(
        specs in proptest::collection::vec(spec(), 0..6),
        packet_size in 7usize..400,
        keep in 0.0f64..1.0,
    ) {
        let packets = encode_packets(&encode(&MessageHeader::default(), &specs), packet_size).unwrap();
        let cut = ((packets.len() as f64) * keep) as usize;
        let mut input = &packets[..cut.min(packets.len() - 1)];
        let mut reader = PacketReader::new(1 << 20, 32767);
        prop_assert_eq!(reader.push(&mut input), Ok(None));
        prop_assert!(input.is_empty());
    }

    #[test]
    fn a_message_cut_short_decodes_to_a_prefix_or_an_error(
        specs in proptest::collection::vec(spec(), 1..6),
        keep in 0.0f64..1.0,
    ) {
        let message = encode(&MessageHeader::default(), &specs);
        let cut = ((message.len() as f64) * keep) as usize;
        match decode_message(&message[..cut], 64) {
            Ok(m) => {
                prop_assert!(m.commands.len() < specs.len());
                for (c, s) in m.commands.iter().zip(&specs) {
                    prop_assert_eq!(c.pure, &s.pure[..]);
                }
            }
            Err(LegacyError::MessageTooShort { len }) => prop_assert!(len < MESSAGE_HEADER_LEN),
            Err(LegacyError::BadCommand { .. } | LegacyError::UnterminatedString { .. }) => {}
            Err(other) => prop_assert!(false, "unexpected {other:?}"),
        }
    }

    #[test]
    fn corrupted_sizes_never_panic(
        specs in proptest::collection::vec(spec(), 1..4),
        at in 0usize..4,
        field in 0usize..3,
        value in any::<i32>(),
    ) {
        let mut message = encode(&MessageHeader::default(), &specs);
        // Overwrite mem_size, full_mem_size or pdata_offset1 of one block.
        let mut offset = MESSAGE_HEADER_LEN;
        for s in specs.iter().take(at.min(specs.len() - 1)) {
            offset += 26 + s.data.len() + s.pure.len();
        }
        let pos = offset + [0, 4, 10][field];
        message[pos..pos + 4].copy_from_slice(&value.to_le_bytes());
        let _ = decode_message(&message, 64);
    }

    #[test]
    fn any_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = decode_message(&bytes, 64);
        let mut input = &bytes[..];
        let mut reader = PacketReader::new(4096, 1294);
        while !input.is_empty() {
            match reader.push(&mut input) {
                Ok(Some(m)) => { let _ = decode_message(&m, 64); }
                Ok(None) => break,
                Err(_) => break,
            }
        }
    }

    #[test]
    fn a_message_past_the_limit_is_refused_before_it_is_read(
        len in 200usize..5000,
        limit in 18usize..199,
        packet_size in 7usize..1300,
    ) {
        let packets = encode_packets(&vec![0u8; len], packet_size).unwrap();
        let mut reader = PacketReader::new(limit, 32767);
        let mut input = &packets[..];
        let mut result = Ok(None);
        while !input.is_empty() {
            result = reader.push(&mut input);
            if result.is_err() { break; }
        }
        match result {
            Err(LegacyError::MessageTooLong { max, .. }) => prop_assert_eq!(max, limit),
            other => prop_assert!(false, "{other:?}"),
        }
        prop_assert!(reader.buffered() <= limit);
    }

    #[test]
    fn a_packet_past_the_payload_limit_is_refused_from_its_header(
        len in 1usize..4000,
        max in 1usize..4000,
    ) {
        let packets = encode_packets(&vec![7u8; len], len + 6).unwrap();
        let mut input = &packets[..6];
        let result = PacketReader::new(1 << 20, max).push(&mut input);
        if len > max {
            prop_assert_eq!(result, Err(LegacyError::BadPacketLength { len: len as i32, max }));
        } else {
            prop_assert_eq!(result, Ok(None));
        }
    }
}
