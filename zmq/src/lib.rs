//! CoppeliaSim's ZeroMQ remote API for simx (WIP).

pub mod cbor;
pub mod error;
pub mod path;
pub mod tree;
pub mod zmtp;

pub use error::{Error, Result};
