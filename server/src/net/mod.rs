//! The network side: one listener per wire protocol over a shared
//! connection core.
//!
//! | file | what it holds |
//! |---|---|
//! | `core.rs` | the connection core: admission, handshake time-out, frame limits, shutdown, and how a protocol plugs in |
//! | `reader.rs` | `Framing` (how a protocol cuts its bytes into frames) and the frame reader (limits, frame memory, deadlines, polling) |
//! | `writer.rs` | the frame writer (stall time-out) |
//! | `frame_memory.rs` | the memory large incoming frames share |
//! | `native.rs` | the native simx protocol (`simx_protocol`'s frames) |
//! | `legacy.rs` | V-REP's legacy remote API (`simx_legacy`'s codec and sessions) |
//! | `zmq.rs` | CoppeliaSim's ZMQ remote API (`simx_zmq`'s codec and hub) |
//! | `embedded.rs` | [`EmbeddedServer`]: a server on its own thread, for tests and `simx-explore` |

mod core;
mod embedded;
mod frame_memory;
mod legacy;
mod native;
mod reader;
mod writer;
mod zmq;

use std::future::Future;
use std::sync::Arc;
use std::time::Duration;

use tokio::net::TcpListener;

use crate::error::Result;
use crate::sim::{Pacing, SimConfig, SyncRule};
pub use core::STRANGER_FRAME_LIMIT;
pub use embedded::EmbeddedServer;

/// Most connections a server serves at once unless told otherwise.
pub const DEFAULT_MAX_CLIENTS: usize = 1024;

/// Server settings beyond the simulation's.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// The simulation's settings.
    pub sim: SimConfig,
    /// Most connections served at once; more are refused with a clear reason.
    pub max_clients: usize,
    /// Time a new connection has to send its handshake.
    pub handshake_timeout: Duration,
    /// Longest a connection waits for the client to take any byte of its
    /// replies, and longest a frame may take to arrive whole once its first
    /// byte has; a client that stops reading, or stops halfway through a
    /// frame, is dropped.
    pub stall_timeout: Duration,
    /// Most bytes of large incoming frames (over 64 KiB) held at once across
    /// all connections. A connection whose large frame does not fit waits
    /// for room before reading it; small frames never wait.
    pub frame_memory: usize,
    /// Port of the ZMQ remote API listener an [`EmbeddedServer`] binds on
    /// 127.0.0.1 (0: any free one); `None`: none. [`run_with_zmq`] takes
    /// a bound listener instead.
    pub zmq_port: Option<u16>,
    /// An [`EmbeddedServer`] serves the live view (`simx-view`'s page) on
    /// this address (port 0: any free one; see [`EmbeddedServer::view_addr`]),
    /// fed by [`SimConfig::view`], which it fills with a new hub if empty.
    /// `None`: no page. [`serve`] takes no view; its caller runs `simx_view::serve`.
    pub view_bind: Option<std::net::SocketAddr>,
}

impl ServerConfig {
    /// Defaults for a scene: real-time pacing, barrier lockstep, 10 s client
    /// time-out, 1024 clients, 10 s for a handshake and for a stalled frame,
    /// 1 GiB for large frames being read, no ZMQ listener; look-ahead on
    /// machines with two cores or more.
    pub fn new(scene: Arc<simx_scenes::Scene>) -> ServerConfig {
        ServerConfig {
            sim: SimConfig {
                seed: scene.seed,
                scene,
                pacing: Pacing::RealTime,
                sync_rule: SyncRule::All,
                client_timeout: Duration::from_secs(10),
                autostart: false,
                sync_clients: 0,
                record: None,
                view: None,
                mcap: None,
                lookahead: std::thread::available_parallelism().is_ok_and(|n| n.get() >= 2),
            },
            max_clients: DEFAULT_MAX_CLIENTS,
            handshake_timeout: Duration::from_secs(10),
            stall_timeout: Duration::from_secs(10),
            frame_memory: 1 << 30,
            zmq_port: None,
            view_bind: None,
        }
    }
}

/// Serve simx clients (the native protocol) on `listener` until `shutdown`
/// completes.
///
/// Errors on one connection end that connection only. On shutdown the
/// listener stops, every pending call is answered with a shutdown frame,
/// connections that have not finished their handshake are closed at once,
/// and the function returns once every other connection task has finished.
pub async fn run(
    listener: TcpListener,
    config: ServerConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<()> {
    serve(listener, None, None, config, shutdown).await
}

/// Serve the native protocol on `native` and, where given, V-REP's legacy
/// remote API on `legacy` and CoppeliaSim's ZMQ remote API on `zmq`, all
/// over one world, one simulation task, one lockstep barrier and one
/// record, until `shutdown` completes (as [`run`]).
pub async fn serve(
    native: TcpListener,
    legacy: Option<TcpListener>,
    zmq: Option<TcpListener>,
    config: ServerConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<()> {
    let zmq_protocol = zmq
        .is_some()
        .then(|| zmq::Zmq::new(&config.sim.scene))
        .transpose()?;
    let mut server = core::Server::start(config);
    server.listen(native, native::Native);
    if let Some(legacy) = legacy {
        server.listen(legacy, legacy::Legacy::default());
    }
    if let (Some(zmq), Some(protocol)) = (zmq, zmq_protocol) {
        server.listen(zmq, protocol);
    }
    server.serve_until(shutdown).await
}
