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
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use simx_protocol::{
    Call, ClientFrame, HokuyoScan, OpMode, ReplyHeader, ReturnCode, ServerFrame, SignalKind,
    SignalValue, Value, PROTOCOL_NAME, PROTOCOL_VERSION,
};

use crate::error::{ClientError, Result};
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
