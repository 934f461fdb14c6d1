//! V-REP operation modes and return codes.

use std::fmt;

/// V-REP's operation modes (`simx_opmode_*`), as a client passes them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpMode {
    /// Send and return at once with the previous reply for this call, if any.
    Oneshot,
    /// Send and wait for the reply (up to the client's time-out). Also called `blocking`.
    OneshotWait,
    /// Ask the server to send the value after every step; returns the latest one received.
    Streaming,
    /// Read the latest received value locally; no traffic.
    Buffer,
    /// Stop a stream.
    Discontinue,
    /// Delete the local value; no traffic.
    Remove,
}

/// A V-REP return code: a set of flag bits, 0 meaning success.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ReturnCode(pub i32);

impl ReturnCode {
    /// `simx_return_ok`.
    pub const OK: ReturnCode = ReturnCode(0);
    /// `simx_return_novalue_flag`: no reply in the inbox yet.
    pub const NOVALUE: ReturnCode = ReturnCode(1);
    /// `simx_return_timeout_flag`.
    pub const TIMEOUT: ReturnCode = ReturnCode(2);
    /// `simx_return_illegal_opmode_flag`.
    pub const ILLEGAL_OPMODE: ReturnCode = ReturnCode(4);
    /// `simx_return_remote_error_flag`: the server refused the call.
    pub const REMOTE_ERROR: ReturnCode = ReturnCode(8);
    /// `simx_return_split_progress_flag`.
    pub const SPLIT_PROGRESS: ReturnCode = ReturnCode(16);
    /// `simx_return_local_error_flag`: the connection failed on this side.
    pub const LOCAL_ERROR: ReturnCode = ReturnCode(32);
    /// `simx_return_initialize_error_flag`: not connected.
    pub const INITIALIZE_ERROR: ReturnCode = ReturnCode(64);

    /// True for 0.
    pub fn is_ok(self) -> bool {
        self.0 == 0
    }

    /// True if every bit of `flag` is set.
    pub fn has(self, flag: ReturnCode) -> bool {
        self.0 & flag.0 == flag.0 && flag.0 != 0
    }

    /// Both sets of flags.
    pub fn with(self, flag: ReturnCode) -> ReturnCode {
        ReturnCode(self.0 | flag.0)
    }
}

impl fmt::Display for ReturnCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}
