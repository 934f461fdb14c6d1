//! ZMTP 3.x, the ZeroMQ wire protocol, as far as a REP server needs it:
//! the greeting, the NULL security handshake, message frames, the REQ
//! envelope and PING/PONG heartbeats (rfc.zeromq.org 23/ZMTP and 37/ZMTP).
//!
//! Everything here is pure: [`Codec`] turns bytes into [`Event`]s and
//! messages into bytes, and [`crate::transport`] drives it over a socket.

pub mod codec;
pub mod command;
pub mod envelope;
pub mod frame;
pub mod greeting;

#[cfg(test)]
mod tests;

pub use codec::{Codec, Event, PeerInfo, Role, ZmtpLimits};
pub use envelope::{split_request, Envelope};
