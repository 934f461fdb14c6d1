//! The TCP side: accept loop, one task per connection, graceful shutdown.

use std::future::Future;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use simx_protocol::{frame_len, ClientFrame, ServerFrame, PROTOCOL_NAME, PROTOCOL_VERSION};
use tokio::io::AsyncWriteExt;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::mpsc::UnboundedSender;
use tokio::sync::{oneshot, watch, OwnedSemaphorePermit, Semaphore};
use tokio::task::JoinSet;
use tracing::{info, info_span, warn, Instrument};

use crate::error::{Error, Result};
use crate::sim::{run_sim, SimConfig, SimMsg};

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
}

impl ServerConfig {
    /// Defaults for a scene: real-time pacing, barrier lockstep, 10 s client
    /// time-out, 1024 clients, 10 s for a handshake and for a stalled frame,
    /// 1 GiB for large frames being read.
    pub fn new(scene: Arc<simx_scenes::Scene>) -> ServerConfig {
        ServerConfig {
            sim: SimConfig {
                seed: scene.seed,
                scene,
                pacing: crate::sim::Pacing::RealTime,
                sync_rule: crate::sim::SyncRule::All,
                client_timeout: Duration::from_secs(10),
                autostart: false,
                sync_clients: 0,
                record: None,
            },
            max_clients: 1024,
            handshake_timeout: Duration::from_secs(10),
            stall_timeout: Duration::from_secs(10),
            frame_memory: 1 << 30,
        }
    }
}

/// Serve simx clients on `listener` until `shutdown` completes.
///
/// Errors on one connection end that connection only. On shutdown the
/// listener stops, every pending call is answered with
/// [`ServerFrame::Shutdown`], and the function returns once every connection
/// task has finished.
pub async fn run(
    listener: TcpListener,
    config: ServerConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<()> {
    let (sim_tx, sim_rx) = tokio::sync::mpsc::unbounded_channel();
    let sim_task = tokio::spawn(run_sim(config.sim.clone(), sim_rx));
    let (stop_tx, stop_rx) = watch::channel(false);
    let limit = Arc::new(Semaphore::new(config.max_clients));
    let frame_memory = Arc::new(FrameMemory::new(config.frame_memory));
    let next_id = Arc::new(AtomicU32::new(1));
    let active = Arc::new(AtomicUsize::new(0));
    let mut tasks = JoinSet::new();
    let scene_name = config.sim.scene.name.clone();
    let time_step = config.sim.scene.time_step;
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            accepted = listener.accept() => {
                let (stream, peer) = match accepted {
                    Ok(a) => a,
                    Err(e) => {
                        warn!(error = %e, "accept failed");
                        tokio::time::sleep(Duration::from_millis(10)).await;
                        continue;
                    }
                };
                let id = next_id.fetch_add(1, Ordering::Relaxed);
                let permit = limit.clone().try_acquire_owned().ok();
                let conn = Connection {
                    id,
                    active: active.clone(),
                    spin_allowed: config.sim.pacing != crate::sim::Pacing::Fast,
                    peer,
                    sim: sim_tx.clone(),
                    stop: stop_rx.clone(),
                    scene: scene_name.clone(),
                    time_step,
                    handshake_timeout: config.handshake_timeout,
                    stall_timeout: config.stall_timeout,
                    frame_memory: frame_memory.clone(),
                };
                let span = info_span!("client", id, %peer);
                tasks.spawn(async move {
                    let _permit = permit.as_ref();
                    let _active = ActiveGuard::enter(&conn.active);
                    if permit.is_none() {
                        conn.refuse(stream, "server full: too many clients").await;
                    } else if let Err(e) = conn.serve(stream).await {
                        info!(error = %e, "connection ended with an error");
                    }
                }.instrument(span));
            }
            Some(_) = tasks.join_next(), if !tasks.is_empty() => {}
        }
    }
    info!("shutting down");
    let _ = stop_tx.send(true);
    let _ = sim_tx.send(SimMsg::Shutdown);
    drop(sim_tx);
    let drain = async { while tasks.join_next().await.is_some() {} };
    if tokio::time::timeout(Duration::from_secs(5), drain)
        .await
        .is_err()
    {
        warn!("some connections did not close in time");
        tasks.abort_all();
    }
    match sim_task.await {
        Ok(r) => r,
        Err(_) => Err(Error::NotAllowed("the simulation task panicked".into())),
    }
}

/// How long a connection polls for the next request before sleeping.
const SERVER_SPIN: Duration = Duration::from_micros(100);

struct Connection {
    id: u32,
    /// Connections being served (the spin is for a lone client only).
    active: Arc<AtomicUsize>,
    /// Polling is allowed (not in fast pacing, where it would hold up stepping).
    spin_allowed: bool,
    peer: SocketAddr,
    sim: UnboundedSender<SimMsg>,
    stop: watch::Receiver<bool>,
    scene: String,
    time_step: f64,
    handshake_timeout: Duration,
    stall_timeout: Duration,
    frame_memory: Arc<FrameMemory>,
}

/// The memory that large incoming frames share, in KiB permits.
struct FrameMemory {
    permits: Arc<Semaphore>,
    kib: usize,
}

impl FrameMemory {
    fn new(bytes: usize) -> FrameMemory {
        let kib = (bytes / 1024).min(Semaphore::MAX_PERMITS);
        FrameMemory {
            permits: Arc::new(Semaphore::new(kib)),
            kib,
        }
    }

    /// Wait until a frame of `len` bytes fits, and take its room.
    async fn take(&self, len: usize) -> Result<OwnedSemaphorePermit> {
        let kib = len.div_ceil(1024);
        if kib > self.kib {
            return Err(Error::Protocol(format!(
                "a frame of {len} bytes is larger than the server's memory for frames ({} KiB)",
                self.kib
            )));
        }
        let kib = u32::try_from(kib).map_err(|_| Error::Protocol("frame too large".into()))?;
        self.permits
            .clone()
            .acquire_many_owned(kib)
            .await
            .map_err(|_| Error::Protocol("the server is shutting down".into()))
    }
}

/// Reads client frames off one connection into a buffer of its own, so the
/// connection can tell whether the next request has already arrived.
struct FrameReader {
    rd: tokio::net::tcp::OwnedReadHalf,
    /// A duplicate of the socket's descriptor, for polling reads that do not
    /// go through the runtime's readiness state (which only the reactor
    /// refreshes, so a task that spins would never see new data through it).
    poll: Option<std::net::TcpStream>,
    buf: Vec<u8>,
    chunk: Box<[u8]>,
    /// Poll for up to this long before sleeping; zero: never (see `next`).
    spin: Duration,
    /// Moving average of how long requests took to arrive once asked for.
    gap_estimate: Duration,
    /// Room held for the large frame being read.
    room: Option<OwnedSemaphorePermit>,
    frame_memory: Arc<FrameMemory>,
    /// When the frame being read must be complete.
    frame_deadline: Option<std::time::Instant>,
    stall_timeout: Duration,
}

/// A frame as read, with the room it holds among the large frames.
struct Incoming {
    frame: ClientFrame,
    /// Held until the frame's reply is written; `None` for a small frame.
    room: Option<OwnedSemaphorePermit>,
}

impl FrameReader {
    fn new(
        rd: tokio::net::tcp::OwnedReadHalf,
        frame_memory: Arc<FrameMemory>,
        stall_timeout: Duration,
    ) -> FrameReader {
        use std::os::fd::AsFd;
        let poll = rd
            .as_ref()
            .as_fd()
            .try_clone_to_owned()
            .ok()
            .map(std::net::TcpStream::from);
        FrameReader {
            rd,
            poll,
            buf: Vec::with_capacity(simx_protocol::BUFFER_KEEP),
            chunk: vec![0; 64 * 1024].into_boxed_slice(),
            spin: Duration::ZERO,
            gap_estimate: Duration::ZERO,
            room: None,
            frame_memory,
            frame_deadline: None,
            stall_timeout,
        }
    }

    /// True if a whole frame is already buffered.
    fn frame_buffered(&self) -> bool {
        announced_len(&self.buf).is_some_and(|len| self.buf.len() >= 4 + len)
    }

    /// The next frame; `None` on a clean end of stream between frames.
    ///
    /// The length is checked against the limit before the body is read,
    /// and the buffer only ever holds bytes that arrived.
    ///
    /// With a spin set, and while recent requests came within it, the socket
    /// is polled before the task sleeps: a lone lockstep client's next
    /// request then costs no wake-up of the server thread.
    ///
    /// A frame over [`simx_protocol::BUFFER_KEEP`] bytes is read only once
    /// it has room in the shared frame memory, and every frame must arrive
    /// whole within the stall time-out of its first byte (or of getting
    /// its room).
    async fn next(&mut self) -> Result<Option<Incoming>> {
        let asked = std::time::Instant::now();
        let spin_until =
            (!self.spin.is_zero() && self.gap_estimate < self.spin).then(|| asked + self.spin);
        loop {
            match simx_protocol::try_decode::<ClientFrame>(&self.buf) {
                Ok(Some((frame, used))) => {
                    self.buf.drain(..used);
                    simx_protocol::shrink_after_burst(&mut self.buf);
                    self.gap_estimate = (self.gap_estimate * 3 + asked.elapsed()) / 4;
                    self.frame_deadline = None;
                    return Ok(Some(Incoming {
                        frame,
                        room: self.room.take(),
                    }));
                }
                Ok(None) => {}
                Err(e) => return Err(Error::Protocol(e.to_string())),
            }
            if !self.buf.is_empty() && self.frame_deadline.is_none() {
                self.frame_deadline = Some(std::time::Instant::now() + self.stall_timeout);
            }
            if let Some(len) = announced_len(&self.buf) {
                if len > simx_protocol::BUFFER_KEEP && self.room.is_none() {
                    self.room = Some(self.frame_memory.take(len).await?);
                    self.frame_deadline = Some(std::time::Instant::now() + self.stall_timeout);
                }
            }
            if let (Some(until), Some(poll)) = (spin_until, self.poll.as_mut()) {
                if std::time::Instant::now() < until {
                    use std::io::Read;
                    // The descriptor is non-blocking (the runtime set it), so this never waits.
                    match poll.read(&mut self.chunk) {
                        Ok(0) => {} // end of stream: let the runtime's read report it
                        Ok(n) => {
                            self.buf.extend_from_slice(&self.chunk[..n]);
                            continue;
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                            std::hint::spin_loop();
                            continue;
                        }
                        Err(_) => {} // the runtime's read reports it
                    }
                }
            }
            let n = match self.rd.try_read(&mut self.chunk) {
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    match self.frame_deadline {
                        None => self.rd.readable().await?,
                        Some(deadline) => {
                            tokio::time::timeout_at(deadline.into(), self.rd.readable())
                                .await
                                .map_err(|_| {
                                    Error::Protocol(format!(
                                        "a frame did not arrive whole within {:?}",
                                        self.stall_timeout
                                    ))
                                })??
                        }
                    }
                    continue;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e.into()),
            };
            if n == 0 {
                return if self.buf.is_empty() {
                    Ok(None)
                } else {
                    Err(Error::Protocol(
                        "connection closed in the middle of a frame".into(),
                    ))
                };
            }
            self.buf.extend_from_slice(&self.chunk[..n]);
        }
    }
}

/// The write half of a connection. Every write must make progress within
/// `stall_timeout`: a client that stops reading its replies is dropped,
/// rather than holding its task, its slot and its unsent replies for as
/// long as it keeps the socket open.
struct FrameWriter {
    wr: tokio::net::tcp::OwnedWriteHalf,
    stall_timeout: Duration,
}

impl FrameWriter {
    async fn write_all(&mut self, mut bytes: &[u8]) -> Result<()> {
        while !bytes.is_empty() {
            let written = tokio::time::timeout(self.stall_timeout, self.wr.write(bytes))
                .await
                .map_err(|_| {
                    Error::Protocol(format!(
                        "the client took no reply bytes for {:?}: dropped",
                        self.stall_timeout
                    ))
                })??;
            if written == 0 {
                return Err(std::io::Error::from(std::io::ErrorKind::WriteZero).into());
            }
            bytes = &bytes[written..];
        }
        Ok(())
    }

    async fn write_frame(&mut self, frame: &ServerFrame) -> Result<()> {
        let bytes =
            simx_protocol::encode_frame(frame).map_err(|e| Error::Protocol(e.to_string()))?;
        self.write_all(&bytes).await
    }

    /// The connection's last words: the replies still in `out`, then `last`.
    async fn write_last(&mut self, out: &mut Vec<u8>, last: &ServerFrame) {
        if simx_protocol::encode_frame_into(last, out).is_err() {
            tracing::warn!("could not encode the final frame");
        }
        if let Err(e) = self.write_all(out).await {
            info!(error = %e, "could not send the last frames");
        }
        out.clear();
    }
}

impl Connection {
    fn writer(&self, wr: tokio::net::tcp::OwnedWriteHalf) -> FrameWriter {
        FrameWriter {
            wr,
            stall_timeout: self.stall_timeout,
        }
    }

    async fn refuse(&self, stream: TcpStream, reason: &str) {
        let (_, wr) = stream.into_split();
        let mut wr = self.writer(wr);
        let _ = wr
            .write_frame(&ServerFrame::Refused {
                reason: reason.into(),
            })
            .await;
    }

    async fn serve(mut self, stream: TcpStream) -> Result<()> {
        stream.set_nodelay(true)?;
        let (rd, wr) = stream.into_split();
        let mut wr = self.writer(wr);
        let mut rd = FrameReader::new(rd, self.frame_memory.clone(), self.stall_timeout);
        let hello = match tokio::time::timeout(self.handshake_timeout, rd.next()).await {
            Err(_) => {
                let reason = "no handshake within the time-out".to_string();
                let _ = wr
                    .write_frame(&ServerFrame::Fatal {
                        reason: reason.clone(),
                    })
                    .await;
                return Err(Error::Protocol(reason));
            }
            Ok(Err(e)) => {
                let _ = wr
                    .write_frame(&ServerFrame::Fatal {
                        reason: e.to_string(),
                    })
                    .await;
                return Err(e);
            }
            Ok(Ok(None)) => return Ok(()),
            Ok(Ok(Some(f))) => f,
        };
        let name = match hello.frame {
            ClientFrame::Hello {
                protocol,
                version,
                client_name,
            } if protocol == PROTOCOL_NAME && version == PROTOCOL_VERSION => Ok(client_name),
            ClientFrame::Hello {
                protocol, version, ..
            } => Err(format!(
                "client speaks {protocol:?} version {version}; this server speaks {PROTOCOL_NAME:?} version {PROTOCOL_VERSION}"
            )),
            ClientFrame::Request(_) => Err("the first frame must be Hello".to_string()),
        };
        let name = match name {
            Ok(name) => name,
            Err(reason) => {
                let refused = ServerFrame::Refused {
                    reason: reason.clone(),
                };
                wr.write_frame(&refused).await?;
                return Err(Error::Protocol(reason));
            }
        };
        let (kill_tx, mut kill_rx) = watch::channel(false);
        if self
            .sim
            .send(SimMsg::Connect {
                client: self.id,
                name: name.clone(),
                kill: kill_tx,
            })
            .is_err()
        {
            wr.write_frame(&ServerFrame::Shutdown).await?;
            return Ok(());
        }
        info!(%name, peer = %self.peer, "handshake done");
        wr.write_frame(&ServerFrame::Welcome {
            version: PROTOCOL_VERSION,
            client_id: self.id,
            scene: self.scene.clone(),
            time_step: self.time_step,
        })
        .await?;
        let result = self.serve_requests(&mut rd, &mut wr, &mut kill_rx).await;
        let _ = self.sim.send(SimMsg::Disconnect { client: self.id });
        result
    }

    async fn serve_requests(
        &mut self,
        rd: &mut FrameReader,
        wr: &mut FrameWriter,
        kill: &mut watch::Receiver<bool>,
    ) -> Result<()> {
        // Encoded replies not yet written; always empty while waiting for the network.
        let mut out = Vec::with_capacity(simx_protocol::BUFFER_KEEP);
        loop {
            // A lone client in lockstep gets its next request read sooner by
            // polling than by a wake-up; with company the thread is shared,
            // and in fast pacing it is busy stepping.
            rd.spin = if self.spin_allowed && self.active.load(Ordering::Relaxed) == 1 {
                SERVER_SPIN
            } else {
                Duration::ZERO
            };
            let frame = tokio::select! {
                f = rd.next() => f,
                _ = kill.changed() => {
                    let reason = "dropped by the server: no trigger within the client time-out".into();
                    wr.write_last(&mut out, &ServerFrame::Fatal { reason }).await;
                    return Ok(());
                }
                _ = self.stop.changed() => {
                    wr.write_last(&mut out, &ServerFrame::Shutdown).await;
                    return Ok(());
                }
            };
            // A large request's room is held until its reply is written.
            let (frame, _room) = match frame {
                Ok(Some(incoming)) => (Ok(Some(incoming.frame)), incoming.room),
                Ok(None) => (Ok(None), None),
                Err(e) => (Err(e), None),
            };
            let request = match frame {
                Ok(None) => {
                    let _ = wr.write_all(&out).await;
                    return Ok(());
                }
                Ok(Some(ClientFrame::Request(r)))
                    if r.commands.len() > simx_protocol::MAX_COMMANDS_PER_REQUEST =>
                {
                    // Refused before any of it runs, so nothing is done that the client is not told of.
                    let reason = format!(
                        "a request of {} calls: at most {} in one request",
                        r.commands.len(),
                        simx_protocol::MAX_COMMANDS_PER_REQUEST
                    );
                    let fatal = ServerFrame::Fatal {
                        reason: reason.clone(),
                    };
                    wr.write_last(&mut out, &fatal).await;
                    return Err(Error::Protocol(reason));
                }
                Ok(Some(ClientFrame::Request(r))) => r,
                Ok(Some(ClientFrame::Hello { .. })) => {
                    let reason = "unexpected second Hello".to_string();
                    let fatal = ServerFrame::Fatal {
                        reason: reason.clone(),
                    };
                    wr.write_last(&mut out, &fatal).await;
                    return Err(Error::Protocol(reason));
                }
                Err(e) => {
                    let fatal = ServerFrame::Fatal {
                        reason: e.to_string(),
                    };
                    wr.write_last(&mut out, &fatal).await;
                    return Err(e);
                }
            };
            let (tx, rx) = oneshot::channel();
            if self
                .sim
                .send(SimMsg::Request {
                    client: self.id,
                    request,
                    reply: tx,
                })
                .is_err()
            {
                wr.write_last(&mut out, &ServerFrame::Shutdown).await;
                return Ok(());
            }
            let reply = tokio::select! {
                r = rx => r.unwrap_or(ServerFrame::Shutdown),
                _ = kill.changed() => ServerFrame::Fatal { reason: "dropped by the server: no trigger within the client time-out".into() },
                _ = self.stop.changed() => ServerFrame::Shutdown,
            };
            if !matches!(reply, ServerFrame::Reply(_)) {
                wr.write_last(&mut out, &reply).await;
                return Ok(());
            }
            if let Err(e) = simx_protocol::encode_frame_into(&reply, &mut out) {
                let reason = format!("cannot send the reply: {e}");
                wr.write_last(
                    &mut out,
                    &ServerFrame::Fatal {
                        reason: reason.clone(),
                    },
                )
                .await;
                return Err(Error::Protocol(reason));
            }
            // When the client's next request is already here (a non-waiting
            // call followed by a trigger, say), answer both with one write,
            // but only small replies: pipelined requests for large values
            // would otherwise pile their replies up here.
            if !rd.frame_buffered() || out.len() > simx_protocol::BUFFER_KEEP {
                wr.write_all(&out).await?;
                out.clear();
                simx_protocol::shrink_after_burst(&mut out);
            }
        }
    }
}

/// Counts a connection as active while it lives.
struct ActiveGuard(Arc<AtomicUsize>);

impl ActiveGuard {
    fn enter(count: &Arc<AtomicUsize>) -> ActiveGuard {
        count.fetch_add(1, Ordering::Relaxed);
        ActiveGuard(count.clone())
    }
}

impl Drop for ActiveGuard {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

/// The body length announced by the header at the start of `buffered`,
/// once the header is there and within the limit.
fn announced_len(buffered: &[u8]) -> Option<usize> {
    let header: [u8; 4] = buffered.get(..4)?.try_into().ok()?;
    frame_len(header).ok()
}

/// A server running on its own threads, bound to a loopback port.
#[derive(Debug)]
pub struct EmbeddedServer {
    addr: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Result<()>>>,
}

impl EmbeddedServer {
    /// Bind `127.0.0.1:0` and serve `config` on a background runtime.
    pub fn start(config: ServerConfig) -> Result<EmbeddedServer> {
        let std_listener = std::net::TcpListener::bind("127.0.0.1:0")?;
        std_listener.set_nonblocking(true)?;
        let addr = std_listener.local_addr()?;
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("simx-server".into())
            .spawn(move || {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()?;
                rt.block_on(async move {
                    let listener = TcpListener::from_std(std_listener)?;
                    run(listener, config, async {
                        let _ = stop_rx.await;
                    })
                    .await
                })
            })?;
        Ok(EmbeddedServer {
            addr,
            stop: Some(stop_tx),
            thread: Some(thread),
        })
    }

    /// The address clients connect to.
    pub fn addr(&self) -> SocketAddr {
        self.addr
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
