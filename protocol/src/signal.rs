//! V-REP's signals: named values of three kinds, each kind its own
//! namespace (an integer and a string signal may share a name).

use serde::{Deserialize, Serialize};

/// The kind of a signal, which is also its namespace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum SignalKind {
    /// `simx…IntegerSignal`: a 32-bit integer.
    Integer,
    /// `simx…FloatSignal`: a float (a double here, a single in V-REP).
    Float,
    /// `simx…StringSignal`: raw bytes.
    String,
}

impl SignalKind {
    /// The kind as the error messages name it: "integer", "float" or "string".
    pub fn name(self) -> &'static str {
        match self {
            SignalKind::Integer => "integer",
            SignalKind::Float => "float",
            SignalKind::String => "string",
        }
    }
}

/// The value of a signal, of one of the three kinds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SignalValue {
    /// An integer signal's value.
    Integer(i32),
    /// A float signal's value.
    Float(f64),
    /// A string signal's value (raw bytes).
    String(#[serde(with = "crate::packed::bytes")] Vec<u8>),
}

impl SignalValue {
    /// The kind, hence the namespace, of this value.
    pub fn kind(&self) -> SignalKind {
        match self {
            SignalValue::Integer(_) => SignalKind::Integer,
            SignalValue::Float(_) => SignalKind::Float,
            SignalValue::String(_) => SignalKind::String,
        }
    }

    /// Bytes of a string value; 0 for a number.
    pub fn byte_len(&self) -> usize {
        match self {
            SignalValue::String(bytes) => bytes.len(),
            SignalValue::Integer(_) | SignalValue::Float(_) => 0,
        }
    }
}
