//! What a test client sends a legacy session, and the message that carries
//! it: shared by the session's property tests (`session.rs`) and its fuzz
//! target (`fuzz/fuzz_targets/legacy_session.rs`, which includes this file).

use std::collections::BTreeSet;

use simx_legacy::{encode_chunk, word, Block, CommandKey, MessageHeader, OpMode, OPTION_NO_MERGE};

/// One command as the client sends it.
#[derive(Debug, Clone)]
pub struct Sent {
    /// Command id (`simx_cmd_*`).
    pub id: u16,
    /// Command data.
    pub data: Vec<u8>,
    /// Pure data.
    pub pure: Vec<u8>,
    /// Operation mode.
    pub mode: OpMode,
    /// Streaming delay, ms, or split chunk size.
    pub delay: u16,
    /// The block's status byte: the client's options ([`OPTION_NO_MERGE`]).
    pub options: u8,
    /// Split into chunks of this many bytes (0: whole).
    pub chunk: usize,
}

/// The message `message_id` holding `sent`; a split command's chunk is its
/// chunk number `chunk_index` (one chunk per message, as the client sends them).
pub fn message_bytes(message_id: i32, sent: &[Sent], chunk_index: usize) -> Vec<u8> {
    let mut m = Vec::new();
    MessageHeader {
        message_id,
        ..MessageHeader::default()
    }
    .encode(&mut m);
    for s in sent {
        let block = Block {
            word: word(s.id, s.mode),
            data: &s.data,
            pure: &s.pure,
            delay_or_split: s.delay,
            sim_time: 0,
            status: s.options,
        };
        if s.chunk == 0 {
            block.encode(&mut m);
        } else {
            encode_chunk(&block, s.chunk, chunk_index, &mut m);
        }
    }
    m
}

/// The keys of the commands in `sent` that the client asked not to merge:
/// the only ones a reply may answer more than once.
pub fn no_merge_keys(sent: &[Sent]) -> BTreeSet<CommandKey> {
    sent.iter()
        .filter(|s| s.options & OPTION_NO_MERGE != 0)
        .map(|s| CommandKey {
            id: s.id,
            data: s.data.clone(),
        })
        .collect()
}
