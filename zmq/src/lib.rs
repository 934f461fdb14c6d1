//! CoppeliaSim 4.x's ZeroMQ remote API for simx, so that the unmodified
//! Python client (`coppeliasim-zmqremoteapi-client` 2.0.4) can drive a
//! simx world: `RemoteAPIClient().require('sim')`, `sim.getObject('/youBot')`,
//! `sim.setStepping(True)`, `sim.step()`.
//!
//! Layers, from the wire up, each pure and tested on its own:
//! - [`zmtp`]: ZMTP 3.x (greeting, NULL handshake, frames, the REQ
//!   envelope, heartbeats) as a state machine over byte buffers, with every
//!   size bounded before anything is buffered; [`transport`] drives it
//!   over a tokio stream with time-outs;
//! - [`cbor`]: one CBOR item per message, decoded with depth, item and
//!   length limits;
//! - [`request`] and [`reply`]: the remote API's request and reply maps;
//! - [`tree`] and [`path`]: CoppeliaSim's object aliases and paths;
//! - [`hub`]: sessions by client uuid ([`session`]) and the `sim.*`
//!   functions (a private `dispatch` module, one file per family of calls),
//!   turning a request into a reply or into native
//!   [`simx_protocol::Call`]s for the simulation task.
//!
//! A listener accepts TCP connections, runs [`transport::ZmtpStream::accept`],
//! and for every request ([`transport::ZmtpStream::recv_request`]) hands
//! the body to [`hub::Hub::handle`] and follows the
//! [`hub::Outcome`]: send the reply, or submit the native calls and give
//! the answer to [`hub::Hub::resume`]. It applies [`hub::Hub::take_events`]
//! (register or remove one native client per session), calls
//! [`hub::Hub::evict_idle`] now and then, and [`hub::Hub::disconnect`]
//! when a connection ends.
//!
//! [`client`] is the other end, a minimal blocking REQ client for benches
//! and tests.

pub mod cbor;
pub mod client;
pub mod consts;
mod dispatch;
pub mod error;
pub mod hub;
pub mod info;
pub mod path;
pub mod quat;
pub mod reply;
pub mod request;
pub mod session;
pub mod transport;
pub mod tree;
pub mod zmtp;

pub use error::{Error, Result};
pub use hub::{Hub, HubConfig, NativeAnswer, NativeWork, Outcome, Pending};
pub use session::{ConnectionId, SessionEvent, SessionId, SessionLimits};
pub use tree::{ObjectNode, ObjectTree};

/// The port CoppeliaSim's ZMQ remote API listens on, and the Python client's default.
pub const DEFAULT_PORT: u16 = 23000;
