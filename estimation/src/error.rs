//! The crate's error type.

use thiserror::Error;

/// What can go wrong in an estimator.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EstimationError {
    /// A value that must be finite was NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which input.
        what: &'static str,
    },
    /// A parameter out of its range.
    #[error("{what} must be {rule}")]
    BadParameter {
        /// Which parameter.
        what: &'static str,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// An innovation covariance or other matrix could not be inverted.
    #[error("{what} is singular")]
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// A map with no occupied cell, or a grid of no cells.
    #[error("the map is empty")]
    EmptyMap,
}

/// `Ok(())` if every value is finite, else [`EstimationError::NotFinite`].
pub fn check_finite(what: &'static str, values: &[f64]) -> Result<(), EstimationError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(EstimationError::NotFinite { what })
    }
}
