//! A server on its own thread and runtime, bound to a loopback port: what
//! the integration tests and `simx-explore` embed.

use std::net::SocketAddr;

use tokio::net::TcpListener;
use tokio::sync::oneshot;

use super::{run_with_zmq, ServerConfig};
use crate::error::{Error, Result};

/// A server running on its own threads, bound to a loopback port.
#[derive(Debug)]
pub struct EmbeddedServer {
    addr: SocketAddr,
    zmq_addr: Option<SocketAddr>,
    stop: Option<oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Result<()>>>,
}

impl EmbeddedServer {
    /// Bind `127.0.0.1:0` and serve `config` on a background runtime.
    pub fn start(config: ServerConfig) -> Result<EmbeddedServer> {
        let std_listener = std::net::TcpListener::bind("127.0.0.1:0")?;
        std_listener.set_nonblocking(true)?;
        let addr = std_listener.local_addr()?;
        let zmq_listener = match config.zmq_port {
            Some(port) => {
                let l = std::net::TcpListener::bind(("127.0.0.1", port))?;
                l.set_nonblocking(true)?;
                Some(l)
            }
            None => None,
        };
        let zmq_addr = zmq_listener.as_ref().map(|l| l.local_addr()).transpose()?;
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("simx-server".into())
            .spawn(move || {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()?;
                rt.block_on(async move {
                    let listener = TcpListener::from_std(std_listener)?;
                    let zmq = zmq_listener.map(TcpListener::from_std).transpose()?;
                    run_with_zmq(listener, zmq, config, async {
                        let _ = stop_rx.await;
                    })
                    .await
                })
            })?;
        Ok(EmbeddedServer {
            addr,
            zmq_addr,
            stop: Some(stop_tx),
            thread: Some(thread),
        })
    }

    /// The address clients connect to.
    pub fn addr(&self) -> SocketAddr {
        self.addr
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

impl Drop for EmbeddedServer {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}
