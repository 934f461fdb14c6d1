//! Signals: get, set and clear, for the three kinds alike, within the
//! server's limits on how many signals and how many bytes it holds.

use simx_protocol::{SignalKind, SignalValue, Value};
use simx_view::map_signal_robot;

use crate::error::{Error, Result};
use crate::record::WorldCommand;
use crate::sim::viewing::no_map_signal;
use crate::sim::Sim;

/// Most signals (of all three kinds together) the server holds.
pub const MAX_SIGNALS: usize = 65_536;
/// Most bytes of signal names and string values the server holds, 64 MiB.
pub const MAX_SIGNAL_BYTES: usize = 64 << 20;

impl Sim {
    /// `simxGet…Signal`.
    pub(super) fn get_signal(&self, kind: SignalKind, name: &str) -> Result<Value> {
        if kind == SignalKind::String && map_signal_robot(name).is_some() {
            return Err(no_map_signal(name));
        }
        let s = &self.world.signals;
        let value = match kind {
            SignalKind::Integer => s.ints().get(name).map(|v| Value::Int(*v)),
            SignalKind::Float => s.floats().get(name).map(|v| Value::Float(*v)),
            SignalKind::String => s.strings().get(name).map(|v| Value::Bytes(v.clone())),
        };
        value.ok_or_else(|| Error::NoSignal {
            kind: kind.name(),
            name: name.to_string(),
        })
    }

    /// `simxSet…Signal`: a finite value, within the server's room for signals.
    pub(super) fn set_signal(
        &mut self,
        client: u32,
        name: &str,
        value: &SignalValue,
    ) -> Result<Value> {
        if let SignalValue::Float(v) = value {
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    what: "float signal",
                    value: *v,
                });
            }
        }
        if let (SignalValue::String(bytes), Some(robot)) = (value, map_signal_robot(name)) {
            return self.set_map_signal(robot, bytes);
        }
        self.check_signal_room(name, value)?;
        let command = WorldCommand::SetSignal {
            name: name.to_string(),
            value: value.clone(),
        };
        self.apply(client, command)
    }

    /// `simxClear…Signal` (an empty name: every signal of the kind).
    pub(super) fn clear_signal(
        &mut self,
        client: u32,
        kind: SignalKind,
        name: &str,
    ) -> Result<Value> {
        if let (SignalKind::String, Some(robot)) = (kind, map_signal_robot(name)) {
            return self.clear_map_signal(robot);
        }
        let command = WorldCommand::ClearSignal {
            kind,
            name: name.to_string(),
        };
        self.apply(client, command)
    }

    /// Refuse a set that would pass [`MAX_SIGNALS`] signals or
    /// [`MAX_SIGNAL_BYTES`] of names and string values in all.
    fn check_signal_room(&self, name: &str, value: &SignalValue) -> Result<()> {
        let s = &self.world.signals;
        // The size of the value it replaces; `None` for a new signal.
        let old_len = match value.kind() {
            SignalKind::Integer => s.ints().contains_key(name).then_some(0),
            SignalKind::Float => s.floats().contains_key(name).then_some(0),
            SignalKind::String => s.strings().get(name).map(Vec::len),
        };
        if old_len.is_none() && s.len() >= MAX_SIGNALS {
            return Err(Error::Limit(format!(
                "the server holds at most {MAX_SIGNALS} signals: clear some first"
            )));
        }
        let after = match old_len {
            Some(old) => s.bytes() - old + value.byte_len(),
            None => s.bytes() + name.len() + value.byte_len(),
        };
        if after > MAX_SIGNAL_BYTES {
            return Err(Error::Limit(format!(
                "signals would take {after} bytes, more than the server's {MAX_SIGNAL_BYTES}: clear some first"
            )));
        }
        Ok(())
    }
}
