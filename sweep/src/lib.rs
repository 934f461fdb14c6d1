//! simx-sweep: experiments bigger than one machine.
//!
//! A sweep file ([`spec`]) names explorer options that vary (scenes, seeds,
//! frontier rules, any `simx-explore` flag) and options that are fixed. It
//! expands ([`expand`]) to a numbered list of runs, each with an id that is
//! a hash of its options (the join key). A shard ([`shard`]) of the runs is
//! run on one machine, several explorations at once ([`runner`]), each a
//! `simx-explore` process, and every finished run appends one JSON line to
//! its shard's results file ([`results`]); a shard started again skips the
//! runs that are done ([`session`]). The merge ([`merge`], [`report`])
//! checks that every run is there exactly once and writes tables
//! ([`table`], [`stats`]) and plots ([`plot`]). [`slurm`] writes the script
//! that submits a sweep as a Slurm job array and its merge.
//!
//! The crate depends on no other simx crate: it knows the explorer only by
//! its command line and its `summary.json`.

pub mod error;
pub mod expand;
pub mod explorer;
pub mod interrupt;
pub mod merge;
pub mod plot;
pub mod progress;
pub mod report;
pub mod results;
pub mod runner;
pub mod session;
pub mod shard;
pub mod slurm;
pub mod spec;
pub mod stats;
pub mod table;

pub use error::{Error, Result};
