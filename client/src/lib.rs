//! simx client: talk to a simx server as MATLAB talked to V-REP.
//!
//! - [`remote`]: [`Simx`], a blocking client whose methods mirror `remApi`
//!   (`simxGetObjectHandle` is [`Simx::get_object_handle`]…), with V-REP's
//!   operation modes, return codes and outbox;
//! - [`trs`]: the TRS toolbox helpers (`youbot_init`, `youbot_hokuyo_init`,
//!   `youbot_drive`, `youbot_hokuyo`, `vrchk`, `cleanup_vrep`);
//! - [`failure`]: why a call failed, as the server said it.
//!
//! `docs/porting.md` in the repository maps every remApi call onto its
//! form here; `client/examples/` has runnable ports of typical scripts.
//!
//! A TRS script, ported (a server must be running: `simx-server --mode sync`):
//!
//! ```no_run
//! use std::time::Duration;
//! use simx_client::trs::{cleanup_vrep, vrchk, youbot_drive, youbot_hokuyo, youbot_hokuyo_init, youbot_init};
//! use simx_client::{OpMode, Simx};
//!
//! fn main() -> Result<(), simx_client::ClientError> {
//!     let mut simx = Simx::start("127.0.0.1:19998", true, Duration::from_secs(5), "trs")?;
//!     vrchk(simx.synchronous(true), false, "simxSynchronous")?;
//!     vrchk(simx.start_simulation(OpMode::OneshotWait), false, "simxStartSimulation")?;
//!     let h = youbot_init(&mut simx, "")?;
//!     let mut h = youbot_hokuyo_init(&mut simx, h)?;
//!     for _ in 0..100 {
//!         // Negative forwBackVel drives towards the Hokuyo (the robot's TRS "forward").
//!         h = youbot_drive(&mut simx, h, -0.3, 0.0, 0.0)?;
//!         vrchk(simx.synchronous_trigger(), false, "simxSynchronousTrigger")?;
//!         let (rc, p) = simx.get_object_position(h.reference, -1, OpMode::Buffer);
//!         vrchk(rc, true, "simxGetObjectPosition")?;
//!         let (points, contacts) = youbot_hokuyo(&mut simx, &h, OpMode::Buffer, None);
//!         let hits = contacts.iter().filter(|c| **c).count();
//!         println!("at ({:.2}, {:.2}): {hits} of {} beams hit", p[0], p[1], points.len());
//!     }
//!     cleanup_vrep(&mut simx);
//!     Ok(())
//! }
//! ```
//!
//! This crate depends on the protocol and the geometry crate only: never on
//! the server, the scene loader or the thesis application (the
//! `simx-explorer` crate).

mod calls;
pub mod error;
pub mod failure;
mod link;
mod outbox;
pub mod remote;
mod signals;
pub mod trs;

pub use error::{ClientError, Result};
pub use failure::{remapi_name, CallFailure};
pub use remote::Simx;
/// Corke's `angdiff(a, b)` (`a − b` wrapped to [−π, π)), the one the TRS
/// code's heading control needs, and the wrap it uses.
pub use simx_geometry::angle::{angdiff, wrap_to_pi};
pub use simx_protocol::{Call, HokuyoScan, OpMode, ReplyHeader, ReturnCode, Value};
