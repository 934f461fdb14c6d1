//! The connection core: what every wire protocol's connections share.
//!
//! A [`Server`] owns the simulation task, the cap on connections, the
//! memory large frames share, the time-outs and the shutdown signal, for
//! all its listeners alike. [`Server::listen`] runs one listener: an
//! accept loop that gives each connection a task, and that task this
//! life:
//!
//! 1. **Admission.** Past [`ServerConfig::max_clients`] connections (of all
//!    protocols together), the peer gets the protocol's refusal and is
//!    closed.
//! 2. **Handshake, as a stranger.** [`Protocol::handshake`] reads whatever
//!    the protocol reads before it trusts a peer, within
//!    [`ServerConfig::handshake_timeout`]. Until then the reader takes no
//!    frame over [`STRANGER_FRAME_LIMIT`] bytes (a stranger cannot reserve
//!    the shared frame memory, since its frames are too small to need any),
//!    and at shutdown the core closes the connection at once instead of
//!    waiting for it.
//! 3. **Service.** [`Protocol::serve`] calls [`Connection::admit`] to raise
//!    the frame limit to its own, registers its client or clients with the
//!    simulation ([`SimHandle::register`]; a [`ClientSession`]'s drop
//!    releases the client's claims and barrier place, on every way out),
//!    and serves until the peer leaves, fails, or the shutdown signal
//!    ([`Connection::stop`]) fires, when it says goodbye in its own words.
//!    Frames are read by a [`FrameReader`] (frame limit, frame memory,
//!    deadline for a frame begun, polling for a lone lockstep client) and
//!    written by a [`FrameWriter`] (stall time-out).
//!
//! # Adding a protocol
//!
//! A protocol is one file beside `native.rs` that implements [`Framing`]
//! (how its bytes are cut into frames: from a frame's first bytes, its
//! whole size) and [`Protocol`] (handshake, service, the bytes of a
//! refusal), plus one [`Server::listen`] call where the server starts.
//! Its codec, which turns frames into protocol [`Call`]s and
//! [`CallResult`]s into replies, belongs in a crate of its own, as
//! `protocol/` is for the native one; the file only maps between the two.
//!
//! - **V-REP's legacy remote API** (plain TCP, no handshake, messages cut
//!   into packets of at most 1300 bytes, each with a 6-byte header giving
//!   its length and how many packets follow). Its `Framing` reads a whole
//!   message as one frame: from the first packet's header, the message
//!   takes at most (packets left + 1) × (first length + 6) bytes, which
//!   the reader checks against the limit and charges to the frame memory
//!   before anything more is read. Having no handshake of its own, its
//!   `handshake` is the first whole message: a connection is a stranger
//!   until one has been parsed (so it is capped at [`STRANGER_FRAME_LIMIT`],
//!   must send it within the handshake time-out, and is not waited for at
//!   shutdown; a client's first message is what its communication thread
//!   had queued at `simxStart`, in practice a header alone). `serve` then
//!   admits it with the legacy limit, registers the connection as one
//!   client, answers every message with one, and closes without a word
//!   where the native protocol sends `Fatal` or `Shutdown` (the legacy
//!   API has no such message).
//! - **CoppeliaSim's ZMQ remote API** (ZMTP 3 over TCP, REQ peers, CBOR
//!   requests naming their client by a uuid). Its `handshake` is ZMTP's
//!   greeting and READY command; its `Framing` follows ZMTP's frame
//!   headers. A client is a uuid, not a connection: `serve` registers a
//!   session on a uuid's first request, keeps the sessions in a registry
//!   shared by the listener's connections (id from [`Core::new_client_id`]),
//!   and drops one on `_*end*_` or after its idle time-out, since a client
//!   may vanish without a goodbye.
//!
//! [`ServerConfig::max_clients`]: super::ServerConfig::max_clients
//! [`ServerConfig::handshake_timeout`]: super::ServerConfig::handshake_timeout
//! [`Call`]: simx_protocol::Call
//! [`CallResult`]: simx_protocol::CallResult

use std::future::Future;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, OwnedSemaphorePermit, Semaphore};
use tokio::task::{JoinHandle, JoinSet};
use tracing::{info, info_span, warn, Instrument};

use super::frame_memory::FrameMemory;
use super::reader::{FrameReader, Framing};
use super::writer::FrameWriter;
use super::ServerConfig;
use crate::error::{Error, Result};
use crate::sim::{ClientSession, Pacing, SimHandle};

/// Largest frame a connection may send before its handshake is done,
/// bytes. A handshake needs a few dozen; the cap keeps strangers from
/// reserving the memory that real clients' large requests share.
pub const STRANGER_FRAME_LIMIT: usize = 4096;

/// How long a connection polls for the next request before sleeping.
const SERVER_SPIN: Duration = Duration::from_micros(100);

/// How long shutdown waits for the connections to say goodbye.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(5);

/// A wire protocol, as a listener serves it.
pub(crate) trait Protocol: Send + Sync + 'static {
    /// How its byte stream is cut into frames.
    type Framing: Framing + Send + 'static;
    /// What its handshake learns of the peer, for [`Protocol::serve`].
    type Greeting: Send + 'static;

    /// Its name in logs.
    fn name(&self) -> &'static str;

    /// A framing for a new connection.
    fn framing(&self) -> Self::Framing;

    /// Read and check the peer's handshake; `Ok(None)` if the peer left first.
    fn handshake(
        &self,
        conn: &mut Connection<Self::Framing>,
    ) -> impl Future<Output = Result<Option<Self::Greeting>, Refusal>> + Send;

    /// Serve a connection past its handshake until it ends.
    fn serve(
        &self,
        conn: Connection<Self::Framing>,
        greeting: Self::Greeting,
    ) -> impl Future<Output = Result<()>> + Send;

    /// The bytes that tell a peer why it is closed before its service
    /// begins; `None`: close without a word.
    fn farewell(&self, farewell: Farewell<'_>) -> Option<Vec<u8>>;
}

/// Why the core closes a connection before its service begins.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Farewell<'a> {
    /// Not served: the server is full, or the peer speaks another
    /// protocol or version.
    Refused(&'a str),
    /// The connection failed: no handshake in time, a bad frame.
    Fatal(&'a str),
}

/// A handshake that did not succeed.
#[derive(Debug)]
pub(crate) enum Refusal {
    /// The peer is not served (another protocol or version).
    Refused(String),
    /// The connection failed (a bad frame, an I/O error).
    Failed(Error),
}

/// What every connection of every listener shares.
pub(crate) struct Core {
    sim: SimHandle,
    config: ServerConfig,
    slots: Arc<Semaphore>,
    frame_memory: Arc<FrameMemory>,
    next_id: AtomicU32,
    /// Connections being served (the spin is for a lone client only).
    active: AtomicUsize,
    stop: watch::Receiver<bool>,
}

impl Core {
    /// A client id no other client of this server has had.
    pub(crate) fn new_client_id(&self) -> u32 {
        self.next_id.fetch_add(1, Ordering::Relaxed)
    }

    /// Register a simulation client under an id from
    /// [`Core::new_client_id`] (a protocol whose clients are not its
    /// connections); `None` if the simulation has stopped.
    pub(crate) fn register(&self, id: u32, name: String) -> Option<ClientSession> {
        self.sim.register(id, name)
    }

    /// The server's settings.
    pub(crate) fn config(&self) -> &ServerConfig {
        &self.config
    }
}

/// Completes when the server shuts down.
#[derive(Debug, Clone)]
pub(crate) struct StopSignal(watch::Receiver<bool>);

impl StopSignal {
    /// Wait for the shutdown (at once if it has begun).
    pub(crate) async fn stopped(&mut self) {
        // An error means the server is gone: stopped all the same.
        let _ = self.0.wait_for(|stop| *stop).await;
    }
}

/// One connection, as the core hands it to its protocol.
pub(crate) struct Connection<F> {
    /// Unique among the server's connections; the client id of a protocol
    /// where a connection is one client.
    pub id: u32,
    /// The peer's address.
    pub peer: SocketAddr,
    /// Frames in.
    pub reader: FrameReader<F>,
    /// Bytes out.
    pub writer: FrameWriter,
    /// The server's shutdown.
    pub stop: StopSignal,
    core: Arc<Core>,
    _slot: OwnedSemaphorePermit,
}

impl<F: Framing> Connection<F> {
    /// Past the handshake: frames of up to `max_frame` bytes are read from now on.
    pub(crate) fn admit(&mut self, max_frame: usize) {
        self.reader.set_limit(max_frame, "on this connection");
    }

    /// Register this connection as one simulation client named `name`,
    /// with the connection's id; `None` if the simulation has stopped.
    pub(crate) fn register(&self, name: String) -> Option<ClientSession> {
        self.core.sim.register(self.id, name)
    }

    /// The server's shared state.
    pub(crate) fn core(&self) -> &Core {
        &self.core
    }

    /// Let the reader poll for the next frame before sleeping, but only for
    /// a lone client outside fast pacing: with company the thread is
    /// shared, and in fast pacing it is busy stepping.
    pub(crate) fn spin_if_alone(&mut self) {
        let alone = self.core.active.load(Ordering::Relaxed) == 1;
        let allowed = self.core.config.sim.pacing != Pacing::Fast;
        self.reader.spin = if alone && allowed {
            SERVER_SPIN
        } else {
            Duration::ZERO
        };
    }
}

/// The simulation and the listeners of one server.
pub(crate) struct Server {
    core: Arc<Core>,
    stop: watch::Sender<bool>,
    sim_task: JoinHandle<Result<()>>,
    listeners: JoinSet<()>,
}

impl Server {
    /// Start the simulation task for `config`, with no listener yet.
    pub(crate) fn start(config: ServerConfig) -> Server {
        let (sim, sim_task) = SimHandle::spawn(config.sim.clone());
        let (stop, stop_rx) = watch::channel(false);
        let core = Core {
            sim,
            slots: Arc::new(Semaphore::new(config.max_clients)),
            frame_memory: Arc::new(FrameMemory::new(config.frame_memory)),
            next_id: AtomicU32::new(1),
            active: AtomicUsize::new(0),
            stop: stop_rx,
            config,
        };
        Server {
            core: Arc::new(core),
            stop,
            sim_task,
            listeners: JoinSet::new(),
        }
    }

    /// Serve `protocol` on `listener` until the server shuts down.
    pub(crate) fn listen<P: Protocol>(&mut self, listener: TcpListener, protocol: P) {
        let core = self.core.clone();
        self.listeners
            .spawn(accept_loop(listener, core, Arc::new(protocol)));
    }

    /// Serve until `shutdown` completes; then stop the listeners, answer
    /// every pending call with a shutdown, and return once every
    /// connection task has finished (or had [`SHUTDOWN_GRACE`] to).
    pub(crate) async fn serve_until(mut self, shutdown: impl Future<Output = ()>) -> Result<()> {
        shutdown.await;
        info!("shutting down");
        let _ = self.stop.send(true);
        self.core.sim.shutdown();
        while self.listeners.join_next().await.is_some() {}
        match self.sim_task.await {
            Ok(r) => r,
            Err(_) => Err(Error::NotAllowed("the simulation task panicked".into())),
        }
    }
}

/// Accept connections until the shutdown, then give them
/// [`SHUTDOWN_GRACE`] to end.
async fn accept_loop<P: Protocol>(listener: TcpListener, core: Arc<Core>, protocol: Arc<P>) {
    let mut stop = StopSignal(core.stop.clone());
    let mut tasks = JoinSet::new();
    loop {
        tokio::select! {
            _ = stop.stopped() => break,
            accepted = listener.accept() => match accepted {
                Ok((stream, peer)) => {
                    let id = core.new_client_id();
                    let span = info_span!("client", id, %peer, protocol = protocol.name());
                    let task = run_connection(core.clone(), protocol.clone(), stream, peer, id);
                    tasks.spawn(task.instrument(span));
                }
                Err(e) => {
                    warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(10)).await;
                }
            },
            Some(_) = tasks.join_next(), if !tasks.is_empty() => {}
        }
    }
    let drain = async { while tasks.join_next().await.is_some() {} };
    if tokio::time::timeout(SHUTDOWN_GRACE, drain).await.is_err() {
        warn!("some connections did not close in time");
        tasks.abort_all();
    }
}

/// One connection's task: admission, handshake, service.
async fn run_connection<P: Protocol>(
    core: Arc<Core>,
    protocol: Arc<P>,
    stream: TcpStream,
    peer: SocketAddr,
    id: u32,
) {
    let _active = ActiveGuard::enter(&core);
    let slot = core.slots.clone().try_acquire_owned().ok();
    let (rd, wr) = stream.into_split();
    let mut writer = FrameWriter::new(wr, core.config.stall_timeout);
    let Some(slot) = slot else {
        farewell(
            &*protocol,
            &mut writer,
            Farewell::Refused("server full: too many clients"),
        )
        .await;
        return;
    };
    if let Err(e) = rd.as_ref().set_nodelay(true) {
        info!(error = %e, "connection ended with an error");
        return;
    }
    let reader = FrameReader::new(
        rd,
        protocol.framing(),
        (STRANGER_FRAME_LIMIT, "before the handshake"),
        core.frame_memory.clone(),
        core.config.stall_timeout,
    );
    let conn = Connection {
        id,
        peer,
        reader,
        writer,
        stop: StopSignal(core.stop.clone()),
        core,
        _slot: slot,
    };
    if let Err(e) = handshake_then_serve(&*protocol, conn).await {
        info!(error = %e, "connection ended with an error");
    }
}

/// The handshake within its time-out (or until the shutdown, which does
/// not wait for a stranger), then the service.
async fn handshake_then_serve<P: Protocol>(
    protocol: &P,
    mut conn: Connection<P::Framing>,
) -> Result<()> {
    let timeout = conn.core.config.handshake_timeout;
    let mut stop = conn.stop.clone();
    let outcome = tokio::select! {
        r = tokio::time::timeout(timeout, protocol.handshake(&mut conn)) => r,
        _ = stop.stopped() => return Ok(()),
    };
    let error = match outcome {
        Ok(Ok(Some(greeting))) => return protocol.serve(conn, greeting).await,
        Ok(Ok(None)) => return Ok(()),
        Ok(Err(Refusal::Refused(why))) => {
            farewell(protocol, &mut conn.writer, Farewell::Refused(&why)).await;
            Error::Protocol(why)
        }
        Ok(Err(Refusal::Failed(e))) => {
            farewell(protocol, &mut conn.writer, Farewell::Fatal(&e.to_string())).await;
            e
        }
        Err(_) => {
            let why = "no handshake within the time-out";
            farewell(protocol, &mut conn.writer, Farewell::Fatal(why)).await;
            Error::Protocol(why.into())
        }
    };
    Err(error)
}

/// Write the protocol's farewell, if it has one; its failure changes nothing.
async fn farewell<P: Protocol>(protocol: &P, writer: &mut FrameWriter, farewell: Farewell<'_>) {
    if let Some(bytes) = protocol.farewell(farewell) {
        let _ = writer.write_all(&bytes).await;
    }
}

/// Counts a connection as active while it lives.
struct ActiveGuard(Arc<Core>);

impl ActiveGuard {
    fn enter(core: &Arc<Core>) -> ActiveGuard {
        core.active.fetch_add(1, Ordering::Relaxed);
        ActiveGuard(core.clone())
    }
}

impl Drop for ActiveGuard {
    fn drop(&mut self) {
        self.0.active.fetch_sub(1, Ordering::Relaxed);
    }
}
