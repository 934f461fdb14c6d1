//! A server on its own thread and runtime, bound to a loopback port: what
//! the integration tests and `simx-explore` embed.

use std::net::SocketAddr;

use tokio::net::TcpListener;
use tokio::sync::oneshot;

use super::{serve, ServerConfig};
use crate::error::{Error, Result};

/// A server running on its own threads, bound to a loopback port.
#[derive(Debug)]
pub struct EmbeddedServer {
    addr: SocketAddr,
    legacy_addr: Option<SocketAddr>,
    zmq_addr: Option<SocketAddr>,
    view_addr: Option<SocketAddr>,
    stop: Option<oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Result<()>>>,
}

impl EmbeddedServer {
    /// Bind `127.0.0.1:0` and serve `config` on a background runtime (and
    /// the ZMQ remote API on `127.0.0.1:`[`ServerConfig::zmq_port`] if set).
    pub fn start(config: ServerConfig) -> Result<EmbeddedServer> {
        EmbeddedServer::spawn(config, false)
    }

    /// As [`EmbeddedServer::start`], with V-REP's legacy remote API on a
    /// second loopback port ([`EmbeddedServer::legacy_addr`]).
    pub fn start_with_legacy(config: ServerConfig) -> Result<EmbeddedServer> {
        EmbeddedServer::spawn(config, true)
    }

    fn spawn(mut config: ServerConfig, with_legacy: bool) -> Result<EmbeddedServer> {
        let native = loopback()?;
        let legacy = with_legacy.then(loopback).transpose()?;
        let addr = native.local_addr()?;
        let legacy_addr = legacy.as_ref().map(|l| l.local_addr()).transpose()?;
        let zmq = config.zmq_port.map(bound).transpose()?;
        let zmq_addr = zmq.as_ref().map(|l| l.local_addr()).transpose()?;
        let view = config
            .view_bind
            .map(|at| view_listener(at, &mut config))
            .transpose()?;
        let view_addr = view.as_ref().map(|(l, _)| l.local_addr()).transpose()?;
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("simx-server".into())
            .spawn(move || {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()?;
                rt.block_on(async move {
                    let native = TcpListener::from_std(native)?;
                    let legacy = legacy.map(TcpListener::from_std).transpose()?;
                    let zmq = zmq.map(TcpListener::from_std).transpose()?;
                    let (view_stop, view_task) = match view {
                        Some((listener, hub)) => spawn_view(listener, hub)?,
                        None => (None, None),
                    };
                    let served = serve(native, legacy, zmq, config, async {
                        let _ = stop_rx.await;
                    })
                    .await;
                    if let Some(stop) = view_stop {
                        let _ = stop.send(());
                    }
                    if let Some(task) = view_task {
                        // Open pages are told to stop at once; a stranger's half-sent request is not waited for long.
                        let _ = tokio::time::timeout(VIEW_SHUTDOWN, task).await;
                    }
                    served
                })
            })?;
        Ok(EmbeddedServer {
            addr,
            legacy_addr,
            zmq_addr,
            view_addr,
            stop: Some(stop_tx),
            thread: Some(thread),
        })
    }

    /// The live view's address (`http://` it), if it serves one.
    pub fn view_addr(&self) -> Option<SocketAddr> {
        self.view_addr
    }

    /// The address clients connect to.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The legacy listener's address, if it has one.
    pub fn legacy_addr(&self) -> Option<SocketAddr> {
        self.legacy_addr
    }

    /// The address ZMQ remote API clients connect to, if it listens for them.
    pub fn zmq_addr(&self) -> Option<SocketAddr> {
        self.zmq_addr
    }

    /// Shut down and wait for the server threads.
    pub fn stop(mut self) -> Result<()> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<()> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        match self.thread.take() {
            Some(t) => t
                .join()
                .unwrap_or_else(|_| Err(Error::NotAllowed("server thread panicked".into()))),
            None => Ok(()),
        }
    }
}

/// The view's listener on `at`, and the hub it serves (the config's, or a new one put there).
fn view_listener(
    at: SocketAddr,
    config: &mut ServerConfig,
) -> Result<(std::net::TcpListener, simx_view::ViewHub)> {
    let listener = std::net::TcpListener::bind(at)?;
    listener.set_nonblocking(true)?;
    let hub = config
        .sim
        .view
        .get_or_insert_with(|| simx_view::ViewHub::new(&config.sim.scene))
        .clone();
    Ok((listener, hub))
}

/// Longest a stopping embedded server waits for its view's connections to close.
const VIEW_SHUTDOWN: std::time::Duration = std::time::Duration::from_secs(2);

type ViewTask = tokio::task::JoinHandle<std::result::Result<(), simx_view::ViewError>>;

/// Serve the view on the current runtime until the returned sender fires.
fn spawn_view(
    listener: std::net::TcpListener,
    hub: simx_view::ViewHub,
) -> Result<(Option<oneshot::Sender<()>>, Option<ViewTask>)> {
    let listener = TcpListener::from_std(listener)?;
    let (stop_tx, stop_rx) = oneshot::channel::<()>();
    let task = tokio::spawn(simx_view::serve(listener, hub, async {
        let _ = stop_rx.await;
    }));
    Ok((Some(stop_tx), Some(task)))
}

/// A non-blocking listener on a free loopback port.
fn loopback() -> Result<std::net::TcpListener> {
    bound(0)
}

/// A non-blocking listener on loopback port `port` (0: a free one).
fn bound(port: u16) -> Result<std::net::TcpListener> {
    let listener = std::net::TcpListener::bind(("127.0.0.1", port))?;
    listener.set_nonblocking(true)?;
    Ok(listener)
}

impl Drop for EmbeddedServer {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}
