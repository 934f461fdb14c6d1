//! simx client: talk to a simx server as MATLAB talked to V-REP, and run the
//! thesis's exploration loop.
//!
//! - [`remote`]: [`Simx`], a blocking client whose methods mirror `remApi`;
//! - [`trs`]: the TRS helpers (`youbot_init`, `youbot_drive`, `youbot_hokuyo`, `vrchk`…);
//! - [`mapping`], [`planning`]: the occupancy grid, inflation, polygon fill,
//!   frontiers and the PRM, with MATLAB's semantics;
//! - [`explore`]: the chapter 6 state machine and its scoring;
//! - [`output`]: the files a run writes.
//!
//! This crate never depends on the server.

pub mod error;
pub mod explore;
pub mod mapping;
mod outbox;
pub mod output;
pub mod planning;
pub mod remote;
pub mod trs;

pub use error::{ClientError, Result};
pub use remote::Simx;
pub use simx_protocol::{OpMode, ReturnCode};
