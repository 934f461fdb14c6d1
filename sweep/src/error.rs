//! The one error type of the crate.

use std::path::PathBuf;

/// What can go wrong while reading a sweep, running it or merging it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read, written or created.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The sweep file is not valid TOML.
    #[error("{}: {message}", path.display())]
    Toml {
        /// The sweep file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// The sweep file is TOML but says something this crate refuses.
    #[error("{}: {message}", path.display())]
    Sweep {
        /// The sweep file.
        path: PathBuf,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A `--shard` value, or the environment that gives one, is unusable.
    #[error("shard: {0}")]
    Shard(String),
    /// A results file has a complete line that is not a result.
    #[error("{}:{line}: {message}", path.display())]
    Results {
        /// The results file.
        path: PathBuf,
        /// The 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// Another process holds the results file of this shard.
    #[error("{} is locked: another simx-sweep is running this shard", path.display())]
    Locked {
        /// The results file.
        path: PathBuf,
    },
    /// The explorer binary cannot be found or started.
    #[error("explorer: {0}")]
    Explorer(String),
    /// The merge found runs missing or counted more than once.
    #[error("{0}")]
    Incomplete(String),
    /// A plot could not be encoded.
    #[error("png {}: {message}", path.display())]
    Png {
        /// The image file.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// A closure that wraps an I/O error with its path, for `map_err`.
pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}
