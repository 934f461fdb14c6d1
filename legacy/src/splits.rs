//! Client → server split transfers (`simx_opmode_oneshot_split`): a
//! command whose pure data comes in chunks, one per message, reassembled
//! by key and full size (simExtRemoteApi, simxContainer.cpp
//! `addPartialCommand`). Chunks must come in order, as the client sends
//! them; memory grows only as chunks arrive, and the announced total of
//! all transfers in progress is capped.

use std::collections::BTreeMap;

use crate::command::{CommandKey, CommandRef};
use crate::limits::Limits;

/// A transfer in progress.
#[derive(Debug, Clone)]
struct Partial {
    full_mem_size: i32,
    total: usize,
    pure: Vec<u8>,
}

/// A transfer that has just completed: its last chunk's header fields and
/// the whole pure data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Assembled {
    /// The command word (id plus mode).
    pub word: i32,
    /// The split size (`delay_or_split`).
    pub delay_or_split: u16,
    /// The options of the last chunk.
    pub options: u8,
    /// The whole pure data.
    pub pure: Vec<u8>,
}

/// What a chunk did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Fed {
    /// More chunks are due.
    Incomplete,
    /// The transfer is complete.
    Complete(Assembled),
    /// The chunk was refused (the transfer, if any, is dropped): why.
    Refused(String),
}

/// The split transfers of one connection.
#[derive(Debug, Clone, Default)]
pub(crate) struct Splits {
    pending: BTreeMap<CommandKey, Partial>,
    /// The announced totals of the transfers in `pending`, bytes.
    announced: usize,
}

impl Splits {
    /// Take one chunk.
    pub fn feed(&mut self, chunk: &CommandRef<'_>, limits: &Limits) -> Fed {
        let key = chunk.key();
        let offset = chunk.header.pdata_offset1 as usize; // checked >= 0 by the decoder
        let same_transfer = self
            .pending
            .get(&key)
            .is_some_and(|p| p.full_mem_size == chunk.header.full_mem_size);
        if !same_transfer {
            // A different full size means a new transfer (the reference drops the old one).
            self.drop_transfer(&key);
            if let Err(why) = self.start(&key, chunk, offset, limits) {
                return Fed::Refused(why);
            }
        }
        self.append(key, chunk, offset)
    }

    fn start(
        &mut self,
        key: &CommandKey,
        chunk: &CommandRef<'_>,
        offset: usize,
        limits: &Limits,
    ) -> Result<(), String> {
        let total = chunk.full_pure_len();
        if offset != 0 {
            return Err(format!(
                "chunk at {offset} of a transfer that has not begun"
            ));
        }
        if self.pending.len() >= limits.max_pending_splits {
            return Err(format!(
                "at most {} split transfers may be in progress",
                limits.max_pending_splits
            ));
        }
        if self.announced + total > limits.max_split_bytes {
            return Err(format!(
                "a {total}-byte transfer would pass the {} bytes of split data a connection may have in progress",
                limits.max_split_bytes
            ));
        }
        self.announced += total;
        let partial = Partial {
            full_mem_size: chunk.header.full_mem_size,
            total,
            pure: Vec::new(),
        };
        self.pending.insert(key.clone(), partial);
        Ok(())
    }

    fn append(&mut self, key: CommandKey, chunk: &CommandRef<'_>, offset: usize) -> Fed {
        let Some(partial) = self.pending.get_mut(&key) else {
            return Fed::Refused("no transfer in progress".into());
        };
        if offset != partial.pure.len() {
            let why = format!(
                "chunk at {offset} where {} was due: chunks must come in order",
                partial.pure.len()
            );
            self.drop_transfer(&key);
            return Fed::Refused(why);
        }
        partial.pure.extend_from_slice(chunk.pure);
        if partial.pure.len() < partial.total {
            return Fed::Incomplete;
        }
        let pure = std::mem::take(&mut partial.pure);
        self.drop_transfer(&key);
        Fed::Complete(Assembled {
            word: chunk.header.word,
            delay_or_split: chunk.header.delay_or_split,
            options: chunk.header.status,
            pure,
        })
    }

    fn drop_transfer(&mut self, key: &CommandKey) {
        if let Some(p) = self.pending.remove(key) {
            self.announced -= p.total;
        }
    }

    /// Transfers in progress.
    pub fn len(&self) -> usize {
        self.pending.len()
    }
}
