//! A blocking client whose methods mirror MATLAB's `remApi` (`simxGetObjectPosition`…).
//!
//! As in V-REP, the inbox and the operation modes live on this side:
//! `oneshot` sends and returns the previous reply for the same call (or
//! `novalue`), `oneshot_wait` sends and waits, `streaming` asks the server to
//! send the value again after every step, `buffer` reads the latest value
//! with no traffic, `discontinue` stops a stream and `remove` drops a value.
//! Replies are read whenever the client waits for one, and every reply
//! carries the stream values of the latest step. The server answers
//! `synchronous_trigger` only once its step has run, with that step's
//! stream values, so buffer reads are post-step as soon as the trigger
//! returns. (In V-REP the trigger returns before its step, hence the TRS
//! habit of a `simxGetPingTime` after it; here that ping costs a round
//! trip and changes nothing, so ported code may keep it.)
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
//!
//! A call that fails returns V-REP's code, and the reason is kept:
//! [`Simx::last_failure`] (any call, blocking or not), [`Simx::remote_error_text`]
//! (one call's remote error), and [`trs::vrchk`](crate::trs::vrchk), which
//! puts the reason in its error.

use std::collections::BTreeMap;
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use simx_protocol::{
    Call, ClientFrame, OpMode, ReplyHeader, ReturnCode, ServerFrame, Value, PROTOCOL_NAME,
    PROTOCOL_VERSION,
};

use crate::error::{ClientError, Result};
#[cfg(doc)]
use crate::failure::remapi_name;
use crate::failure::CallFailure;
use crate::link::{CommThread, Link, READ_CHUNK, WRITE_WAIT};
use crate::outbox::Outbox;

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

/// Default communication cycle: V-REP's default `commThreadCycleInMs` of 5 ms.
pub const DEFAULT_CYCLE: Duration = Duration::from_millis(5);

/// Default spin of blocking calls before they sleep (see [`Simx::set_spin`]).
pub const DEFAULT_SPIN: Duration = Duration::from_micros(100);

impl Simx {
    /// `simxStart(address, port, waitUntilConnected, doNotReconnectOnceDisconnected,
    /// timeOutInMs, commThreadCycleInMs)`: connect to `addr` and shake hands.
    ///
    /// `addr` is `"ip:port"` or `"host:port"` in one string, such as
    /// `"127.0.0.1:19998"`: the native port of `simx-server` (`--port`,
    /// default 19998), not V-REP's 19997, which the server keeps for
    /// unmodified legacy clients. With `wait_until_connected`, attempts are
    /// retried every 100 ms until `timeout` has passed; `timeout` is also
    /// the time-out of every blocking call (V-REP's `timeOutInMs`, as a
    /// [`Duration`]). `client_name` is shown in the server's log. The
    /// connection never reconnects once lost (V-REP's
    /// `doNotReconnectOnceDisconnected = true`); the communication cycle
    /// is 5 ms, [`Simx::set_cycle`] changes it. Unlike `simxStart`, which
    /// returns −1, a failure says why: no server, or a refused handshake.
    ///
    /// ```no_run
    /// use std::time::Duration;
    /// use simx_client::Simx;
    ///
    /// let mut simx = Simx::start("127.0.0.1:19998", true, Duration::from_secs(5), "my-port")?;
    /// println!("connected to scene {}, step {} s", simx.scene_name(), simx.time_step());
    /// simx.finish();
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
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
            last_failure: None,
            pending_trigger: None,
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

    /// Poll the socket for up to `spin` before sleeping in a blocking call
    /// (no remApi counterpart: V-REP's client always sleeps).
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

    /// The server's id for this connection (remApi's `simxStart` returns a
    /// client id too, but ids here are the server's, shown in its log).
    pub fn client_id(&self) -> u32 {
        self.client_id
    }

    /// The scene the server runs (no remApi counterpart; sent in the handshake).
    pub fn scene_name(&self) -> &str {
        &self.scene
    }

    /// The server's simulation time step, seconds (V-REP's
    /// `simxGetFloatingParameter(sim_floatparam_simulation_time_step)`).
    pub fn time_step(&self) -> f64 {
        self.time_step
    }

    /// The server address `simxStart` connected to.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `simxGetConnectionId`: 1 while connected, −1 once the connection is
    /// lost, so a TRS loop's `if simxGetConnectionId(id) == -1` ports as is.
    pub fn get_connection_id(&self) -> i32 {
        if self.link().connected() {
            1
        } else {
            -1
        }
    }

    /// Why the connection was lost, if it was (no remApi counterpart: V-REP
    /// only says −1 from `simxGetConnectionId`).
    pub fn lost_reason(&self) -> Option<String> {
        self.link().lost.clone()
    }

    /// `simxStart`'s `commThreadCycleInMs`: how long non-waiting calls may
    /// be held to go out together (see the module docs). Zero sends every
    /// call at once.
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

    /// The server's reason for the latest remote error (code 8) of `call`:
    /// the one in the inbox (a non-blocking call's), else the one a
    /// blocking call of the same kind, object and name returned last.
    /// simx's own addition: V-REP keeps no text.
    ///
    /// ```no_run
    /// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
    /// use simx_client::{Call, OpMode, ReturnCode};
    ///
    /// let (rc, _) = simx.get_object_handle("youbot_center", OpMode::OneshotWait);
    /// assert_eq!(rc, ReturnCode::REMOTE_ERROR);
    /// let call = Call::GetObjectHandle { name: "youbot_center".into() };
    /// // Some("no object named \"youbot_center\"") (the name is youBot_center)
    /// println!("{:?}", simx.remote_error_text(&call));
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
    pub fn remote_error_text(&self, call: &Call) -> Option<String> {
        self.link().remote_error_text(call)
    }

    /// The latest failure any call on this connection returned, blocking or
    /// not: the remApi name of the call, its code, and the server's reason
    /// (code 8) or the client's (lost connection, time-out). simx's own
    /// addition: V-REP keeps no text.
    ///
    /// ```no_run
    /// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
    /// use simx_client::OpMode;
    ///
    /// if !simx.synchronous_trigger().is_ok() {
    ///     // "simxSynchronousTrigger returned 8: synchronous mode is not enabled
    ///     // for this client: call synchronous(true) first"
    ///     eprintln!("{}", simx.last_failure().unwrap());
    /// }
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
    pub fn last_failure(&self) -> Option<CallFailure> {
        self.link().last_failure.as_ref().map(|(_, f)| f.clone())
    }

    /// Run any call with a V-REP operation mode: what every remApi-style
    /// method wraps (the remApi function of each [`Call`] is
    /// [`remapi_name`]); for calls without a typed method.
    pub fn call(&mut self, call: Call, mode: OpMode) -> (ReturnCode, Option<Value>) {
        let (rc, value) = self.link().call(call, mode);
        (forget_failure_if_ok(rc), value)
    }

    /// No remApi counterpart (simx's own): [`Simx::synchronous_trigger`]
    /// in two halves. This one sends the trigger, with everything queued,
    /// and returns at once, so that the program can work while the server
    /// steps; [`Simx::await_synchronous_trigger`] then waits for the step.
    /// The pair gives the same replies, streams and return code as one
    /// `synchronous_trigger`. A second send before the await is a local
    /// error, and so is an await with nothing sent.
    pub fn send_synchronous_trigger(&mut self) -> ReturnCode {
        forget_failure_if_ok(self.link().send_trigger())
    }

    /// The second half of [`Simx::send_synchronous_trigger`]: wait for the
    /// step (up to the connection's time-out).
    pub fn await_synchronous_trigger(&mut self) -> ReturnCode {
        forget_failure_if_ok(self.link().await_trigger())
    }

    /// `simxPauseCommunication`: while paused, nothing is sent and calls
    /// collect in one message; after resuming they go out together (at the
    /// next cycle or blocking call, see the module docs), so they take
    /// effect in the same step.
    ///
    /// ```no_run
    /// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
    /// # let wheels = [3, 4, 5, 6];
    /// use simx_client::OpMode;
    ///
    /// simx.pause_communication(true);
    /// for w in wheels {
    ///     simx.set_joint_target_velocity(w, 2.0, OpMode::Oneshot);
    /// }
    /// simx.pause_communication(false);
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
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

/// `rc`, after forgetting this thread's last failure if `rc` is OK: a
/// later failure that records no reason must not show this one's.
fn forget_failure_if_ok(rc: ReturnCode) -> ReturnCode {
    if rc == ReturnCode::OK {
        crate::failure::clear_on_this_thread();
    }
    rc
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
pub(crate) fn wrong_kind(rc: ReturnCode, mode: OpMode) -> ReturnCode {
    if rc.is_ok() && !matches!(mode, OpMode::Discontinue | OpMode::Remove) {
        ReturnCode::LOCAL_ERROR
    } else {
        rc
    }
}
