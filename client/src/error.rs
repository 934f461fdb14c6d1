//! The one error type of the client crate.

/// What can go wrong on the client side.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ClientError {
    /// No server answered at the address within the time-out.
    #[error("cannot connect to {addr}: {reason}")]
    Connect {
        /// The address.
        addr: String,
        /// What happened.
        reason: String,
    },
    /// The server refused the handshake.
    #[error("the server refused the connection: {0}")]
    Refused(String),
    /// A framing failure or an unexpected frame.
    #[error("protocol error: {0}")]
    Protocol(String),
    /// The connection was lost or closed by the server.
    #[error("connection lost: {0}")]
    Disconnected(String),
    /// `vrchk` found a failed return code.
    #[error("remote API function {call} failed with return code {code}: {explanation}")]
    Vrchk {
        /// Which call.
        call: String,
        /// The return code.
        code: i32,
        /// vrchk's explanation.
        explanation: String,
    },
}

/// Result with the client's error type.
pub type Result<T, E = ClientError> = std::result::Result<T, E>;
