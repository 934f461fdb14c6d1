//! The one error type of the crate.

/// Everything that can go wrong in the view, the map signal codec or the MCAP log.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// A map signal that is not in the documented layout (see [`crate::map_signal`]).
    #[error("bad map signal: {0}")]
    BadMapSignal(String),
    /// A map too large to encode, or a value that does not fit its field.
    #[error("map too large: {0}")]
    MapTooLarge(String),
    /// Binding or serving HTTP failed.
    #[error("view server: {0}")]
    Io(#[from] std::io::Error),
    /// The MCAP writer refused a record.
    #[error("mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A frame or message could not be encoded as JSON.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}
