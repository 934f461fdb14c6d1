//! simx server: a deterministic world and the remote API that drives it.
//!
//! Layers, from the bottom:
//! - [`world`]: the pure simulation (no tokio, no protocol types);
//! - [`record`]: world commands, recording and replay;
//! - [`sim`]: the task that owns the world, paces it, runs the lockstep
//!   barrier and the calls, and that every listener talks to;
//! - [`view`]: the world as the live view (`simx-view`) and its MCAP log
//!   see it, and records replayed on the page;
//! - [`net`]: the listeners, one per wire protocol, over a shared
//!   connection core (limits, time-outs, shutdown).
//!
//! Beside them, [`logging`]: the subscriber every simx binary installs.

pub mod error;
pub mod logging;
pub mod net;
pub mod record;
pub mod sim;
mod task;
pub mod view;
pub mod world;

pub use error::{Error, Result};
pub use net::{run, serve, EmbeddedServer, ServerConfig};
pub use sim::{Pacing, SimConfig, SyncRule};
