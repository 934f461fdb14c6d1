//! simx server: a deterministic world and the remote API that drives it.
//!
//! Layers, from the bottom:
//! - [`world`]: the pure simulation (no tokio, no protocol types);
//! - [`record`]: world commands, recording and replay;
//! - [`sim`]: the task that owns the world, paces it, runs the lockstep
//!   barrier and the calls, and that every listener talks to;
//! - [`net`]: the listeners, one per wire protocol, over a shared
//!   connection core (limits, time-outs, shutdown).

pub mod error;
pub mod net;
pub mod record;
pub mod sim;
pub mod world;

pub use error::{Error, Result};
pub use net::{run, run_with_zmq, EmbeddedServer, ServerConfig};
pub use sim::{Pacing, SimConfig, SyncRule};
