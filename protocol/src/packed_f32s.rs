//! An array of `f32` held as its little-endian bytes: the layout it has on
//! the wire ([`crate::packed`]'s byte strings). A vision sensor's packets
//! are built, sent, received and kept in this form, and become floats only
//! where someone reads them: a client streaming the Hokuyo every step but
//! reading it on a few steps then pays for the copy of the bytes, not for
//! converting 2,740 floats each step.

use std::fmt;

use serde::de::{SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// `f32` values as little-endian bytes (4 per value).
#[derive(Clone, Default)]
pub struct PackedF32s {
    bytes: Vec<u8>,
}

impl PackedF32s {
    /// An empty array with room for `n` values.
    pub fn with_capacity(n: usize) -> PackedF32s {
        PackedF32s {
            bytes: Vec::with_capacity(4 * n),
        }
    }

    /// The array of `bytes`, 4 little-endian bytes per value; `None` when
    /// their number is not a multiple of 4.
    pub fn from_le_bytes(bytes: Vec<u8>) -> Option<PackedF32s> {
        (bytes.len() % 4 == 0).then_some(PackedF32s { bytes })
    }

    /// Append one value.
    #[inline]
    pub fn push(&mut self, v: f32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.bytes.len() / 4
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// The value at `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<f32> {
        let b = self.bytes.get(4 * i..4 * i + 4)?;
        Some(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// The values in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = f32> + '_ {
        self.bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// The values as a vector.
    pub fn to_vec(&self) -> Vec<f32> {
        self.iter().collect()
    }

    /// The little-endian bytes, 4 per value.
    pub fn as_le_bytes(&self) -> &[u8] {
        &self.bytes
    }
}

impl From<&[f32]> for PackedF32s {
    fn from(values: &[f32]) -> PackedF32s {
        let mut out = PackedF32s::with_capacity(values.len());
        for &v in values {
            out.push(v);
        }
        out
    }
}

impl From<Vec<f32>> for PackedF32s {
    fn from(values: Vec<f32>) -> PackedF32s {
        PackedF32s::from(values.as_slice())
    }
}

/// Equal as floats (so `0.0 == -0.0` and NaN equals nothing), as the
/// `Vec<f32>` it stands for.
impl PartialEq for PackedF32s {
    fn eq(&self, other: &PackedF32s) -> bool {
        self.len() == other.len() && self.iter().zip(other.iter()).all(|(a, b)| a == b)
    }
}

impl fmt::Debug for PackedF32s {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Serialize for PackedF32s {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(&self.bytes)
    }
}

impl<'de> Deserialize<'de> for PackedF32s {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<PackedF32s, D::Error> {
        // `bytes`, not `byte_buf`: a borrowing decoder then lends the
        // frame's bytes and they are copied once, not zeroed and read.
        d.deserialize_bytes(PackedVisitor)
    }
}

struct PackedVisitor;

impl PackedVisitor {
    fn checked<E: serde::de::Error>(bytes: Vec<u8>) -> Result<PackedF32s, E> {
        let len = bytes.len();
        PackedF32s::from_le_bytes(bytes).ok_or_else(|| {
            E::custom(format!(
                "packed array of {len} bytes is not a whole number of 4-byte values"
            ))
        })
    }
}

impl<'de> Visitor<'de> for PackedVisitor {
    type Value = PackedF32s;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a packed byte string of f32 values")
    }
    fn visit_bytes<E: serde::de::Error>(self, v: &[u8]) -> Result<PackedF32s, E> {
        Self::checked(v.to_vec())
    }
    fn visit_byte_buf<E: serde::de::Error>(self, v: Vec<u8>) -> Result<PackedF32s, E> {
        Self::checked(v)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PackedF32s, A::Error> {
        let mut out = Vec::new();
        while let Some(b) = seq.next_element::<u8>()? {
            out.push(b);
        }
        Self::checked(out)
    }
}

#[cfg(test)]
mod tests {
    use super::PackedF32s;
    use serde::{Deserialize, Serialize};

    #[test]
    fn values_read_back_bit_for_bit() {
        let values = [0.1f32, -0.0, f32::MAX, f32::MIN_POSITIVE, 5.0, f32::NAN];
        let p = PackedF32s::from(&values[..]);
        assert_eq!(p.len(), values.len());
        let back: Vec<u32> = p.iter().map(f32::to_bits).collect();
        let want: Vec<u32> = values.iter().map(|v| v.to_bits()).collect();
        assert_eq!(back, want);
        assert_eq!(p.get(2), Some(f32::MAX));
        assert_eq!(p.get(6), None);
    }

    #[test]
    fn the_wire_holds_the_same_bytes_as_the_packed_vector_encoding() {
        #[derive(Serialize, Deserialize, Debug, PartialEq)]
        struct Old(#[serde(with = "crate::packed::vec_of_vec")] Vec<Vec<f32>>);
        #[derive(Serialize, Deserialize, Debug, PartialEq)]
        struct New(Vec<PackedF32s>);
        let packets = vec![vec![], vec![1.0, f32::MIN, 3.5], vec![0.25; 1370]];
        let old = crate::encode_frame(&Old(packets.clone())).unwrap();
        let new = crate::encode_frame(&New(packets
            .iter()
            .cloned()
            .map(PackedF32s::from)
            .collect()));
        assert_eq!(old, new.unwrap());
        let (back, used): (New, usize) = crate::try_decode(&old).unwrap().unwrap();
        assert_eq!(used, old.len());
        let floats: Vec<Vec<f32>> = back.0.iter().map(PackedF32s::to_vec).collect();
        assert_eq!(floats, packets);
    }

    #[test]
    fn a_partial_value_is_refused() {
        #[derive(Serialize)]
        struct Raw(#[serde(with = "crate::packed::bytes")] Vec<u8>);
        #[derive(Deserialize, Debug)]
        struct New(#[allow(dead_code)] PackedF32s);
        let bytes = crate::encode_frame(&Raw(vec![0; 7])).unwrap();
        let err = crate::try_decode::<New>(&bytes).unwrap_err();
        assert!(err.to_string().contains("7 bytes"), "{err}");
    }

    #[test]
    fn equality_is_that_of_floats() {
        assert_eq!(PackedF32s::from(vec![0.0]), PackedF32s::from(vec![-0.0]));
        assert_ne!(
            PackedF32s::from(vec![f32::NAN]),
            PackedF32s::from(vec![f32::NAN])
        );
        assert_ne!(
            PackedF32s::from(vec![1.0]),
            PackedF32s::from(vec![1.0, 1.0])
        );
    }
}
