//! simx server: a deterministic world and the remote API that drives it.
//!
//! - [`world`]: the pure simulation (no tokio, no protocol types).

pub mod error;
pub mod world;

pub use error::{Error, Result};
