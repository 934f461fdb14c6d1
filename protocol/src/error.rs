//! The one error type of the protocol crate.

/// A framing or encoding failure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProtocolError {
    /// The peer announced a frame larger than [`crate::MAX_FRAME_LEN`]; nothing was allocated.
    #[error("frame of {len} bytes exceeds the limit of {max} bytes")]
    FrameTooLarge {
        /// Announced length.
        len: u32,
        /// The limit.
        max: u32,
    },
    /// The frame body is not a valid message.
    #[error("malformed frame: {0}")]
    Malformed(String),
    /// The stream ended in the middle of a frame.
    #[error("connection closed in the middle of a frame")]
    Truncated,
    /// A message could not be encoded.
    #[error("cannot encode message: {0}")]
    Encode(String),
    /// An I/O failure.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}
