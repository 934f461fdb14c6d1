//! The crate's one error type.
//!
//! Every variant ends the connection: the bytes can no longer be trusted to
//! be in step with the client (framing), or the listener broke its side of
//! the contract (results). A bad *request* inside well-framed bytes (an
//! unknown command, a short value, a name that is not UTF-8) is not an
//! error here: it is answered with status bit 0 set, and the client sees
//! `simx_return_remote_error_flag` (8).

use thiserror::Error;

/// Why a legacy connection cannot go on.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum LegacyError {
    /// A packet header's first u16 is not 1 (a big-endian client, or not
    /// this protocol at all).
    #[error("packet marker is {found:#06x}, not 1 (only little-endian clients are served)")]
    BadMarker {
        /// The u16 found.
        found: u16,
    },
    /// A packet's payload length is 0, negative as an i16, or past the limit.
    #[error("packet payload length {len} is outside 1..={max}")]
    BadPacketLength {
        /// The length field, read as the client's signed 16-bit value.
        len: i32,
        /// Largest accepted payload, bytes.
        max: usize,
    },
    /// A packet's "packets left" counter is negative or out of sequence.
    #[error("packet counter {found} where {expected} was due")]
    BadPacketCounter {
        /// The counter found (signed 16-bit).
        found: i32,
        /// The counter the sequence called for (−1: any non-negative value).
        expected: i32,
    },
    /// A message would be longer than the per-connection limit.
    #[error("message of at least {len} bytes is longer than the limit of {max}")]
    MessageTooLong {
        /// Bytes announced or received so far.
        len: usize,
        /// The limit, bytes.
        max: usize,
    },
    /// A message shorter than its 18-byte header.
    #[error("message of {len} bytes is shorter than the 18-byte header")]
    MessageTooShort {
        /// Its length.
        len: usize,
    },
    /// A command block that runs past the end of its message, or whose
    /// header gives a size smaller than the header itself.
    #[error("command at byte {offset}: {why}")]
    BadCommand {
        /// Offset of the command block in the message.
        offset: usize,
        /// What is wrong.
        why: String,
    },
    /// A string in a command's command data has no terminating NUL within
    /// the command block.
    #[error("command {id:#06x} at byte {offset}: command-data string has no terminating NUL")]
    UnterminatedString {
        /// The command id.
        id: u16,
        /// Offset of the command block in the message.
        offset: usize,
    },
    /// More commands in one message than the limit allows.
    #[error("message holds more than {max} commands")]
    TooManyCommands {
        /// The limit.
        max: usize,
    },
    /// The listener handed back a number of results other than the
    /// number of calls it was given.
    #[error("{got} results for {expected} calls")]
    ResultCount {
        /// Calls in the request.
        expected: usize,
        /// Results in the reply.
        got: usize,
    },
    /// A reply too large for the packet counter at any packet size.
    #[error("reply of {len} bytes does not fit 32,768 packets")]
    ReplyTooLong {
        /// Its length, bytes.
        len: usize,
    },
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, LegacyError>;
