//! CBOR (RFC 8949) as the remote API uses it: one data item per request
//! and reply, definite or indefinite lengths, no tags.
//!
//! [`decode`] is bounded: lengths are checked against the bytes actually
//! there before anything is allocated, nesting and the item count are
//! capped ([`CborLimits`]). [`encode`] writes the shortest integer forms,
//! floats as 64-bit, definite lengths: what CoppeliaSim's clients expect.

mod decode;
mod encode;
mod value;

pub use decode::{decode, CborLimits};
pub use encode::{encode, Writer};
pub use value::Value;
