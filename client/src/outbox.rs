//! The calls queued for the next request.

use std::collections::HashMap;

use simx_protocol::{CallKey, Command, WireMode};

/// Calls waiting to be sent, at most one per call key and wire mode: a newer
/// call replaces the queued one and goes to the back of the queue, as in
/// V-REP's outbox. Queueing costs O(1) however long the queue, so a batch
/// built while communication is paused stays cheap.
#[derive(Debug, Default)]
pub(crate) struct Outbox {
    /// In sending order; `None` where a newer call replaced an older one.
    slots: Vec<Option<Command>>,
    /// Where each queued call is in `slots`. Only looked up, never iterated.
    index: HashMap<(CallKey, WireMode), usize>,
}

impl Outbox {
    /// Queue `command`, replacing a queued one with the same key and mode.
    pub(crate) fn push(&mut self, command: Command) {
        let slot = self.slots.len();
        if let Some(old) = self.index.insert((command.call.key(), command.mode), slot) {
            self.slots[old] = None;
        }
        self.slots.push(Some(command));
        if self.slots.len() > 2 * self.index.len() + 64 {
            self.compact();
        }
    }

    /// True if no call is queued.
    pub(crate) fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Take every queued call, in order, as batches of at most `max` calls
    /// and at most `max_bytes` by [`Command::encoded_len_bound`] (one empty
    /// batch if nothing is queued; a call larger than `max_bytes` alone
    /// goes in a batch of its own).
    pub(crate) fn take_batches(&mut self, max: usize, max_bytes: usize) -> Vec<Vec<Command>> {
        self.index.clear();
        let mut batches = vec![Vec::new()];
        let mut bytes = 0;
        for command in std::mem::take(&mut self.slots).into_iter().flatten() {
            let size = command.encoded_len_bound();
            let full = batches
                .last()
                .is_some_and(|b| b.len() == max || (!b.is_empty() && bytes + size > max_bytes));
            if full {
                batches.push(Vec::new());
                bytes = 0;
            }
            bytes += size;
            if let Some(batch) = batches.last_mut() {
                batch.push(command);
            }
        }
        batches
    }

    /// Drop the replaced slots.
    fn compact(&mut self) {
        self.slots.retain(Option::is_some);
        for (slot, command) in self.slots.iter().enumerate() {
            if let Some(c) = command {
                self.index.insert((c.call.key(), c.mode), slot);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use simx_protocol::{Call, SignalKind, SignalValue};

    fn set(name: &str, value: i32) -> Command {
        Command {
            call: Call::SetSignal {
                name: name.into(),
                value: SignalValue::Integer(value),
            },
            mode: WireMode::Once,
        }
    }

    #[test]
    fn a_newer_call_replaces_the_queued_one_and_goes_to_the_back() {
        let mut o = Outbox::default();
        o.push(set("a", 1));
        o.push(set("b", 2));
        o.push(set("a", 3));
        let stream_a = Command {
            call: Call::GetSignal {
                kind: SignalKind::Integer,
                name: "a".into(),
            },
            mode: WireMode::Stream,
        };
        o.push(stream_a.clone());
        assert_eq!(o.index.len(), 3);
        assert_eq!(
            o.take_batches(10, usize::MAX),
            vec![vec![set("b", 2), set("a", 3), stream_a]]
        );
        assert!(o.is_empty());
        assert_eq!(o.take_batches(10, usize::MAX), vec![Vec::<Command>::new()]);
    }

    #[test]
    fn batches_keep_the_order_and_the_limit_through_compaction() {
        let mut o = Outbox::default();
        // Many replacements of a few keys force compactions along the way.
        for round in 0..100 {
            for k in 0..7 {
                o.push(set(&format!("s{k}"), round * 10 + k));
            }
        }
        for k in 0..20 {
            o.push(set(&format!("t{k}"), k));
        }
        assert!(o.slots.len() <= 2 * o.index.len() + 64, "compacted");
        let batches = o.take_batches(8, usize::MAX);
        assert_eq!(
            batches.iter().map(Vec::len).collect::<Vec<_>>(),
            [8, 8, 8, 3]
        );
        let all: Vec<Command> = batches.concat();
        let expected: Vec<Command> = (0..7)
            .map(|k| set(&format!("s{k}"), 990 + k))
            .chain((0..20).map(|k| set(&format!("t{k}"), k)))
            .collect();
        assert_eq!(all, expected);
    }

    #[test]
    fn batches_also_close_at_their_size_bound() {
        let value = |name: &str, len: usize| Command {
            call: Call::SetSignal {
                name: name.into(),
                value: SignalValue::String(vec![0; len]),
            },
            mode: WireMode::Once,
        };
        let mut o = Outbox::default();
        for (name, len) in [("a", 600), ("b", 300), ("c", 300), ("d", 2000), ("e", 1)] {
            o.push(value(name, len));
        }
        // Bounds 665, 365, 365, 2065, 66; 1000 bytes a batch: a + b would
        // be 1030, b + c fit, d is too large for any batch and goes alone.
        let sizes: Vec<Vec<usize>> = o
            .take_batches(100, 1000)
            .iter()
            .map(|b| b.iter().map(Command::encoded_len_bound).collect())
            .collect();
        assert_eq!(sizes, [vec![665], vec![365, 365], vec![2065], vec![66]]);
    }
}
