//! The one error type of the server crate.

/// What can go wrong in the server: in the world (bad handles, wrong object
/// kinds), in the network layer, or while starting up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// No object has this handle.
    #[error("unknown object handle {0}")]
    UnknownHandle(i32),
    /// No object has this name.
    #[error("no object named {0:?}")]
    UnknownName(String),
    /// The object exists but is the wrong kind for the call.
    #[error("object {name:?} (handle {handle}) is not {expected}")]
    WrongKind {
        /// Handle asked for.
        handle: i32,
        /// Its name.
        name: String,
        /// What the call needs ("a joint", "a vision sensor", …).
        expected: &'static str,
    },
    /// A value that makes no physical sense (NaN, infinite).
    #[error("{what} must be finite (got {value})")]
    NotFinite {
        /// Which argument.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The sensor has produced no data yet (the `handle_xy_sensor` signal was never set).
    #[error("vision sensor {0:?} has not been handled yet: set the integer signal handle_xy_sensor to 1 or 2")]
    NoSensorData(String),
    /// A signal that does not exist.
    #[error("no {kind} signal named {name:?}")]
    NoSignal {
        /// "integer", "float" or "string".
        kind: &'static str,
        /// The name asked for.
        name: String,
    },
    /// The robot is claimed by another client.
    #[error("robot {robot:?} is claimed by client {owner}")]
    Claimed {
        /// The robot's name.
        robot: String,
        /// The client that holds the claim.
        owner: u32,
    },
    /// The call is not allowed in the current state.
    #[error("{0}")]
    NotAllowed(String),
    /// The call would pass a limit that keeps one client from exhausting
    /// the server's memory (signal storage, streams, reply size).
    #[error("{0}")]
    Limit(String),
    /// A scene could not be loaded.
    #[error(transparent)]
    Scene(#[from] simx_scenes::SceneError),
    /// An I/O failure (socket, record file).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A protocol failure on one connection.
    #[error("protocol error: {0}")]
    Protocol(String),
    /// The live view or its MCAP log refused something (a bad map signal, a file that cannot be written).
    #[error("view: {0}")]
    View(#[from] simx_view::ViewError),
    /// A record file that cannot be replayed.
    #[error("bad record file: {0}")]
    Record(String),
}

/// Result with the server's error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
