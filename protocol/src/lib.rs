//! The simx wire protocol.
//!
//! A connection starts with [`ClientFrame::Hello`] (protocol name and
//! version); the server answers [`ServerFrame::Welcome`] or
//! [`ServerFrame::Refused`]. Then every [`ClientFrame::Request`] gets exactly
//! one [`ServerFrame::Reply`] with the same `seq`. Frames are a `u32`
//! little-endian length and a bincode body ([`codec`]).
//!
//! The calls mirror the V-REP legacy remote API (`simxGetObjectPosition`,
//! `simxReadVisionSensor`, …); operation modes and return codes live on the
//! client side, as in V-REP, with [`WireMode`] telling the server whether to
//! answer once, stream or stop a stream. This crate depends on no other simx crate.

pub mod codec;
pub mod error;
pub mod message;
pub mod packed;
pub mod packed_f32s;
pub mod signal;
pub mod types;

pub use codec::{
    decode_body, encode_frame, encode_frame_into, frame_len, read_frame, shrink_after_burst,
    try_decode, write_frame, BUFFER_KEEP, MAX_FRAME_LEN,
};
pub use error::ProtocolError;
pub use message::*;
pub use packed_f32s::PackedF32s;
pub use signal::{SignalKind, SignalValue};
pub use types::{OpMode, ReturnCode};
