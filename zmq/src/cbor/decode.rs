//! Reading one CBOR data item with bounded memory and recursion.

use minicbor::data::Type;
use minicbor::Decoder;

use super::value::Value;
use crate::error::{Error, Result};

/// Bounds on what one decoded item may cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CborLimits {
    /// Deepest nesting of arrays and maps (a request's arguments nest 3 deep).
    pub max_depth: usize,
    /// Most data items in all (each costs about 48 bytes once decoded).
    pub max_items: usize,
}

impl Default for CborLimits {
    /// 32 levels, 65,536 items (about 3 MiB decoded).
    fn default() -> Self {
        CborLimits {
            max_depth: 32,
            max_items: 1 << 16,
        }
    }
}

/// Decode exactly one data item filling `bytes`.
///
/// Byte and text strings are copied only once their whole length is known
/// to be present; an array or map is allocated only after its announced
/// length has been checked against the bytes left (every item takes at
/// least one byte), and never for more than 1,024 entries up front.
/// Tags and simple values other than false/true/null/undefined are refused.
pub fn decode(bytes: &[u8], limits: &CborLimits) -> Result<Value> {
    let mut reader = Reader {
        d: Decoder::new(bytes),
        items: 0,
        limits: *limits,
    };
    let value = reader.item(0)?;
    if reader.d.position() != bytes.len() {
        return Err(Error::Cbor(format!(
            "{} bytes after the data item",
            bytes.len() - reader.d.position()
        )));
    }
    Ok(value)
}

struct Reader<'b> {
    d: Decoder<'b>,
    items: usize,
    limits: CborLimits,
}

/// Entries reserved up front for an array or map, whatever its announced length.
const MAX_PREALLOC: usize = 1024;

fn cbor_err(e: minicbor::decode::Error) -> Error {
    Error::Cbor(e.to_string())
}

impl Reader<'_> {
    fn remaining(&self) -> usize {
        self.d.input().len() - self.d.position()
    }

    fn item(&mut self, depth: usize) -> Result<Value> {
        self.items += 1;
        if self.items > self.limits.max_items {
            return Err(Error::TooManyItems {
                max: self.limits.max_items,
            });
        }
        if let Some(x) = self.f64_here() {
            return Ok(Value::Float(x));
        }
        let ty = self.d.datatype().map_err(cbor_err)?;
        let d = &mut self.d;
        Ok(match ty {
            Type::Bool => Value::Bool(d.bool().map_err(cbor_err)?),
            Type::Null => {
                d.null().map_err(cbor_err)?;
                Value::Null
            }
            Type::Undefined => {
                d.undefined().map_err(cbor_err)?;
                Value::Undefined
            }
            Type::U8
            | Type::U16
            | Type::U32
            | Type::U64
            | Type::I8
            | Type::I16
            | Type::I32
            | Type::I64
            | Type::Int => Value::Int(i128::from(d.int().map_err(cbor_err)?)),
            Type::F16 | Type::F32 | Type::F64 => Value::Float(d.f64().map_err(cbor_err)?),
            Type::Bytes => Value::Bytes(d.bytes().map_err(cbor_err)?.to_vec()),
            Type::BytesIndef => Value::Bytes(self.byte_chunks()?),
            Type::String => Value::Text(d.str().map_err(cbor_err)?.to_owned()),
            Type::StringIndef => Value::Text(self.text_chunks()?),
            Type::Array | Type::ArrayIndef => self.array(depth)?,
            Type::Map | Type::MapIndef => self.map(depth)?,
            Type::Tag => return Err(Error::Cbor("CBOR tags are not accepted".into())),
            Type::Break => return Err(Error::Cbor("a break outside an indefinite item".into())),
            other => return Err(Error::Cbor(format!("unsupported CBOR item ({other})"))),
        })
    }

    /// A 64-bit float at the position, consumed: the fast path for what
    /// most of a large reply is (a fastHokuyo packet is 1,370 of them).
    fn f64_here(&mut self) -> Option<f64> {
        let at = self.d.position();
        let bytes = self.d.input().get(at..at + 9)?;
        let (&head, float) = bytes.split_first()?;
        let float = <[u8; 8]>::try_from(float).ok().filter(|_| head == 0xfb)?;
        self.d.set_position(at + 9);
        Some(f64::from_be_bytes(float))
    }

    fn byte_chunks(&mut self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        for chunk in self.d.bytes_iter().map_err(cbor_err)? {
            out.extend_from_slice(chunk.map_err(cbor_err)?);
        }
        Ok(out)
    }

    fn text_chunks(&mut self) -> Result<String> {
        let mut out = String::new();
        for chunk in self.d.str_iter().map_err(cbor_err)? {
            out.push_str(chunk.map_err(cbor_err)?);
        }
        Ok(out)
    }

    /// Enter a container one level below `depth`.
    fn enter(&self, depth: usize) -> Result<usize> {
        if depth >= self.limits.max_depth {
            return Err(Error::TooDeep {
                max: self.limits.max_depth,
            });
        }
        Ok(depth + 1)
    }

    /// An announced length, checked against the bytes left (`per_entry`
    /// items of at least one byte each).
    fn checked_len(&self, announced: u64, per_entry: u64) -> Result<usize> {
        match announced.checked_mul(per_entry) {
            Some(min_bytes) if min_bytes <= self.remaining() as u64 => Ok(announced as usize),
            _ => Err(Error::Cbor(format!(
                "a container announces {announced} entries but only {} bytes follow",
                self.remaining()
            ))),
        }
    }

    /// Whether an indefinite container ends here; the break is consumed.
    fn at_break(&mut self) -> Result<bool> {
        if self.d.datatype().map_err(cbor_err)? == Type::Break {
            self.d.set_position(self.d.position() + 1);
            return Ok(true);
        }
        Ok(false)
    }

    fn array(&mut self, depth: usize) -> Result<Value> {
        let inner = self.enter(depth)?;
        let mut items = Vec::new();
        match self.d.array().map_err(cbor_err)? {
            Some(n) => {
                let n = self.checked_len(n, 1)?;
                items.reserve(n.min(MAX_PREALLOC));
                for _ in 0..n {
                    items.push(self.item(inner)?);
                }
            }
            None => {
                while !self.at_break()? {
                    items.push(self.item(inner)?);
                }
            }
        }
        Ok(Value::Array(items))
    }

    fn map(&mut self, depth: usize) -> Result<Value> {
        let inner = self.enter(depth)?;
        let mut pairs = Vec::new();
        match self.d.map().map_err(cbor_err)? {
            Some(n) => {
                let n = self.checked_len(n, 2)?;
                pairs.reserve(n.min(MAX_PREALLOC));
                for _ in 0..n {
                    let k = self.item(inner)?;
                    pairs.push((k, self.item(inner)?));
                }
            }
            None => {
                while !self.at_break()? {
                    let k = self.item(inner)?;
                    pairs.push((k, self.item(inner)?));
                }
            }
        }
        Ok(Value::Map(pairs))
    }
}

#[cfg(test)]
#[path = "tests.rs"]
mod tests;
