//! Writing CBOR: shortest integer heads, floats as 64-bit, definite
//! lengths (RFC 8949 §3). Written by hand because it cannot fail: every
//! [`Value`] has an encoding and the output is a `Vec`.

use super::value::Value;

const UNSIGNED: u8 = 0;
const NEGATIVE: u8 = 1 << 5;
const BYTES: u8 = 2 << 5;
const TEXT: u8 = 3 << 5;
const ARRAY: u8 = 4 << 5;
const MAP: u8 = 5 << 5;

/// Encode one data item.
pub fn encode(value: &Value) -> Vec<u8> {
    let mut out = Vec::new();
    write(&mut out, value);
    out
}

/// An encoder that writes items straight into a buffer, for items too
/// large to build as a [`Value`] first (a fastHokuyo packet is 1,370
/// floats): the caller writes each container's head, then its items.
/// What it writes is what [`encode`] writes for the same item.
#[derive(Debug, Default)]
pub struct Writer {
    out: Vec<u8>,
}

impl Writer {
    /// A writer with room for `bytes` bytes.
    pub fn with_capacity(bytes: usize) -> Writer {
        Writer {
            out: Vec::with_capacity(bytes),
        }
    }

    /// The head of a map of `pairs` key-value pairs, which follow.
    pub fn map(&mut self, pairs: usize) -> &mut Writer {
        head(&mut self.out, MAP, pairs as u64);
        self
    }

    /// The head of an array of `items` items, which follow.
    pub fn array(&mut self, items: usize) -> &mut Writer {
        head(&mut self.out, ARRAY, items as u64);
        self
    }

    /// One whole item.
    pub fn value(&mut self, value: &Value) -> &mut Writer {
        write(&mut self.out, value);
        self
    }

    /// An array of floats, each as a 64-bit float.
    pub fn floats(&mut self, xs: impl ExactSizeIterator<Item = f64>) -> &mut Writer {
        head(&mut self.out, ARRAY, xs.len() as u64);
        let start = self.out.len();
        self.out.resize(start + 9 * xs.len(), 0xfb);
        for (slot, x) in self.out[start..].chunks_exact_mut(9).zip(xs) {
            slot[1..].copy_from_slice(&x.to_be_bytes());
        }
        self
    }

    /// The bytes written.
    pub fn into_bytes(self) -> Vec<u8> {
        self.out
    }
}

fn write(out: &mut Vec<u8>, value: &Value) {
    match value {
        Value::Null => out.push(0xf6),
        Value::Undefined => out.push(0xf7),
        Value::Bool(false) => out.push(0xf4),
        Value::Bool(true) => out.push(0xf5),
        Value::Int(i) => write_int(out, *i),
        Value::Float(x) => {
            out.push(0xfb);
            out.extend_from_slice(&x.to_be_bytes());
        }
        Value::Bytes(b) => {
            head(out, BYTES, b.len() as u64);
            out.extend_from_slice(b);
        }
        Value::Text(s) => {
            head(out, TEXT, s.len() as u64);
            out.extend_from_slice(s.as_bytes());
        }
        Value::Array(items) => {
            head(out, ARRAY, items.len() as u64);
            items.iter().for_each(|v| write(out, v));
        }
        Value::Map(pairs) => {
            head(out, MAP, pairs.len() as u64);
            for (k, v) in pairs {
                write(out, k);
                write(out, v);
            }
        }
    }
}

/// An integer; outside CBOR's range (which no decoded value is) it
/// saturates rather than wraps.
fn write_int(out: &mut Vec<u8>, i: i128) {
    if i >= 0 {
        head(out, UNSIGNED, u64::try_from(i).unwrap_or(u64::MAX));
    } else {
        head(out, NEGATIVE, u64::try_from(-1 - i).unwrap_or(u64::MAX));
    }
}

/// The initial byte and argument in their shortest form.
fn head(out: &mut Vec<u8>, major: u8, arg: u64) {
    match arg {
        0..=23 => out.push(major | arg as u8),
        24..=0xff => out.extend_from_slice(&[major | 24, arg as u8]),
        0x100..=0xffff => {
            out.push(major | 25);
            out.extend_from_slice(&(arg as u16).to_be_bytes());
        }
        0x1_0000..=0xffff_ffff => {
            out.push(major | 26);
            out.extend_from_slice(&(arg as u32).to_be_bytes());
        }
        _ => {
            out.push(major | 27);
            out.extend_from_slice(&arg.to_be_bytes());
        }
    }
}
