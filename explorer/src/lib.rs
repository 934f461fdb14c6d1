//! The exploration loop of the 2018 thesis "Robotic application of
//! navigation" (chapter 6), on a simx server through [`simx_client`].
//!
//! - [`mapping`]: the occupancy grid with MATLAB's semantics (`setOccupancy`,
//!   `checkOccupancy`, `inflate`) and the scan polygon fill;
//! - [`planning`]: frontiers (the thesis's flattened-list rule and grid
//!   clusters) and the probabilistic roadmap;
//! - [`explore`]: the chapter 6 state machine, its guards and its scoring;
//! - [`output`]: the files a run writes; [`summary`]: its JSON summary.
//!
//! The `simx-explore` binary runs it against an embedded server or a
//! running `simx-server`.

pub mod error;
pub mod explore;
pub mod mapping;
pub mod output;
pub mod planning;
pub mod summary;

pub use error::{ExploreError, Result};
