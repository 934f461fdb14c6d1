//! The one error type of this crate.

use std::path::PathBuf;

/// Everything that can go wrong while reading a scene.
///
/// Every variant that refers to scene text carries the file name (or the
/// embedded scene's name), the 1-based line and column, and what is wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The scene file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML or does not fit the scene format
    /// (unknown key, wrong type, missing field).
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// File name or embedded scene name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// The scene parses but describes something impossible
    /// (zero-length wall, negative size, NaN, robot inside an obstacle…).
    #[error("{file}:{line}:{column}: {message}")]
    Invalid {
        /// File name or embedded scene name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The file is larger than any scene needs ([`crate::MAX_SCENE_FILE_BYTES`]):
    /// a device such as `/dev/zero`, or the wrong file.
    #[error("scene file {path} is larger than {} MiB, more than any scene needs", .limit >> 20)]
    TooLarge {
        /// The file that was asked for.
        path: PathBuf,
        /// The limit, bytes.
        limit: u64,
    },
    /// A `gen:` name whose family or seed is not one the generators know.
    #[error("unknown generated scene {name:?}: the families are {known}")]
    UnknownGenerated {
        /// The name that was asked for.
        name: String,
        /// The families, as `gen:FAMILY:SEED`, comma separated.
        known: String,
    },
    /// No embedded scene has this name and no such file exists.
    #[error("unknown scene {name:?}: not a file, and not one of the shipped scenes ({known}), nor gen:FAMILY:SEED")]
    Unknown {
        /// The name that was asked for.
        name: String,
        /// The shipped scene names, comma separated.
        known: String,
    },
    /// More robots were asked for than fit in the scene's free space.
    #[error(
        "scene {scene:?} has room for {fits} robots on the placement lattice, not {requested}"
    )]
    Crowded {
        /// The scene.
        scene: String,
        /// Robots asked for.
        requested: usize,
        /// Robots that fit.
        fits: usize,
    },
}

impl SceneError {
    /// Where in a scene text the error is and what is wrong there, as
    /// `(file, line, column, message)` (1-based line and column); `None`
    /// for errors that point into no text (a missing file, an unknown name).
    pub fn location(&self) -> Option<(&str, usize, usize, &str)> {
        match self {
            SceneError::Syntax {
                file,
                line,
                column,
                message,
            }
            | SceneError::Invalid {
                file,
                line,
                column,
                message,
            } => Some((file, *line, *column, message)),
            _ => None,
        }
    }
}
