//! V-REP's legacy remote API (`simx*`, port 19997), server side: the wire
//! codec and a per-connection session, both pure (no I/O, no clock, no
//! async), for a listener that lets unmodified legacy clients (MATLAB
//! `remApi`, Python `sim.py` / `vrep.py`, the C library, DQ Robotics'
//! `DQ_VrepInterface`) drive the simx server.
//!
//! # Layers
//!
//! - [`packet`]: packets (6-byte header, at most 1,300 bytes from the
//!   client) to whole messages and back ([`PacketReader`], [`encode_packets`]).
//! - [`header`], [`command`], [`opmode`]: the 18-byte message header, the
//!   26-byte command headers, command data (implied by the command id),
//!   pure data, split chunks ([`decode_message`], [`Block`], [`encode_chunk`]).
//! - [`request`]: a command as a typed world request ([`LegacyRequest`]),
//!   covering what the TRS youBot toolbox, the 2018 thesis's MATLAB code
//!   and DQ Robotics send.
//! - `native` (private): those requests onto [`simx_protocol::Call`]s,
//!   and the calls' results back into the pure data each `simx*` function
//!   decodes. Requests the server has no call for are refused.
//! - [`Session`]: one connection's state (streams, split transfers,
//!   stepping mode) and the reference server's rules applied to it.
//! - [`client`]: the client's side (message ids and packets out, replies
//!   decoded in), for tests and benches that play a legacy client.
//!
//! The session produces the simx server's own [`simx_protocol::Request`]
//! rather than a request type of its own: the listener then forwards it to
//! the simulation task exactly as a native connection does, and nothing
//! between the two needs translating. Legacy semantics the native calls do
//! not have (stream keys, delays, replacement of a stream by a oneshot,
//! discontinue, split transfers, get-and-clear, quaternions, parameters 1
//! and 45) live in the session.
//!
//! # Driving a session
//!
//! One task per TCP connection; messages strictly one at a time (the client
//! waits for each reply before it sends again):
//!
//! ```no_run
//! # use simx_legacy::{Session, SessionConfig};
//! # fn read(_: &mut [u8]) -> usize { 0 }
//! # fn now_ms() -> u64 { 0 }
//! # fn run(_: simx_protocol::Request) -> simx_protocol::Reply { unimplemented!() }
//! # fn write_all(_: &[u8]) {}
//! # fn main() -> Result<(), simx_legacy::LegacyError> {
//! let mut session = Session::new(SessionConfig::default());
//! let mut buf = vec![0u8; 64 * 1024];
//! let mut seq = 0;
//! loop {
//!     let n = read(&mut buf); // from the socket
//!     if n == 0 {
//!         return Ok(()); // closed: drop the session, streams and all
//!     }
//!     let mut input = &buf[..n];
//!     // A bad packet or message is an error: close the connection.
//!     while let Some(mut pass) = session.feed(&mut input, now_ms())? {
//!         seq += 1;
//!         // Run the calls, if any, in one request to the simulation task.
//!         let reply = pass.take_request(seq).map(run);
//!         let answer = session.answer(pass, reply.as_ref())?;
//!         write_all(&answer.bytes); // one write; TCP_NODELAY set
//!         if answer.close {
//!             return Ok(()); // simxFinish: replied, now close
//!         }
//!     }
//! }
//! # }
//! ```
//!
//! What the listener must guarantee, beyond calling the session:
//!
//! - **Every message gets its reply, in order**, including header-only
//!   ones (the client's 5 ms keep-alives): a missing reply freezes the
//!   client's communication thread. A `Fatal` or `Shutdown` frame from the
//!   simulation task ends the connection instead.
//! - **The reply waits for the request's native reply.** A trigger's reply
//!   comes once its step has run, so the client's next call (the ping
//!   after `simxSynchronousTrigger`, DQ's `wait_for_simulation_step_to_end`)
//!   runs after the step, and the session refreshes every stream in that
//!   pass: the ping's reply carries post-step values, as in the reference
//!   (simExtRemoteApi, simxSocket.cpp and simxContainer.cpp).
//! - **Answer fast**: DQ's blocking time-out is 10 ms. Run the request as
//!   soon as the message is read; do not batch messages.
//! - **Close on** any [`LegacyError`], on `answer.close`, and when the
//!   client stops taking replies or a started message does not complete in
//!   time ([`Session::is_idle`] is false while one is partly read).
//! - **Clock**: `now_ms` is a monotonic millisecond count (stream delays,
//!   the header's server time); the world's time comes from the reply.
//!
//! # Limits
//!
//! [`Limits`] (in [`SessionConfig`]) bound what a connection may make the
//! server hold: a message of at most 16 MiB, packets of at most 32,767
//! payload bytes, at most 4,096 commands per message and 8,192 simx calls
//! per pass (the native per-request cap), 1,024 streams holding at most
//! 1 MiB, 64 split transfers announcing at most 16 MiB. No allocation is
//! sized by a length the client sent before that length is checked; a
//! partial message grows only as its bytes arrive. A connection can thus
//! hold about 33 MiB plus its reply: a listener serving many should also
//! cap large messages across connections, as the native listener does with
//! its shared frame memory.

pub mod client;
pub mod command;
pub mod error;
pub mod header;
pub mod ids;
pub mod limits;
mod native;
pub mod opmode;
pub mod packet;
pub mod request;
mod session;
mod splits;
mod streams;
#[cfg(test)]
mod test_bytes;

pub use command::{
    data_class, decode_message, encode_chunk, Block, CommandHeader, CommandKey, CommandRef,
    DataClass, Message, COMMAND_HEADER_LEN, OPTION_NO_MERGE, STATUS_ERROR,
};
pub use error::LegacyError;
pub use header::{MessageHeader, MESSAGE_HEADER_LEN, SIMX_VERSION};
pub use limits::{Limits, SessionConfig};
pub use native::DEFAULT_PROGRAM_VERSION;
pub use opmode::{id_of_word, word, OpMode};
pub use packet::{encode_packets, PacketReader, DEFAULT_PACKET_SIZE, PACKET_HEADER_LEN};
pub use request::{LegacyRequest, SignalKind, SimulationControl};
pub use session::{Answer, Pass, Session};
