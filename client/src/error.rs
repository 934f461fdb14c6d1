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
    #[error("remote API function {call} failed with return code {code}: {explanation}{}", reason_suffix(.reason))]
    Vrchk {
        /// Which call: the one the program made (a TRS helper names itself).
        call: String,
        /// The return code.
        code: i32,
        /// vrchk's explanation of the code.
        explanation: String,
        /// Why, when known: the server's reason for a remote error (code
        /// 8), the client's for a local one (see [`crate::failure`]).
        reason: Option<String>,
    },
}

fn reason_suffix(reason: &Option<String>) -> String {
    reason
        .as_ref()
        .map(|r| format!(": {r}"))
        .unwrap_or_default()
}

/// Result with the client's error type.
pub type Result<T, E = ClientError> = std::result::Result<T, E>;
