//! The streams of one connection: commands sent in streaming mode, kept
//! and run again on later passes until discontinued or replaced (simExtRemoteApi,
//! simxContainer.cpp `addCommand` and `_removeNonContinuousCommands`;
//! simxCmd.cpp `execute` for the delay).

use std::collections::BTreeMap;

use crate::command::CommandKey;
use crate::limits::Limits;
use crate::request::LegacyRequest;

/// Bytes a stored stream is charged beyond its command and pure data.
const STREAM_OVERHEAD: usize = 64;

/// One stored stream.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Stream {
    /// The command word its replies echo (id plus streaming mode).
    pub word: i32,
    /// Least interval between two runs, ms (0: every pass).
    pub delay_ms: u16,
    /// What it asks.
    pub request: LegacyRequest,
    /// When it last ran, ms on the listener's clock.
    pub last_run_ms: u64,
    /// Bytes charged for it.
    bytes: usize,
}

impl Stream {
    /// A stream of `request`, first run at `now_ms`; `pure_len` is the size
    /// of the request's pure data, charged with its key.
    pub fn new(
        word: i32,
        delay_ms: u16,
        request: LegacyRequest,
        now_ms: u64,
        key: &CommandKey,
        pure_len: usize,
    ) -> Stream {
        Stream {
            word,
            delay_ms,
            request,
            last_run_ms: now_ms,
            bytes: key.data.len() + pure_len + STREAM_OVERHEAD,
        }
    }

    /// True if the stream should run at `now_ms`.
    fn is_due(&self, now_ms: u64) -> bool {
        self.delay_ms == 0 || now_ms.saturating_sub(self.last_run_ms) >= u64::from(self.delay_ms)
    }
}

/// The streams of a connection, in key order (the order they run and
/// reply in, so that a pass is the same whatever order they were made in).
#[derive(Debug, Clone, Default)]
pub(crate) struct Streams {
    by_key: BTreeMap<CommandKey, Stream>,
    bytes: usize,
}

impl Streams {
    /// How many are stored.
    pub fn len(&self) -> usize {
        self.by_key.len()
    }

    /// Drop the stream with `key`, if any.
    pub fn remove(&mut self, key: &CommandKey) {
        if let Some(old) = self.by_key.remove(key) {
            self.bytes -= old.bytes;
        }
    }

    /// Store `stream` under `key`, replacing any stream with that key.
    ///
    /// # Errors
    /// The reason, when the stream would pass the count or byte limit
    /// (then nothing changes).
    pub fn insert(
        &mut self,
        key: CommandKey,
        stream: Stream,
        limits: &Limits,
    ) -> Result<(), String> {
        let replaced = self.by_key.get(&key).map_or(0, |s| s.bytes);
        if replaced == 0 && self.by_key.len() >= limits.max_streams {
            return Err(format!(
                "a connection may hold at most {} streams: discontinue some first",
                limits.max_streams
            ));
        }
        let after = self.bytes - replaced + stream.bytes;
        if after > limits.max_stream_bytes {
            return Err(format!(
                "streams would hold {after} bytes, more than the {} a connection may",
                limits.max_stream_bytes
            ));
        }
        self.bytes = after;
        self.by_key.insert(key, stream);
        Ok(())
    }

    /// The keys of the streams due at `now_ms` (all of them if
    /// `everything`), except those `skip` names, in key order.
    pub fn due(
        &self,
        now_ms: u64,
        everything: bool,
        skip: impl Fn(&CommandKey) -> bool,
    ) -> Vec<CommandKey> {
        self.by_key
            .iter()
            .filter(|(key, stream)| !skip(key) && (everything || stream.is_due(now_ms)))
            .map(|(key, _)| key.clone())
            .collect()
    }

    /// The stream with `key`.
    pub fn get(&self, key: &CommandKey) -> Option<&Stream> {
        self.by_key.get(key)
    }

    /// Record that the stream with `key` ran at `now_ms`.
    pub fn mark_run(&mut self, key: &CommandKey, now_ms: u64) {
        if let Some(s) = self.by_key.get_mut(key) {
            s.last_run_ms = now_ms;
        }
    }
}
