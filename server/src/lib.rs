//! simx server: a deterministic world and the remote API that drives it.
//!
//! Layers, from the bottom:
//! - [`world`]: the pure simulation (no tokio, no protocol types);
//! - [`record`]: world commands, recording and replay;
//! - [`sim`]: the thread that owns the world, paces it and runs the lockstep barrier;
//! - [`net`]: the tokio TCP server, one task per connection.

pub mod error;
pub mod net;
pub mod record;
pub mod sim;
pub mod world;

pub use error::{Error, Result};
pub use net::{run, EmbeddedServer, ServerConfig};
pub use sim::{Pacing, SimConfig, SyncRule};
