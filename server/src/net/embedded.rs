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

    fn spawn(config: ServerConfig, with_legacy: bool) -> Result<EmbeddedServer> {
        let native = loopback()?;
        let legacy = with_legacy.then(loopback).transpose()?;
        let addr = native.local_addr()?;
        let legacy_addr = legacy.as_ref().map(|l| l.local_addr()).transpose()?;
        let zmq = config.zmq_port.map(bound).transpose()?;
        let zmq_addr = zmq.as_ref().map(|l| l.local_addr()).transpose()?;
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
                    serve(native, legacy, zmq, config, async {
                        let _ = stop_rx.await;
                    })
                    .await
                })
            })?;
        Ok(EmbeddedServer {
            addr,
            legacy_addr,
            zmq_addr,
            stop: Some(stop_tx),
            thread: Some(thread),
        })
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
