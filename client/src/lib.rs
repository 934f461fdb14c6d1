//! simx client: talk to a simx server as MATLAB talked to V-REP.
//!
//! - [`remote`]: [`Simx`], a blocking client whose methods mirror `remApi`,
//!   with V-REP's outbox (calls that do not wait go out with the next one);
//! - [`trs`]: the TRS toolbox helpers (`youbot_init`, `youbot_drive`,
//!   `youbot_hokuyo`, `vrchk`…).
//!
//! This crate depends on the protocol only: never on the server, the scene
//! loader or the thesis application (the `simx-explorer` crate).

pub mod error;
mod link;
mod outbox;
pub mod remote;
pub mod trs;

pub use error::{ClientError, Result};
pub use remote::Simx;
pub use simx_protocol::{OpMode, ReturnCode};
