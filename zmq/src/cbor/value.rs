//! A decoded CBOR data item.

/// One CBOR data item. Integers keep CBOR's whole range (−2⁶⁴ … 2⁶⁴−1);
/// floats of every width become `f64`; maps keep their keys' order.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `null` (Python `None`).
    Null,
    /// `undefined` (treated as `null`).
    Undefined,
    /// `true` or `false`.
    Bool(bool),
    /// An integer of major type 0 or 1.
    Int(i128),
    /// A half, single or double precision float.
    Float(f64),
    /// A byte string (Python `bytes`).
    Bytes(Vec<u8>),
    /// A UTF-8 text string (Python `str`).
    Text(String),
    /// An array (Python `list` or `tuple`).
    Array(Vec<Value>),
    /// A map (Python `dict`), pairs in the order sent.
    Map(Vec<(Value, Value)>),
}

impl Value {
    /// A text value.
    pub fn text(s: impl Into<String>) -> Value {
        Value::Text(s.into())
    }

    /// A map from text keys.
    pub fn map<K: Into<String>>(pairs: impl IntoIterator<Item = (K, Value)>) -> Value {
        Value::Map(
            pairs
                .into_iter()
                .map(|(k, v)| (Value::Text(k.into()), v))
                .collect(),
        )
    }

    /// Whether it is `null` or `undefined` (Lua's nil).
    pub fn is_null(&self) -> bool {
        matches!(self, Value::Null | Value::Undefined)
    }

    /// The text, if it is text.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Text(s) => Some(s),
            _ => None,
        }
    }

    /// The value of the first entry whose key is the text `key`, if this is a map.
    pub fn get(&self, key: &str) -> Option<&Value> {
        match self {
            Value::Map(pairs) => pairs
                .iter()
                .find(|(k, _)| k.as_str() == Some(key))
                .map(|(_, v)| v),
            _ => None,
        }
    }

    /// A short name of its type, for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Null | Value::Undefined => "nil",
            Value::Bool(_) => "boolean",
            Value::Int(_) => "integer",
            Value::Float(_) => "float",
            Value::Bytes(_) => "buffer",
            Value::Text(_) => "string",
            Value::Array(_) => "array",
            Value::Map(_) => "map",
        }
    }
}

impl From<bool> for Value {
    fn from(b: bool) -> Value {
        Value::Bool(b)
    }
}

impl From<i32> for Value {
    fn from(i: i32) -> Value {
        Value::Int(i128::from(i))
    }
}

impl From<i64> for Value {
    fn from(i: i64) -> Value {
        Value::Int(i128::from(i))
    }
}

impl From<u64> for Value {
    fn from(i: u64) -> Value {
        Value::Int(i128::from(i))
    }
}

impl From<f64> for Value {
    fn from(x: f64) -> Value {
        Value::Float(x)
    }
}

impl From<&str> for Value {
    fn from(s: &str) -> Value {
        Value::Text(s.to_string())
    }
}

impl From<Vec<Value>> for Value {
    fn from(items: Vec<Value>) -> Value {
        Value::Array(items)
    }
}

/// An array of floats, e.g. a position.
impl From<&[f64]> for Value {
    fn from(xs: &[f64]) -> Value {
        Value::Array(xs.iter().map(|&x| Value::Float(x)).collect())
    }
}
