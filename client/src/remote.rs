//! A blocking client whose methods mirror MATLAB's `remApi` (`simxGetObjectPosition`…).
//!
//! As in V-REP, the inbox and the operation modes live on this side:
//! `oneshot` sends and returns the previous reply for the same call (or
//! `novalue`), `oneshot_wait` sends and waits, `streaming` asks the server to
//! send the value again after every step, `buffer` reads the latest value
//! with no traffic, `discontinue` stops a stream and `remove` drops a value.
//! Replies are read whenever the client waits for one, and every reply
//! carries fresh stream values, so after `synchronous_trigger` and one
//! blocking call (`get_ping_time`) every buffer read is post-step.
//!
//! Sending follows V-REP's communication thread, which sends the whole
//! outbox once per cycle (5 ms by default): calls that do not wait are
//! queued and go out with the next call made a cycle or more after the
//! previous send, or with the next blocking call, whichever comes first.
//! So `youbot_drive` followed by `synchronous_trigger` is one message, as
//! it usually is in V-REP. While streams are active, a call made a cycle
//! after the previous send also sends an empty message, so that buffer
//! reads in a real-time loop see fresh values; replies that have arrived
//! are taken in, without waiting, by the first call of each cycle. As in
//! V-REP, a communication thread does the same once per cycle while the
//! program does not call at all (sleeps, or computes), so a queued command
//! goes out within a cycle and streams keep arriving.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError, Weak};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use simx_protocol::{
    encode_frame, try_decode, Call, CallKey, CallResult, ClientFrame, Command, HokuyoScan, OpMode,
    ReplyHeader, Request, ReturnCode, ServerFrame, SignalKind, SignalValue, Value, WireMode,
    MAX_COMMANDS_PER_REQUEST, PROTOCOL_NAME, PROTOCOL_VERSION, REQUEST_OVERHEAD,
};

use crate::error::{ClientError, Result};
use crate::outbox::Outbox;

/// One entry of the inbox: the latest reply for a call.
#[derive(Debug, Clone)]
struct Entry {
    result: CallResult,
    sim_time_ms: u64,
}

/// A connection to a simx server.
///
/// The connection's state sits behind a mutex shared with its
/// communication thread; every call takes the lock for its duration.
#[derive(Debug)]
pub struct Simx {
    link: Arc<Mutex<Link>>,
    comm: Option<CommThread>,
    addr: SocketAddr,
    client_id: u32,
    scene: String,
    time_step: f64,
}

/// The communication thread of one [`Simx`] (see the module docs).
#[derive(Debug)]
struct CommThread {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<()>,
}

/// The state of a connection: socket, outbox, inbox, timing.
#[derive(Debug)]
struct Link {
    stream: Option<TcpStream>,
    buf: Vec<u8>,
    timeout: Duration,
    seq: u64,
    outbox: Outbox,
    paused: bool,
    sent: BTreeMap<u64, Vec<(CallKey, WireMode)>>,
    inbox: BTreeMap<CallKey, Entry>,
    last_header: Option<ReplyHeader>,
    last_cmd_time_ms: u64,
    lost: Option<String>,
    /// Closed by `finish` (rather than lost).
    finished: bool,
    nonblocking: bool,
    read_timeout: Option<Duration>,
    spin: Duration,
    /// Moving average of how long blocking calls waited for their reply.
    wait_estimate: Duration,
    /// Start of the latest send, for the communication cycle.
    last_send: Instant,
    /// Latest look at the socket for replies that arrived unasked.
    last_poll: Instant,
    /// Communication cycle (V-REP's `commThreadCycleInMs`).
    cycle: Duration,
    /// Whether any stream was ever asked for (then empty messages fetch fresh values).
    streaming: bool,
    /// Read buffer, allocated once (a fresh zeroed array per read shows in profiles).
    chunk: Box<[u8]>,
}

/// Default communication cycle: V-REP's default `commThreadCycleInMs` of 5 ms.
pub const DEFAULT_CYCLE: Duration = Duration::from_millis(5);

/// Default spin of blocking calls before they sleep (see [`Simx::set_spin`]).
pub const DEFAULT_SPIN: Duration = Duration::from_micros(100);

/// Bytes asked of the socket per read.
const READ_CHUNK: usize = 64 * 1024;

/// Most bytes of commands in one request (by their size bounds), so that
/// every request fits in a frame.
const MAX_BATCH_BYTES: usize = simx_protocol::MAX_FRAME_LEN as usize - REQUEST_OVERHEAD;

/// Longest a blocking write waits for room in the socket before the
/// writer looks for incoming data.
const WRITE_WAIT: Duration = Duration::from_millis(1);

impl Simx {
    /// `simxStart`: connect to `addr` and shake hands.
    ///
    /// With `wait_until_connected`, connection attempts are retried every
    /// 100 ms until `timeout` has passed. `timeout` is also the time-out of
    /// every blocking call.
    pub fn start(
        addr: &str,
        wait_until_connected: bool,
        timeout: Duration,
        client_name: &str,
    ) -> Result<Simx> {
        let err = |reason: String| ClientError::Connect {
            addr: addr.to_string(),
            reason,
        };
        let target = addr
            .to_socket_addrs()
            .map_err(|e| err(e.to_string()))?
            .next()
            .ok_or_else(|| err("no address".into()))?;
        let deadline = Instant::now() + timeout;
        let stream = loop {
            let left = deadline
                .saturating_duration_since(Instant::now())
                .max(Duration::from_millis(1));
            match TcpStream::connect_timeout(&target, left) {
                Ok(s) => break s,
                Err(e)
                    if wait_until_connected
                        && Instant::now() + Duration::from_millis(100) < deadline =>
                {
                    tracing::debug!(error = %e, "connect failed, retrying");
                    std::thread::sleep(Duration::from_millis(100));
                }
                Err(e) => return Err(err(e.to_string())),
            }
        };
        stream.set_nodelay(true).map_err(|e| err(e.to_string()))?;
        // A blocking write waits at most this long, so that a large frame's
        // writing can take turns with reading (see `Link::send_frame`).
        stream
            .set_write_timeout(Some(WRITE_WAIT))
            .map_err(|e| err(e.to_string()))?;
        let mut link = Link {
            stream: Some(stream),
            buf: Vec::with_capacity(simx_protocol::BUFFER_KEEP),
            timeout,
            seq: 0,
            outbox: Outbox::default(),
            paused: false,
            sent: BTreeMap::new(),
            inbox: BTreeMap::new(),
            last_header: None,
            last_cmd_time_ms: 0,
            lost: None,
            finished: false,
            nonblocking: false,
            read_timeout: None,
            spin: if std::thread::available_parallelism().is_ok_and(|n| n.get() >= 2) {
                DEFAULT_SPIN
            } else {
                Duration::ZERO
            },
            wait_estimate: Duration::ZERO,
            last_send: Instant::now(),
            last_poll: Instant::now(),
            cycle: DEFAULT_CYCLE,
            streaming: false,
            chunk: vec![0; READ_CHUNK].into_boxed_slice(),
        };
        link.send_frame(&ClientFrame::Hello {
            protocol: PROTOCOL_NAME.into(),
            version: PROTOCOL_VERSION,
            client_name: client_name.into(),
        })
        .map_err(|e| err(e.to_string()))?;
        match link.read_server_frame(Some(deadline)) {
            Ok(Some(ServerFrame::Welcome {
                client_id,
                scene,
                time_step,
                ..
            })) => {
                let link = Arc::new(Mutex::new(link));
                let comm = CommThread::spawn(Arc::downgrade(&link))
                    .map_err(|e| err(format!("cannot start the communication thread: {e}")))?;
                Ok(Simx {
                    link,
                    comm: Some(comm),
                    addr: target,
                    client_id,
                    scene,
                    time_step,
                })
            }
            Ok(Some(ServerFrame::Refused { reason })) => Err(ClientError::Refused(reason)),
            Ok(Some(other)) => Err(ClientError::Protocol(format!(
                "expected Welcome, got {other:?}"
            ))),
            Ok(None) => Err(err("no handshake reply within the time-out".into())),
            Err(e) => Err(err(e.to_string())),
        }
    }

    /// Poll the socket for up to `spin` before sleeping in a blocking call.
    ///
    /// Waking a sleeping thread costs tens of microseconds on many machines,
    /// as much as a whole lockstep step; a client gets its replies sooner by
    /// spinning briefly instead. The spin is adaptive: it is used only while
    /// the recent blocking calls were answered within `spin`, so clients that
    /// wait long (many clients on few cores, a slow server) sleep as usual.
    /// The default is [`DEFAULT_SPIN`] on machines with two or more cores
    /// and zero (never spin) on one core.
    pub fn set_spin(&mut self, spin: Duration) {
        self.link().spin = spin;
    }

    /// The connection state, locked (a panic elsewhere does not make it unusable).
    fn link(&self) -> MutexGuard<'_, Link> {
        self.link
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The server's id for this connection.
    pub fn client_id(&self) -> u32 {
        self.client_id
    }

    /// The scene the server runs.
    pub fn scene_name(&self) -> &str {
        &self.scene
    }

    /// The server's simulation time step, seconds.
    pub fn time_step(&self) -> f64 {
        self.time_step
    }

    /// The server address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `simxGetConnectionId`: 1 while connected, −1 once the connection is lost.
    pub fn get_connection_id(&self) -> i32 {
        if self.link().connected() {
            1
        } else {
            -1
        }
    }

    /// Why the connection was lost, if it was.
    pub fn lost_reason(&self) -> Option<String> {
        self.link().lost.clone()
    }

    /// The communication cycle: how long non-waiting calls may be held to go
    /// out together (see the module docs). Zero sends every call at once.
    pub fn set_cycle(&mut self, cycle: Duration) {
        self.link().cycle = cycle;
    }

    /// `simxFinish`: close the connection. Queued commands are sent first.
    pub fn finish(&mut self) {
        if let Some(comm) = self.comm.take() {
            comm.stop();
        }
        self.link().finish();
    }

    /// The text of the latest remote error for `call`, if the inbox holds one.
    pub fn remote_error_text(&self, call: &Call) -> Option<String> {
        self.link().remote_error_text(call)
    }

    /// Run any call with a V-REP operation mode; the typed methods below wrap this.
    pub fn call(&mut self, call: Call, mode: OpMode) -> (ReturnCode, Option<Value>) {
        self.link().call(call, mode)
    }

    /// `simxPauseCommunication`: while paused, nothing is sent and calls
    /// collect in one message; after resuming they go out together (at the
    /// next cycle or blocking call, see the module docs), so they take
    /// effect in the same step.
    pub fn pause_communication(&mut self, pause: bool) -> ReturnCode {
        self.link().pause_communication(pause)
    }

    /// `simxGetLastCmdTime`: simulation time of the last reply read from the inbox, ms.
    pub fn get_last_cmd_time(&self) -> u64 {
        self.link().last_cmd_time_ms
    }

    /// `simxGetInMessageInfo`: the header of the latest reply (step, sim time, server state, digest).
    pub fn get_in_message_info(&self) -> Option<ReplyHeader> {
        self.link().last_header
    }
}

impl CommThread {
    /// Pump `link` once per cycle until stopped or the connection is gone.
    fn spawn(link: Weak<Mutex<Link>>) -> std::io::Result<CommThread> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let handle = std::thread::Builder::new()
            .name("simx-comm".into())
            .spawn(move || {
                let mut cycle = DEFAULT_CYCLE;
                loop {
                    std::thread::park_timeout(cycle.max(Duration::from_millis(1)));
                    if flag.load(Ordering::Acquire) {
                        return;
                    }
                    let Some(link) = link.upgrade() else { return };
                    // A held lock means the program is inside a call, which
                    // sends and reads for itself: nothing to do this cycle,
                    // and not queueing on the lock spares the program a
                    // wake-up of this thread when it lets go.
                    let mut link = match link.try_lock() {
                        Ok(guard) => guard,
                        Err(TryLockError::Poisoned(p)) => p.into_inner(),
                        Err(TryLockError::WouldBlock) => continue,
                    };
                    if !link.connected() {
                        return;
                    }
                    cycle = link.cycle;
                    let _ = link.pump();
                }
            })?;
        Ok(CommThread { stop, handle })
    }

    fn stop(self) {
        self.stop.store(true, Ordering::Release);
        self.handle.thread().unpark();
        let _ = self.handle.join();
    }
}

impl Link {
    fn connected(&self) -> bool {
        self.stream.is_some() && self.lost.is_none()
    }

    fn finish(&mut self) {
        self.finished = true;
        if self.connected() && !self.outbox.is_empty() {
            let _ = self.send_outbox();
        }
        if let Some(s) = self.stream.take() {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
        self.lost.get_or_insert_with(|| "finished".into());
    }

    /// Write one frame whole. A frame larger than the socket takes at once
    /// (a multi-megabyte signal, say) is written in pieces, taking in what
    /// the server sends meanwhile: the server writes a reply before it reads
    /// the next request, so a client that only wrote could wait on a server
    /// waiting on it. Gives up when neither direction moves for the
    /// connection's time-out (at least 1 s).
    fn send_frame(&mut self, frame: &ClientFrame) -> Result<()> {
        let bytes = encode_frame(frame).map_err(|e| ClientError::Protocol(e.to_string()))?;
        let lost = |e: std::io::Error| ClientError::Disconnected(e.to_string());
        let mut sent = 0;
        let mut last_progress = Instant::now();
        while sent < bytes.len() {
            let stream = self
                .stream
                .as_mut()
                .ok_or_else(|| ClientError::Disconnected("not connected".into()))?;
            match stream.write(&bytes[sent..]) {
                Ok(0) => {
                    return Err(ClientError::Disconnected(
                        "the server closed the connection".into(),
                    ))
                }
                Ok(n) => {
                    sent += n;
                    last_progress = Instant::now();
                    continue;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => return Err(lost(e)),
            }
            // The socket is full: take in whatever the server has sent.
            if !self.nonblocking {
                stream.set_nonblocking(true).map_err(lost)?;
                self.nonblocking = true;
            }
            loop {
                match stream.read(&mut self.chunk) {
                    Ok(0) => {
                        return Err(ClientError::Disconnected(
                            "the server closed the connection".into(),
                        ))
                    }
                    Ok(n) => {
                        self.buf.extend_from_slice(&self.chunk[..n]);
                        last_progress = Instant::now();
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                    Err(e) => return Err(lost(e)),
                }
            }
            // At least a second, whatever time-out blocking calls were given.
            let patience = self.timeout.max(Duration::from_secs(1));
            if last_progress.elapsed() > patience {
                return Err(ClientError::Disconnected(format!(
                    "the server took no data for {patience:?}"
                )));
            }
            // Wait up to WRITE_WAIT for room: a blocking write with a time-out.
            stream.set_nonblocking(false).map_err(lost)?;
            self.nonblocking = false;
        }
        Ok(())
    }

    /// Read one server frame, waiting until `deadline` (None: only what is already available).
    fn read_server_frame(&mut self, deadline: Option<Instant>) -> Result<Option<ServerFrame>> {
        // Adaptive: spin only while replies have been coming back within the spin window.
        let spin_until = (deadline.is_some() && self.wait_estimate < self.spin)
            .then(|| Instant::now() + self.spin);
        loop {
            match try_decode::<ServerFrame>(&self.buf) {
                Ok(Some((frame, used))) => {
                    self.buf.drain(..used);
                    simx_protocol::shrink_after_burst(&mut self.buf);
                    return Ok(Some(frame));
                }
                Ok(None) => {}
                Err(e) => return Err(ClientError::Protocol(e.to_string())),
            }
            let stream = self
                .stream
                .as_mut()
                .ok_or_else(|| ClientError::Disconnected("not connected".into()))?;
            // Switch socket modes only when they change: each switch is a system call.
            let spinning = spin_until.is_some_and(|t| Instant::now() < t);
            let set = match deadline {
                _ if spinning => {
                    if self.nonblocking {
                        Ok(())
                    } else {
                        self.nonblocking = true;
                        stream.set_nonblocking(true)
                    }
                }
                None if !self.nonblocking => {
                    self.nonblocking = true;
                    stream.set_nonblocking(true)
                }
                None => Ok(()),
                Some(d) => {
                    let left = d.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        return Ok(None);
                    }
                    let mut r = Ok(());
                    if self.nonblocking {
                        self.nonblocking = false;
                        r = stream.set_nonblocking(false);
                    }
                    // The time-out only needs resetting when it would fire too late or far too early.
                    let want = left.max(Duration::from_millis(1));
                    if r.is_ok() && self.read_timeout.is_none_or(|t| t > want || t < want / 2) {
                        self.read_timeout = Some(want);
                        r = stream.set_read_timeout(Some(want));
                    }
                    r
                }
            };
            set.map_err(|e| ClientError::Disconnected(e.to_string()))?;
            match stream.read(&mut self.chunk) {
                Ok(0) => {
                    return Err(ClientError::Disconnected(
                        "the server closed the connection".into(),
                    ))
                }
                Ok(n) => self.buf.extend_from_slice(&self.chunk[..n]),
                Err(e) if spinning && e.kind() == std::io::ErrorKind::WouldBlock => {
                    std::hint::spin_loop();
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    return Ok(None)
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(ClientError::Disconnected(e.to_string())),
            }
        }
    }

    fn mark_lost(&mut self, why: String) {
        tracing::warn!(reason = %why, "connection lost");
        self.lost = Some(why);
        if let Some(s) = self.stream.take() {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
    }

    /// Merge one server frame into the inbox. Returns the seq of a reply.
    fn absorb(&mut self, frame: ServerFrame) -> Option<u64> {
        match frame {
            ServerFrame::Reply(reply) => {
                let t = reply.header.sim_time_ms;
                self.last_header = Some(reply.header);
                if let Some(keys) = self.sent.remove(&reply.seq) {
                    if keys.len() != reply.results.len() {
                        self.mark_lost(format!(
                            "the server broke the protocol: {} results for the {} commands of request {}",
                            reply.results.len(),
                            keys.len(),
                            reply.seq
                        ));
                        return None;
                    }
                    for ((key, mode), result) in keys.into_iter().zip(reply.results) {
                        match mode {
                            WireMode::Discontinue => {
                                self.inbox.remove(&key);
                            }
                            _ => {
                                self.inbox.insert(
                                    key,
                                    Entry {
                                        result,
                                        sim_time_ms: t,
                                    },
                                );
                            }
                        }
                    }
                }
                for (call, result) in reply.streams {
                    self.inbox.insert(
                        call.key(),
                        Entry {
                            result,
                            sim_time_ms: t,
                        },
                    );
                }
                Some(reply.seq)
            }
            ServerFrame::Fatal { reason } => {
                self.mark_lost(format!("the server closed the connection: {reason}"));
                None
            }
            ServerFrame::Shutdown => {
                self.mark_lost("the server is shutting down".into());
                None
            }
            other => {
                self.mark_lost(format!("unexpected frame {other:?}"));
                None
            }
        }
    }

    /// Send the outbox (possibly empty) as requests of at most
    /// [`MAX_COMMANDS_PER_REQUEST`] calls and [`MAX_BATCH_BYTES`] (one
    /// request unless the outbox is larger); returns the seq of the last.
    fn send_outbox(&mut self) -> Result<u64> {
        if self.lost.is_some() {
            return Err(ClientError::Disconnected(
                self.lost.clone().unwrap_or_default(),
            ));
        }
        for commands in self
            .outbox
            .take_batches(MAX_COMMANDS_PER_REQUEST, MAX_BATCH_BYTES)
        {
            self.seq += 1;
            let seq = self.seq;
            self.streaming |= commands.iter().any(|c| c.mode == WireMode::Stream);
            self.sent.insert(
                seq,
                commands.iter().map(|c| (c.call.key(), c.mode)).collect(),
            );
            self.last_send = Instant::now();
            if let Err(e) = self.send_frame(&ClientFrame::Request(Request { seq, commands })) {
                self.mark_lost(e.to_string());
                return Err(e);
            }
        }
        Ok(self.seq)
    }

    /// What V-REP's communication thread would have done by now: take in
    /// the replies that have arrived, and, a cycle after the previous send,
    /// send what is queued (or an empty message while streams are active).
    fn pump(&mut self) -> Result<()> {
        if !self.connected() {
            return Ok(());
        }
        // Like the communication thread, look at the socket once per cycle:
        // a control loop's buffer reads between two blocking calls then cost
        // no system calls.
        if self.last_poll.elapsed() < self.cycle {
            return Ok(());
        }
        self.last_poll = Instant::now();
        while let Some(frame) = self.read_server_frame(None).inspect_err(|e| {
            self.mark_lost(e.to_string());
        })? {
            self.absorb(frame);
        }
        let due = self.last_send.elapsed() >= self.cycle;
        if due && !self.paused && (!self.outbox.is_empty() || self.streaming) {
            self.send_outbox()?;
        }
        Ok(())
    }

    /// Send the outbox and wait for its reply. Ok(false) on time-out.
    fn flush(&mut self, wait: bool) -> Result<bool> {
        if !wait {
            return self.pump().map(|_| true);
        }
        let seq = self.send_outbox()?;
        let sent_at = Instant::now();
        let deadline = sent_at + self.timeout;
        loop {
            let frame = match self.read_server_frame(Some(deadline)) {
                Ok(Some(f)) => f,
                Ok(None) => return Ok(false),
                Err(e) => {
                    self.mark_lost(e.to_string());
                    return Err(e);
                }
            };
            let got = self.absorb(frame);
            if self.lost.is_some() {
                return Err(ClientError::Disconnected(
                    self.lost.clone().unwrap_or_default(),
                ));
            }
            if got == Some(seq) {
                self.last_poll = Instant::now();
                self.wait_estimate = (self.wait_estimate * 3 + sent_at.elapsed()) / 4;
                return Ok(true);
            }
        }
    }

    fn lookup(&mut self, key: &CallKey, take: bool) -> (ReturnCode, Option<Value>) {
        let entry = if take {
            self.inbox.remove(key)
        } else {
            self.inbox.get(key).cloned()
        };
        match entry {
            None => (ReturnCode::NOVALUE, None),
            Some(e) => {
                self.last_cmd_time_ms = e.sim_time_ms;
                match e.result {
                    CallResult::Ok(v) => (ReturnCode::OK, Some(v)),
                    CallResult::Err(msg) => {
                        tracing::debug!(error = %msg, "remote error");
                        (ReturnCode::REMOTE_ERROR, None)
                    }
                }
            }
        }
    }

    fn remote_error_text(&self, call: &Call) -> Option<String> {
        match self.inbox.get(&call.key()) {
            Some(Entry {
                result: CallResult::Err(msg),
                ..
            }) => Some(msg.clone()),
            _ => None,
        }
    }

    fn call(&mut self, call: Call, mode: OpMode) -> (ReturnCode, Option<Value>) {
        if self.stream.is_none() && !matches!(mode, OpMode::Buffer | OpMode::Remove) {
            // Closed by `finish`: not connected. Lost (whoever noticed it
            // first, this call or the communication thread): a local error.
            let code = if self.finished {
                ReturnCode::INITIALIZE_ERROR.with(ReturnCode::LOCAL_ERROR)
            } else {
                ReturnCode::LOCAL_ERROR
            };
            return (code, None);
        }
        let key = call.key();
        if matches!(mode, OpMode::Buffer | OpMode::Remove) && self.pump().is_err() {
            return (ReturnCode::LOCAL_ERROR, None);
        }
        let wire = match mode {
            OpMode::Buffer => return self.lookup(&key, false),
            OpMode::Remove => {
                return match self.inbox.remove(&key) {
                    Some(_) => (ReturnCode::OK, None),
                    None => (ReturnCode::NOVALUE, None),
                }
            }
            OpMode::Oneshot | OpMode::OneshotWait => WireMode::Once,
            OpMode::Streaming => WireMode::Stream,
            OpMode::Discontinue => WireMode::Discontinue,
        };
        let command = Command { call, mode: wire };
        let bytes = command.encoded_len_bound();
        if bytes > MAX_BATCH_BYTES {
            // It could never be sent: refuse it here rather than lose the connection over it.
            tracing::warn!(bytes, "a call larger than a frame is refused");
            return (ReturnCode::LOCAL_ERROR, None);
        }
        self.outbox.push(command);
        if mode == OpMode::OneshotWait {
            return match self.flush(true) {
                Ok(true) => self.lookup(&key, true),
                Ok(false) => (ReturnCode::TIMEOUT.with(ReturnCode::NOVALUE), None),
                Err(_) => (ReturnCode::LOCAL_ERROR, None),
            };
        }
        if !self.paused && self.flush(false).is_err() {
            return (ReturnCode::LOCAL_ERROR, None);
        }
        if mode == OpMode::Discontinue {
            self.inbox.remove(&key);
            return (ReturnCode::OK, None);
        }
        self.lookup(&key, false)
    }

    fn pause_communication(&mut self, pause: bool) -> ReturnCode {
        self.paused = pause;
        if !pause && self.flush(false).is_err() {
            return ReturnCode::LOCAL_ERROR;
        }
        ReturnCode::OK
    }
}

impl Simx {
    /// `simxGetObjectHandle`.
    pub fn get_object_handle(&mut self, name: &str, mode: OpMode) -> (ReturnCode, i32) {
        match self.call(Call::GetObjectHandle { name: name.into() }, mode) {
            (rc, Some(Value::Handle(h))) => (rc, h),
            (rc, _) => (wrong_kind(rc, mode), 0),
        }
    }

    fn vec3(&mut self, call: Call, mode: OpMode) -> (ReturnCode, [f64; 3]) {
        match self.call(call, mode) {
            (rc, Some(Value::Vec3(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), [0.0; 3]),
        }
    }

    /// `simxGetObjectPosition`, metres, relative to `relative_to` (−1: world).
    pub fn get_object_position(
        &mut self,
        object: i32,
        relative_to: i32,
        mode: OpMode,
    ) -> (ReturnCode, [f64; 3]) {
        self.vec3(
            Call::GetObjectPosition {
                object,
                relative_to,
            },
            mode,
        )
    }

    /// `simxGetObjectOrientation`: V-REP Euler angles α, β, γ, radians.
    pub fn get_object_orientation(
        &mut self,
        object: i32,
        relative_to: i32,
        mode: OpMode,
    ) -> (ReturnCode, [f64; 3]) {
        self.vec3(
            Call::GetObjectOrientation {
                object,
                relative_to,
            },
            mode,
        )
    }

    /// `simxSetJointTargetVelocity`, rad/s.
    pub fn set_joint_target_velocity(
        &mut self,
        joint: i32,
        velocity: f64,
        mode: OpMode,
    ) -> ReturnCode {
        self.call(Call::SetJointTargetVelocity { joint, velocity }, mode)
            .0
    }

    /// `simxGetJointPosition`, radians.
    pub fn get_joint_position(&mut self, joint: i32, mode: OpMode) -> (ReturnCode, f64) {
        match self.call(Call::GetJointPosition { joint }, mode) {
            (rc, Some(Value::Float(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), 0.0),
        }
    }

    /// `simxReadVisionSensor`: detection state, all auxiliary values as one
    /// flat list, and the size of each packet (MATLAB's `auxData`, `auxPacketInfo`).
    pub fn read_vision_sensor(
        &mut self,
        sensor: i32,
        mode: OpMode,
    ) -> (ReturnCode, bool, Vec<f32>, Vec<i32>) {
        match self.call(Call::ReadVisionSensor { sensor }, mode) {
            (rc, Some(Value::Vision { detection, packets })) => {
                let sizes = packets.iter().map(|p| p.len() as i32).collect();
                (rc, detection, packets.concat(), sizes)
            }
            (rc, _) => (wrong_kind(rc, mode), false, Vec::new(), Vec::new()),
        }
    }

    /// A typed scan of the Hokuyo `sensor` belongs to.
    pub fn read_hokuyo(&mut self, sensor: i32, mode: OpMode) -> (ReturnCode, Option<HokuyoScan>) {
        match self.call(Call::ReadHokuyo { sensor }, mode) {
            (rc, Some(Value::Hokuyo(s))) => (rc, Some(s)),
            (rc, _) => (wrong_kind(rc, mode), None),
        }
    }

    /// `simxGetIntegerSignal`.
    pub fn get_integer_signal(&mut self, name: &str, mode: OpMode) -> (ReturnCode, i32) {
        match self.call(
            Call::GetSignal {
                kind: SignalKind::Integer,
                name: name.into(),
            },
            mode,
        ) {
            (rc, Some(Value::Int(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), 0),
        }
    }

    /// `simxSetIntegerSignal`.
    pub fn set_integer_signal(&mut self, name: &str, value: i32, mode: OpMode) -> ReturnCode {
        self.call(
            Call::SetSignal {
                name: name.into(),
                value: SignalValue::Integer(value),
            },
            mode,
        )
        .0
    }

    /// `simxClearIntegerSignal`.
    pub fn clear_integer_signal(&mut self, name: &str, mode: OpMode) -> ReturnCode {
        self.call(
            Call::ClearSignal {
                kind: SignalKind::Integer,
                name: name.into(),
            },
            mode,
        )
        .0
    }

    /// `simxGetFloatSignal`.
    pub fn get_float_signal(&mut self, name: &str, mode: OpMode) -> (ReturnCode, f64) {
        match self.call(
            Call::GetSignal {
                kind: SignalKind::Float,
                name: name.into(),
            },
            mode,
        ) {
            (rc, Some(Value::Float(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), 0.0),
        }
    }

    /// `simxSetFloatSignal`.
    pub fn set_float_signal(&mut self, name: &str, value: f64, mode: OpMode) -> ReturnCode {
        self.call(
            Call::SetSignal {
                name: name.into(),
                value: SignalValue::Float(value),
            },
            mode,
        )
        .0
    }

    /// `simxClearFloatSignal`.
    pub fn clear_float_signal(&mut self, name: &str, mode: OpMode) -> ReturnCode {
        self.call(
            Call::ClearSignal {
                kind: SignalKind::Float,
                name: name.into(),
            },
            mode,
        )
        .0
    }

    /// `simxGetStringSignal`.
    pub fn get_string_signal(&mut self, name: &str, mode: OpMode) -> (ReturnCode, Vec<u8>) {
        match self.call(
            Call::GetSignal {
                kind: SignalKind::String,
                name: name.into(),
            },
            mode,
        ) {
            (rc, Some(Value::Bytes(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), Vec::new()),
        }
    }

    /// `simxSetStringSignal`.
    pub fn set_string_signal(&mut self, name: &str, value: &[u8], mode: OpMode) -> ReturnCode {
        self.call(
            Call::SetSignal {
                name: name.into(),
                value: SignalValue::String(value.to_vec()),
            },
            mode,
        )
        .0
    }

    /// `simxClearStringSignal`.
    pub fn clear_string_signal(&mut self, name: &str, mode: OpMode) -> ReturnCode {
        self.call(
            Call::ClearSignal {
                kind: SignalKind::String,
                name: name.into(),
            },
            mode,
        )
        .0
    }

    /// `simxStartSimulation`.
    pub fn start_simulation(&mut self, mode: OpMode) -> ReturnCode {
        self.call(Call::StartSimulation, mode).0
    }

    /// `simxPauseSimulation`.
    pub fn pause_simulation(&mut self, mode: OpMode) -> ReturnCode {
        self.call(Call::PauseSimulation, mode).0
    }

    /// `simxStopSimulation`: the scene returns to its initial state.
    pub fn stop_simulation(&mut self, mode: OpMode) -> ReturnCode {
        self.call(Call::StopSimulation, mode).0
    }

    /// `simxSynchronous` (blocking).
    pub fn synchronous(&mut self, enable: bool) -> ReturnCode {
        self.call(Call::Synchronous { enable }, OpMode::OneshotWait)
            .0
    }

    /// `simxSynchronousTrigger` (blocking): returns once the step it enabled has run.
    pub fn synchronous_trigger(&mut self) -> ReturnCode {
        self.call(Call::SynchronousTrigger, OpMode::OneshotWait).0
    }

    /// `simxGetPingTime`: one blocking round trip, and its duration in milliseconds.
    pub fn get_ping_time(&mut self) -> (ReturnCode, f64) {
        let t = Instant::now();
        let rc = self.call(Call::Ping, OpMode::OneshotWait).0;
        (rc, t.elapsed().as_secs_f64() * 1000.0)
    }

    /// The world digest after the latest step.
    pub fn get_digest(&mut self, mode: OpMode) -> (ReturnCode, u64, u64) {
        match self.call(Call::GetDigest, mode) {
            (rc, Some(Value::Digest { step, digest })) => (rc, step, digest),
            (rc, _) => (wrong_kind(rc, mode), 0, 0),
        }
    }

    /// The robot's contact count (blocking).
    pub fn get_collision_count(&mut self, robot: i32) -> (ReturnCode, i32) {
        match self.call(Call::GetCollisionCount { robot }, OpMode::OneshotWait) {
            (rc, Some(Value::Int(n))) => (rc, n),
            (rc, _) => (wrong_kind(rc, OpMode::OneshotWait), 0),
        }
    }

    /// Claim a robot's joints for this client (blocking).
    pub fn claim_robot(&mut self, robot: i32) -> ReturnCode {
        self.call(Call::ClaimRobot { robot }, OpMode::OneshotWait).0
    }

    /// Release a claim (blocking).
    pub fn release_robot(&mut self, robot: i32) -> ReturnCode {
        self.call(Call::ReleaseRobot { robot }, OpMode::OneshotWait)
            .0
    }
}

impl Drop for Simx {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The code of a typed call in `mode` whose value is missing or of another
/// kind than the call returns: unchanged if it already says why, or if the
/// mode returns no value (discontinue, remove); if the server said "ok",
/// its reply broke the protocol: V-REP's local-error bit.
fn wrong_kind(rc: ReturnCode, mode: OpMode) -> ReturnCode {
    if rc.is_ok() && !matches!(mode, OpMode::Discontinue | OpMode::Remove) {
        ReturnCode::LOCAL_ERROR
    } else {
        rc
    }
}
