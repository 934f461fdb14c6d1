//! The one error type of the crate.

/// Everything that can go wrong in the wire, CBOR and session layers.
///
/// ZMTP errors end the connection (the peer broke the transport); CBOR and
/// request errors become `{"err": …}` replies and the client goes on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The peer's greeting is not a ZMTP 3.x greeting.
    #[error("bad ZMTP greeting: {0}")]
    Greeting(&'static str),
    /// The peer asked for a security mechanism other than NULL.
    #[error("security mechanism {0:?} is not supported: simx speaks NULL only")]
    Mechanism(String),
    /// The peer's socket type cannot talk to ours.
    #[error("a {ours} socket does not serve {peer:?} peers")]
    IncompatiblePeer {
        /// Our socket type.
        ours: &'static str,
        /// What the peer announced.
        peer: String,
    },
    /// A frame, command or handshake step that ZMTP does not allow.
    #[error("ZMTP protocol violation: {0}")]
    Protocol(String),
    /// The peer announced a frame larger than the limit; nothing was allocated for it.
    #[error("frame of {len} bytes exceeds the limit of {max} bytes")]
    FrameTooLarge {
        /// Announced size.
        len: u64,
        /// The limit.
        max: usize,
    },
    /// A message would grow past the size limit.
    #[error("message larger than {max} bytes")]
    MessageTooLarge {
        /// The limit.
        max: usize,
    },
    /// A message has more frames than the limit.
    #[error("message of more than {max} frames")]
    TooManyFrames {
        /// The limit.
        max: usize,
    },
    /// The peer sent an ERROR command and will close the connection.
    #[error("the peer reported an error: {0}")]
    PeerError(String),
    /// A CBOR item could not be decoded.
    #[error("malformed CBOR: {0}")]
    Cbor(String),
    /// CBOR nesting deeper than the limit.
    #[error("CBOR nested deeper than {max} levels")]
    TooDeep {
        /// The limit.
        max: usize,
    },
    /// More CBOR items in one message than the limit.
    #[error("more than {max} CBOR items in one message")]
    TooManyItems {
        /// The limit.
        max: usize,
    },
    /// A well-formed CBOR item that is not a remote API request.
    #[error("bad request: {0}")]
    Request(String),
    /// The object tree handed to the hub is inconsistent.
    #[error("bad object tree: {0}")]
    Tree(String),
    /// The peer took too long.
    #[error("timed out {0}")]
    Timeout(&'static str),
    /// The stream ended in the middle of a greeting, command or message.
    #[error("connection closed in the middle of a {0}")]
    Truncated(&'static str),
    /// The server answered a call with `{"err": …}` (a client's view, see [`crate::client`]).
    #[error("the server answered: {0}")]
    Remote(String),
    /// An I/O failure.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
