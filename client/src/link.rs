//! The connection behind a [`Simx`](crate::Simx): its socket, outbox,
//! inbox and timing ([`Link`]), and its communication thread
//! ([`CommThread`]), as described in [`crate::remote`].

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, TryLockError, Weak};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use simx_protocol::{
    encode_frame, try_decode, Call, CallKey, CallResult, ClientFrame, Command, OpMode, ReplyHeader,
    Request, ReturnCode, ServerFrame, Value, WireMode, MAX_COMMANDS_PER_REQUEST, REQUEST_OVERHEAD,
};

use crate::error::{ClientError, Result};
use crate::failure::{record_on_this_thread, remapi_name, CallFailure};
use crate::outbox::Outbox;
use crate::remote::DEFAULT_CYCLE;

/// One entry of the inbox: the latest reply for a call.
#[derive(Debug, Clone)]
pub(crate) struct Entry {
    pub(crate) result: CallResult,
    pub(crate) sim_time_ms: u64,
}

/// The communication thread of one [`Simx`] (see the module docs).
#[derive(Debug)]
pub(crate) struct CommThread {
    pub(crate) stop: Arc<AtomicBool>,
    pub(crate) handle: JoinHandle<()>,
}

/// The state of a connection: socket, outbox, inbox, timing.
#[derive(Debug)]
pub(crate) struct Link {
    pub(crate) stream: Option<TcpStream>,
    pub(crate) buf: Vec<u8>,
    pub(crate) timeout: Duration,
    pub(crate) seq: u64,
    pub(crate) outbox: Outbox,
    pub(crate) paused: bool,
    pub(crate) sent: BTreeMap<u64, Vec<(CallKey, WireMode)>>,
    pub(crate) inbox: BTreeMap<CallKey, Entry>,
    pub(crate) last_header: Option<ReplyHeader>,
    pub(crate) last_cmd_time_ms: u64,
    pub(crate) lost: Option<String>,
    /// Closed by `finish` (rather than lost).
    pub(crate) finished: bool,
    pub(crate) nonblocking: bool,
    pub(crate) read_timeout: Option<Duration>,
    pub(crate) spin: Duration,
    /// Moving average of how long blocking calls waited for their reply.
    pub(crate) wait_estimate: Duration,
    /// Start of the latest send, for the communication cycle.
    pub(crate) last_send: Instant,
    /// Latest look at the socket for replies that arrived unasked.
    pub(crate) last_poll: Instant,
    /// Communication cycle (V-REP's `commThreadCycleInMs`).
    pub(crate) cycle: Duration,
    /// Whether any stream was ever asked for (then empty messages fetch fresh values).
    pub(crate) streaming: bool,
    /// Read buffer, allocated once (a fresh zeroed array per read shows in profiles).
    pub(crate) chunk: Box<[u8]>,
    /// The latest failure a call returned, and the call's key.
    pub(crate) last_failure: Option<(CallKey, CallFailure)>,
    /// A trigger sent by [`Link::send_trigger`] whose step is not yet
    /// awaited: its request and when it left.
    pub(crate) pending_trigger: Option<(u64, Instant)>,
}

/// Bytes asked of the socket per read.
pub(crate) const READ_CHUNK: usize = 64 * 1024;

/// Most bytes of commands in one request (by their size bounds), so that
/// every request fits in a frame.
pub(crate) const MAX_BATCH_BYTES: usize = simx_protocol::MAX_FRAME_LEN as usize - REQUEST_OVERHEAD;

/// Longest a blocking write waits for room in the socket before the
/// writer looks for incoming data.
pub(crate) const WRITE_WAIT: Duration = Duration::from_millis(1);

impl CommThread {
    /// Pump `link` once per cycle until stopped or the connection is gone.
    pub(crate) fn spawn(link: Weak<Mutex<Link>>) -> std::io::Result<CommThread> {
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

    pub(crate) fn stop(self) {
        self.stop.store(true, Ordering::Release);
        self.handle.thread().unpark();
        let _ = self.handle.join();
    }
}

impl Link {
    pub(crate) fn connected(&self) -> bool {
        self.stream.is_some() && self.lost.is_none()
    }

    pub(crate) fn finish(&mut self) {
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
    pub(crate) fn send_frame(&mut self, frame: &ClientFrame) -> Result<()> {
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
    pub(crate) fn read_server_frame(
        &mut self,
        deadline: Option<Instant>,
    ) -> Result<Option<ServerFrame>> {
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

    pub(crate) fn mark_lost(&mut self, why: String) {
        tracing::warn!(reason = %why, "connection lost");
        self.lost = Some(why);
        if let Some(s) = self.stream.take() {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
    }

    /// Merge one server frame into the inbox. Returns the seq of a reply.
    pub(crate) fn absorb(&mut self, frame: ServerFrame) -> Option<u64> {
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
    pub(crate) fn send_outbox(&mut self) -> Result<u64> {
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
    pub(crate) fn pump(&mut self) -> Result<()> {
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
    pub(crate) fn flush(&mut self, wait: bool) -> Result<bool> {
        if !wait {
            return self.pump().map(|_| true);
        }
        let seq = self.send_outbox()?;
        self.await_reply(seq, Instant::now())
    }

    /// Wait for the reply to request `seq`, sent at `sent_at`; it may have
    /// come in already (taken by a pump in between). Ok(false) on time-out.
    pub(crate) fn await_reply(&mut self, seq: u64, sent_at: Instant) -> Result<bool> {
        let deadline = sent_at + self.timeout;
        while self.sent.contains_key(&seq) {
            let frame = match self.read_server_frame(Some(deadline)) {
                Ok(Some(f)) => f,
                Ok(None) => return Ok(false),
                Err(e) => {
                    self.mark_lost(e.to_string());
                    return Err(e);
                }
            };
            self.absorb(frame);
            if self.lost.is_some() {
                return Err(ClientError::Disconnected(
                    self.lost.clone().unwrap_or_default(),
                ));
            }
        }
        self.last_poll = Instant::now();
        self.wait_estimate = (self.wait_estimate * 3 + sent_at.elapsed()) / 4;
        Ok(true)
    }

    /// Note a failure of `call` (on this connection and this thread) and return its code.
    fn fail(
        &mut self,
        key: CallKey,
        call: &'static str,
        code: ReturnCode,
        reason: String,
    ) -> (ReturnCode, Option<Value>) {
        tracing::debug!(call, code = code.0, %reason, "call failed");
        let failure = CallFailure { call, code, reason };
        record_on_this_thread(&failure);
        self.last_failure = Some((key, failure));
        (code, None)
    }

    /// Why the connection cannot be used (for a local error's reason).
    fn unusable_reason(&self) -> String {
        match &self.lost {
            Some(why) if self.finished => format!("the connection was closed ({why})"),
            Some(why) => format!("connection lost: {why}"),
            None => "not connected".into(),
        }
    }

    pub(crate) fn lookup(
        &mut self,
        key: &CallKey,
        take: bool,
        call: &'static str,
    ) -> (ReturnCode, Option<Value>) {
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
                        self.fail(key.clone(), call, ReturnCode::REMOTE_ERROR, msg)
                    }
                }
            }
        }
    }

    /// The remote error for `call` in the inbox, or else the one a
    /// blocking call took out of it, if it was the latest failure.
    pub(crate) fn remote_error_text(&self, call: &Call) -> Option<String> {
        let key = call.key();
        match self.inbox.get(&key) {
            Some(Entry {
                result: CallResult::Err(msg),
                ..
            }) => Some(msg.clone()),
            Some(_) => None,
            None => self
                .last_failure
                .as_ref()
                .filter(|(k, f)| *k == key && f.code == ReturnCode::REMOTE_ERROR)
                .map(|(_, f)| f.reason.clone()),
        }
    }

    pub(crate) fn call(&mut self, call: Call, mode: OpMode) -> (ReturnCode, Option<Value>) {
        let name = remapi_name(&call);
        let key = call.key();
        if self.stream.is_none() && !matches!(mode, OpMode::Buffer | OpMode::Remove) {
            return self.fail_unconnected(key, name);
        }
        if matches!(mode, OpMode::Buffer | OpMode::Remove) && self.pump().is_err() {
            let reason = self.unusable_reason();
            return self.fail(key, name, ReturnCode::LOCAL_ERROR, reason);
        }
        let wire = match mode {
            OpMode::Buffer => return self.lookup(&key, false, name),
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
        self.send_call(Command { call, mode: wire }, mode, key, name)
    }

    /// Queue `command` (made in `mode`) and send it as the mode says.
    fn send_call(
        &mut self,
        command: Command,
        mode: OpMode,
        key: CallKey,
        name: &'static str,
    ) -> (ReturnCode, Option<Value>) {
        let bytes = command.encoded_len_bound();
        if bytes > MAX_BATCH_BYTES {
            // It could never be sent: refuse it here rather than lose the connection over it.
            let reason = format!(
                "the call takes {bytes} bytes, more than a frame holds ({MAX_BATCH_BYTES})"
            );
            return self.fail(key, name, ReturnCode::LOCAL_ERROR, reason);
        }
        self.outbox.push(command);
        if mode == OpMode::OneshotWait {
            let waited = self.flush(true);
            return self.waited_result(key, name, waited);
        }
        if !self.paused {
            if let Err(e) = self.flush(false) {
                return self.fail(key, name, ReturnCode::LOCAL_ERROR, e.to_string());
            }
        }
        if mode == OpMode::Discontinue {
            self.inbox.remove(&key);
            return (ReturnCode::OK, None);
        }
        self.lookup(&key, false, name)
    }

    /// Closed by `finish`: not connected. Lost (whoever noticed it first,
    /// this call or the communication thread): a local error.
    fn fail_unconnected(
        &mut self,
        key: CallKey,
        name: &'static str,
    ) -> (ReturnCode, Option<Value>) {
        let code = if self.finished {
            ReturnCode::INITIALIZE_ERROR.with(ReturnCode::LOCAL_ERROR)
        } else {
            ReturnCode::LOCAL_ERROR
        };
        let reason = self.unusable_reason();
        self.fail(key, name, code, reason)
    }

    /// The result of a blocking call once its wait for the reply ended.
    fn waited_result(
        &mut self,
        key: CallKey,
        name: &'static str,
        waited: Result<bool>,
    ) -> (ReturnCode, Option<Value>) {
        match waited {
            Ok(true) => self.lookup(&key, true, name),
            Ok(false) => {
                let reason = format!("no reply within the time-out ({:?})", self.timeout);
                let code = ReturnCode::TIMEOUT.with(ReturnCode::NOVALUE);
                self.fail(key, name, code, reason)
            }
            Err(e) => self.fail(key, name, ReturnCode::LOCAL_ERROR, e.to_string()),
        }
    }

    /// The first half of a blocking `simxSynchronousTrigger`: send it (with
    /// everything queued) and return without waiting for the step.
    pub(crate) fn send_trigger(&mut self) -> ReturnCode {
        const NAME: &str = "simxSynchronousTrigger";
        let key = Call::SynchronousTrigger.key();
        if self.stream.is_none() {
            return self.fail_unconnected(key, NAME).0;
        }
        if self.pending_trigger.is_some() {
            let reason = "the trigger sent before has not been awaited".to_string();
            return self.fail(key, NAME, ReturnCode::LOCAL_ERROR, reason).0;
        }
        self.outbox.push(Command {
            call: Call::SynchronousTrigger,
            mode: WireMode::Once,
        });
        match self.send_outbox() {
            Ok(seq) => {
                self.pending_trigger = Some((seq, Instant::now()));
                ReturnCode::OK
            }
            Err(e) => {
                self.fail(key, NAME, ReturnCode::LOCAL_ERROR, e.to_string())
                    .0
            }
        }
    }

    /// The second half: wait for the step of the trigger [`Link::send_trigger`] sent.
    pub(crate) fn await_trigger(&mut self) -> ReturnCode {
        const NAME: &str = "simxSynchronousTrigger";
        let key = Call::SynchronousTrigger.key();
        let Some((seq, sent_at)) = self.pending_trigger.take() else {
            let reason = "no trigger was sent to await".to_string();
            return self.fail(key, NAME, ReturnCode::LOCAL_ERROR, reason).0;
        };
        let waited = self.await_reply(seq, sent_at);
        self.waited_result(key, NAME, waited).0
    }

    pub(crate) fn pause_communication(&mut self, pause: bool) -> ReturnCode {
        self.paused = pause;
        if !pause && self.flush(false).is_err() {
            return ReturnCode::LOCAL_ERROR;
        }
        ReturnCode::OK
    }
}
