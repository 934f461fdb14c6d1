//! Any bytes through the legacy remote API decoders: the packet reader
//! and the message decoder never panic nor hold more than their limits,
//! and what decodes encodes back to bytes that decode to the same.
#![no_main]

use libfuzzer_sys::fuzz_target;
use simx_legacy::{decode_message, encode_packets, Block, Message, PacketReader};

/// Limits small enough that the fuzzer reaches them.
const MAX_MESSAGE: usize = 4096;
const MAX_PAYLOAD: usize = 600;
const MAX_COMMANDS: usize = 32;

/// The whole blocks of `m` encoded again, and decoded again: the same
/// words, command data, pure data, delays and options.
fn round_trip(m: &Message<'_>) {
    let mut bytes = Vec::new();
    m.header.encode(&mut bytes);
    let whole: Vec<_> = m.commands.iter().filter(|c| !c.is_chunk()).collect();
    for c in &whole {
        Block {
            word: c.header.word,
            data: c.data,
            pure: c.pure,
            delay_or_split: c.header.delay_or_split,
            sim_time: c.header.sim_time,
            status: c.header.status,
        }
        .encode(&mut bytes);
    }
    let again = decode_message(&bytes, MAX_COMMANDS).expect("an encoded message decodes");
    assert_eq!(again.header, m.header);
    assert_eq!(again.commands.len(), whole.len());
    for (a, c) in again.commands.iter().zip(&whole) {
        assert_eq!(
            (a.header.word, a.data, a.pure),
            (c.header.word, c.data, c.pure)
        );
        assert_eq!(
            (a.header.delay_or_split, a.header.status),
            (c.header.delay_or_split, c.header.status)
        );
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = decode_message(data, MAX_COMMANDS) {
        round_trip(&m);
    }
    let mut reader = PacketReader::new(MAX_MESSAGE, MAX_PAYLOAD);
    let mut input = data;
    while let Ok(Some(message)) = reader.push(&mut input) {
        assert!(message.len() <= MAX_MESSAGE);
        let packets = encode_packets(&message, 1300).expect("a read message encodes");
        let mut again = &packets[..];
        let read = PacketReader::new(MAX_MESSAGE, MAX_PAYLOAD).push(&mut again);
        assert_eq!(read, Ok(Some(message.clone())));
        if let Ok(m) = decode_message(&message, MAX_COMMANDS) {
            round_trip(&m);
        }
    }
    assert!(reader.buffered() <= MAX_MESSAGE);
});
