//! What one legacy connection may hold and send.

use crate::packet::{DEFAULT_PACKET_SIZE, MAX_PACKET_PAYLOAD};

/// The limits a [`crate::Session`] enforces on its connection. Together
/// they bound the connection's memory: one partial message
/// (`max_message_len`), pending split transfers (`max_split_bytes`),
/// stored streams (`max_stream_bytes`), and the reply being built, whose
/// values the simx server's own reply budget bounds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limits {
    /// Longest message, bytes (its packets' payloads together). A longer
    /// one ends the connection before it is read. Default 16 MiB, the
    /// native frame limit.
    pub max_message_len: usize,
    /// Largest packet payload accepted, bytes (at most 32,767; the client
    /// sends 1,294). Default 32,767.
    pub max_packet_payload: usize,
    /// Most command blocks in one message; more end the connection.
    /// Default 4,096 (a real client sends at most a few hundred).
    pub max_commands_per_message: usize,
    /// Most simx calls one pass hands the listener (its request). Commands
    /// past it are answered with status bit 0, streams past it wait for
    /// the next pass. Default: the server's per-request cap.
    pub max_calls_per_pass: usize,
    /// Most streams stored at once; a stream request past it is answered
    /// with status bit 0. Default 1,024, as the native server's.
    pub max_streams: usize,
    /// Most bytes of command data and pure data that stored streams hold
    /// together. Default 1 MiB.
    pub max_stream_bytes: usize,
    /// Most split transfers in progress at once. Default 64.
    pub max_pending_splits: usize,
    /// Most bytes the split transfers in progress announce together (so
    /// also the largest single transfer). Default 16 MiB.
    pub max_split_bytes: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_message_len: 16 << 20,
            max_packet_payload: MAX_PACKET_PAYLOAD,
            max_commands_per_message: 4096,
            max_calls_per_pass: simx_protocol::MAX_COMMANDS_PER_REQUEST,
            max_streams: 1024,
            max_stream_bytes: 1 << 20,
            max_pending_splits: 64,
            max_split_bytes: 16 << 20,
        }
    }
}

/// Everything a [`crate::Session`] is configured with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionConfig {
    /// Limits.
    pub limits: Limits,
    /// Size of the reply packets, header included (the reference's
    /// `maxPacketSize`: default 1,300, clamped to 200..=30,000 there).
    pub packet_size: usize,
    /// The answer to `simxGetIntegerParameter(1)`, the call behind
    /// `simxGetPingTime`.
    pub program_version: i32,
    /// The scene id written in reply headers.
    pub scene_id: u16,
}

impl Default for SessionConfig {
    fn default() -> SessionConfig {
        SessionConfig {
            limits: Limits::default(),
            packet_size: DEFAULT_PACKET_SIZE,
            program_version: crate::native::DEFAULT_PROGRAM_VERSION,
            scene_id: 0,
        }
    }
}
