//! The simulation task: the one owner of the [`World`].
//!
//! Connection tasks send [`SimMsg`]s over a channel and await a oneshot
//! reply; nothing else touches the world, so no lock is ever held across an
//! await. The task steps the world according to the pacing mode and the
//! lockstep barrier, executes every command of a request against the same
//! state, and attaches fresh stream values to replies. It runs on the same
//! runtime as the connections, so a lockstep round trip costs no thread
//! hand-over inside the server.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use simx_protocol::{
    Call, CallKey, CallResult, Command, HokuyoScan, Reply, ReplyHeader, Request, ServerFrame,
    Value, WireMode, MAX_COMMANDS_PER_REQUEST, MAX_NAME_LEN,
};
use simx_scenes::Scene;
use tokio::sync::mpsc::error::TryRecvError;
use tokio::sync::mpsc::UnboundedReceiver;
use tokio::sync::{oneshot, watch};
use tracing::{debug, info, warn};

use crate::error::{Error, Result};
use crate::record::{RecordEntry, Recorder, WorldCommand};
use crate::world::frames::{euler_of, position_of};
use crate::world::World;

/// How the simulation advances when no client is in synchronous mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// One step per time step of wall time, as V-REP's real-time mode.
    RealTime,
    /// Steps back to back, as fast as possible.
    Fast,
    /// A step only on a trigger.
    Sync,
}

/// When synchronous clients step the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SyncRule {
    /// When every synchronous client has triggered (a barrier).
    All,
    /// On any trigger (the legacy V-REP rule).
    Any,
}

/// Everything the simulation thread needs to start.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// The scene.
    pub scene: Arc<Scene>,
    /// World seed.
    pub seed: u64,
    /// Pacing without synchronous clients.
    pub pacing: Pacing,
    /// Lockstep rule.
    pub sync_rule: SyncRule,
    /// A synchronous client that has not triggered for this long while others
    /// wait at the barrier is dropped.
    pub client_timeout: Duration,
    /// Start with the simulation running (as if a client had called start).
    pub autostart: bool,
    /// The first step after a start waits until this many clients are
    /// synchronous, so that lockstep runs of several clients begin at the
    /// same step however late each one connects (0 or 1: no wait). Once the
    /// run has stepped, the barrier is over whoever is present.
    pub sync_clients: usize,
    /// Record applied commands to this file.
    pub record: Option<std::path::PathBuf>,
}

/// A message to the simulation thread.
#[derive(Debug)]
pub enum SimMsg {
    /// A client finished its handshake.
    Connect {
        /// Its id.
        client: u32,
        /// Its name.
        name: String,
        /// Set to true to make the connection task close the connection.
        kill: watch::Sender<bool>,
    },
    /// A request to execute.
    Request {
        /// Sender.
        client: u32,
        /// The request.
        request: Request,
        /// Where the answer goes.
        reply: oneshot::Sender<ServerFrame>,
    },
    /// A client left.
    Disconnect {
        /// Its id.
        client: u32,
    },
    /// Stop the thread, answering every pending call with a shutdown frame.
    Shutdown,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RunState {
    Stopped,
    Running,
    Paused,
}

struct Pending {
    seq: u64,
    trigger_index: usize,
    results: Vec<CallResult>,
    reply: oneshot::Sender<ServerFrame>,
}

struct ClientState {
    name: String,
    synchronous: bool,
    pending: Option<Pending>,
    /// The calls this client streams, by key (the order replies list them in).
    streams: BTreeMap<CallKey, Call>,
    streams_sent_step: Option<(u64, u64)>,
    last_activity: Instant,
    kill: watch::Sender<bool>,
}

/// The simulation state owned by the thread.
struct Sim {
    config: SimConfig,
    world: World,
    state: RunState,
    /// Incremented on every reset, so stream freshness survives step counts going back to 0.
    epoch: u64,
    /// Whether the run has stepped since the last start (see `SimConfig::sync_clients`).
    started_stepping: bool,
    clients: BTreeMap<u32, ClientState>,
    claims: BTreeMap<usize, u32>,
    digest: Option<u64>,
    recorder: Option<Recorder>,
    next_free_step: Instant,
}

/// Steps run back to back in fast mode before the task lets the connections run.
const FAST_BURST: Duration = Duration::from_millis(1);

/// Run the simulation until [`SimMsg::Shutdown`] or until every sender is gone.
pub async fn run_sim(config: SimConfig, mut rx: UnboundedReceiver<SimMsg>) -> Result<()> {
    let world = World::new(config.scene.clone(), config.seed);
    let recorder = match &config.record {
        Some(path) => Some(Recorder::create(path, &world)?),
        None => None,
    };
    let mut sim = Sim {
        state: if config.autostart {
            RunState::Running
        } else {
            RunState::Stopped
        },
        world,
        epoch: 0,
        started_stepping: false,
        clients: BTreeMap::new(),
        claims: BTreeMap::new(),
        digest: None,
        recorder,
        next_free_step: Instant::now(),
        config,
    };
    loop {
        if sim.free_running() && sim.config.pacing == Pacing::Fast {
            // Step in bursts, taking messages between steps, then yield to the connections.
            let burst_end = Instant::now() + FAST_BURST;
            while sim.free_running() && Instant::now() < burst_end {
                if sim.take_one(&mut rx) == Inbox::Closed {
                    sim.shutdown();
                    return Ok(());
                }
                sim.advance();
            }
            sim.flush_record_if_due();
            tokio::task::yield_now().await;
            continue;
        }
        let msg = match sim.next_deadline() {
            Some(deadline) => tokio::select! {
                m = rx.recv() => match m {
                    Some(m) => Some(m),
                    None => break,
                },
                _ = tokio::time::sleep_until(deadline.into()) => None,
            },
            None => match rx.recv().await {
                Some(m) => Some(m),
                None => break,
            },
        };
        match msg {
            Some(SimMsg::Shutdown) => break,
            Some(m) => sim.handle(m),
            None => {}
        }
        // Take whatever else has arrived before stepping, so that triggers
        // sent together are released by one step.
        loop {
            match sim.take_one(&mut rx) {
                Inbox::Handled => {}
                Inbox::Empty => break,
                Inbox::Closed => {
                    sim.shutdown();
                    return Ok(());
                }
            }
        }
        sim.advance();
        sim.flush_record_if_due();
    }
    sim.shutdown();
    Ok(())
}

/// What [`Sim::take_one`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Inbox {
    /// A message, now handled.
    Handled,
    /// Nothing waiting.
    Empty,
    /// A shutdown, or every sender gone.
    Closed,
}

impl Sim {
    /// Handle the next waiting message, if any, without waiting.
    fn take_one(&mut self, rx: &mut UnboundedReceiver<SimMsg>) -> Inbox {
        match rx.try_recv() {
            Ok(SimMsg::Shutdown) | Err(TryRecvError::Disconnected) => Inbox::Closed,
            Ok(m) => {
                self.handle(m);
                Inbox::Handled
            }
            Err(TryRecvError::Empty) => Inbox::Empty,
        }
    }

    fn any_synchronous(&self) -> bool {
        self.clients.values().any(|c| c.synchronous)
    }

    fn free_running(&self) -> bool {
        self.state == RunState::Running
            && !self.any_synchronous()
            && self.config.pacing != Pacing::Sync
    }

    fn next_deadline(&self) -> Option<Instant> {
        let record_flush = self.recorder.as_ref().and_then(Recorder::flush_due);
        let free_step = (self.free_running() && self.config.pacing == Pacing::RealTime)
            .then_some(self.next_free_step);
        let stall_check =
            self.clients.values().any(|c| c.pending.is_some()).then(|| {
                Instant::now() + Duration::from_millis(100).min(self.config.client_timeout)
            });
        [record_flush, free_step, stall_check]
            .into_iter()
            .flatten()
            .min()
    }

    fn handle(&mut self, msg: SimMsg) {
        match msg {
            SimMsg::Connect { client, name, kill } => {
                info!(client, %name, "client connected");
                self.clients.insert(
                    client,
                    ClientState {
                        name,
                        synchronous: false,
                        pending: None,
                        streams: BTreeMap::new(),
                        streams_sent_step: None,
                        last_activity: Instant::now(),
                        kill,
                    },
                );
            }
            SimMsg::Request {
                client,
                request,
                reply,
            } => self.request(client, request, reply),
            SimMsg::Disconnect { client } => self.remove_client(client, "disconnected"),
            SimMsg::Shutdown => {}
        }
    }

    fn remove_client(&mut self, client: u32, why: &str) {
        if let Some(c) = self.clients.remove(&client) {
            info!(client, name = %c.name, why, "client left");
            let _ = c.kill.send(true);
        }
        self.claims.retain(|_, owner| *owner != client);
    }

    fn request(&mut self, client: u32, request: Request, reply: oneshot::Sender<ServerFrame>) {
        let Some(state) = self.clients.get_mut(&client) else {
            let _ = reply.send(ServerFrame::Fatal {
                reason: "unknown client".into(),
            });
            return;
        };
        // Empty messages are the client library's keep-alive polls, not a sign of a live control loop.
        if !request.commands.is_empty() {
            state.last_activity = Instant::now();
        }
        if state.pending.is_some() {
            let _ = reply.send(ServerFrame::Fatal {
                reason: "a request arrived while a trigger was pending".into(),
            });
            return;
        }
        let mut results = Vec::with_capacity(request.commands.len());
        let mut trigger_index = None;
        let mut budget = REPLY_BUDGET;
        for (i, cmd) in request.commands.iter().enumerate() {
            if budget == 0 {
                // The reply is full: the rest of the request is refused, not run.
                results.push(CallResult::Err(reply_full()));
                continue;
            }
            let (res, trig) = self.execute(client, cmd);
            if trig {
                trigger_index = Some(i);
            }
            // Only getters return large values, so dropping one undoes nothing.
            results.push(charge(&mut budget, res));
        }
        if let Some(i) = trigger_index {
            // A later call of the same request (stop, pause, synchronous(false))
            // may have made the trigger's step impossible: say so now rather
            // than leave the reply waiting for a step that will not come.
            if let Err(why) = self.trigger(client) {
                results[i] = CallResult::Err(format!(
                    "a later call in the same request cancelled this trigger: {why}"
                ));
                trigger_index = None;
            }
        }
        if let Some(trigger_index) = trigger_index {
            if let Some(state) = self.clients.get_mut(&client) {
                state.pending = Some(Pending {
                    seq: request.seq,
                    trigger_index,
                    results,
                    reply,
                });
            }
        } else {
            let frame = self.make_reply(client, request.seq, results);
            let _ = reply.send(frame);
        }
    }

    /// Execute one command; the flag is true if it is an accepted trigger.
    fn execute(&mut self, client: u32, cmd: &Command) -> (CallResult, bool) {
        let name_len = cmd.call.name().len();
        if name_len > MAX_NAME_LEN {
            let why = format!("names are at most {MAX_NAME_LEN} bytes; this one has {name_len}");
            return (CallResult::Err(why), false);
        }
        match cmd.mode {
            WireMode::Discontinue => {
                if let Some(c) = self.clients.get_mut(&client) {
                    c.streams.remove(&cmd.call.key());
                }
                return (CallResult::Ok(Value::None), false);
            }
            WireMode::Stream => {
                if !cmd.call.is_streamable() {
                    return (
                        CallResult::Err(format!("{:?} cannot be streamed", cmd.call.key().kind)),
                        false,
                    );
                }
                if let Some(c) = self.clients.get_mut(&client) {
                    let key = cmd.call.key();
                    if !c.streams.contains_key(&key) && c.streams.len() >= MAX_STREAMS {
                        return (
                            CallResult::Err(format!(
                                "a client may stream at most {MAX_STREAMS} values: discontinue some first"
                            )),
                            false,
                        );
                    }
                    c.streams.insert(key, cmd.call.clone());
                }
            }
            WireMode::Once => {}
        }
        if matches!(cmd.call, Call::SynchronousTrigger) {
            return match self.trigger(client) {
                Ok(()) => (CallResult::Ok(Value::None), true),
                Err(e) => (CallResult::Err(e), false),
            };
        }
        match self.call(client, &cmd.call) {
            Ok(v) => (CallResult::Ok(v), false),
            Err(e) => (CallResult::Err(e.to_string()), false),
        }
    }

    fn trigger(&mut self, client: u32) -> std::result::Result<(), String> {
        let synchronous = self.clients.get(&client).is_some_and(|c| c.synchronous);
        if !synchronous {
            return Err(
                "synchronous mode is not enabled for this client: call synchronous(true) first"
                    .into(),
            );
        }
        match self.state {
            RunState::Running => Ok(()),
            RunState::Paused => Err("the simulation is paused".into()),
            RunState::Stopped => {
                Err("the simulation is not running: call start_simulation first".into())
            }
        }
    }

    fn apply(&mut self, client: u32, command: WorldCommand) -> Result<Value> {
        command.apply(&mut self.world)?;
        self.digest = None;
        if let Some(rec) = &mut self.recorder {
            rec.write(&RecordEntry::Apply {
                step: self.world.steps(),
                client,
                command,
            })?;
        }
        Ok(Value::None)
    }

    /// Refuse a signal set that would pass [`MAX_SIGNALS`] signals or
    /// [`MAX_SIGNAL_BYTES`] of names and string values in all. `value_len`
    /// is the new value's size in bytes (0 for numbers); `old_len` the size
    /// of the value it replaces, `None` for a new signal.
    fn check_signal_room(
        &self,
        name: &str,
        value_len: usize,
        old_len: Option<usize>,
    ) -> Result<()> {
        let s = &self.world.signals;
        if old_len.is_none() && s.len() >= MAX_SIGNALS {
            return Err(Error::Limit(format!(
                "the server holds at most {MAX_SIGNALS} signals: clear some first"
            )));
        }
        let after = match old_len {
            Some(old) => s.bytes() - old + value_len,
            None => s.bytes() + name.len() + value_len,
        };
        if after > MAX_SIGNAL_BYTES {
            return Err(Error::Limit(format!(
                "signals would take {after} bytes, more than the server's {MAX_SIGNAL_BYTES}: clear some first"
            )));
        }
        Ok(())
    }

    fn check_claim(&self, client: u32, handle: i32) -> Result<()> {
        if let Some(robot) = self.world.robot_of(handle)? {
            if let Some(&owner) = self.claims.get(&robot) {
                if owner != client {
                    return Err(Error::Claimed {
                        robot: self.world.scene().robots[robot].name.clone(),
                        owner,
                    });
                }
            }
        }
        Ok(())
    }

    fn robot_for(&self, handle: i32) -> Result<usize> {
        self.world
            .robot_of(handle)?
            .ok_or_else(|| Error::WrongKind {
                handle,
                name: self.world.objects()[handle as usize].name.clone(),
                expected: "a robot or a robot part",
            })
    }

    fn call(&mut self, client: u32, call: &Call) -> Result<Value> {
        let w = &self.world;
        Ok(match call {
            Call::GetObjectHandle { name } => Value::Handle(w.handle_of(name)?),
            Call::GetObjectPosition {
                object,
                relative_to,
            } => Value::Vec3(position_of(&w.relative_frame(*object, *relative_to)?)),
            Call::GetObjectOrientation {
                object,
                relative_to,
            } => Value::Vec3(euler_of(&w.relative_frame(*object, *relative_to)?)),
            Call::SetJointTargetVelocity { joint, velocity } => {
                self.check_claim(client, *joint)?;
                return self.apply(
                    client,
                    WorldCommand::SetJointTargetVelocity {
                        joint: *joint,
                        velocity: *velocity,
                    },
                );
            }
            Call::GetJointPosition { joint } => Value::Float(w.joint_position(*joint)?),
            Call::ReadVisionSensor { sensor } => {
                let (robot, k) = w.hokuyo_sensor(*sensor)?;
                vision_packets(&w.sensor_points(robot, k)?, w.beam_fan().range)
            }
            Call::ReadHokuyo { sensor } => {
                let robot = self.robot_for(*sensor)?;
                let scan = w.robots()[robot]
                    .scan
                    .as_ref()
                    .ok_or_else(|| Error::NoSensorData(w.scene().robots[robot].name.clone()))?;
                Value::Hokuyo(HokuyoScan {
                    step: scan.step,
                    origin: scan.origin,
                    ranges: scan.ranges.clone(),
                    points: w.scan_points_world(robot).unwrap_or_default(),
                    range_max: w.beam_fan().range,
                })
            }
            Call::GetIntegerSignal { name } => {
                Value::Int(*w.signals.ints().get(name).ok_or_else(|| Error::NoSignal {
                    kind: "integer",
                    name: name.clone(),
                })?)
            }
            Call::GetFloatSignal { name } => Value::Float(
                *w.signals
                    .floats()
                    .get(name)
                    .ok_or_else(|| Error::NoSignal {
                        kind: "float",
                        name: name.clone(),
                    })?,
            ),
            Call::GetStringSignal { name } => {
                Value::Bytes(w.signals.strings().get(name).cloned().ok_or_else(|| {
                    Error::NoSignal {
                        kind: "string",
                        name: name.clone(),
                    }
                })?)
            }
            Call::SetIntegerSignal { name, value } => {
                let old = self.world.signals.ints().contains_key(name).then_some(0);
                self.check_signal_room(name, 0, old)?;
                return self.apply(
                    client,
                    WorldCommand::SetIntSignal {
                        name: name.clone(),
                        value: *value,
                    },
                );
            }
            Call::ClearIntegerSignal { name } => {
                return self.apply(client, WorldCommand::ClearIntSignal { name: name.clone() })
            }
            Call::SetFloatSignal { name, value } => {
                if !value.is_finite() {
                    return Err(Error::NotFinite {
                        what: "float signal",
                        value: *value,
                    });
                }
                let old = self.world.signals.floats().contains_key(name).then_some(0);
                self.check_signal_room(name, 0, old)?;
                return self.apply(
                    client,
                    WorldCommand::SetFloatSignal {
                        name: name.clone(),
                        value: *value,
                    },
                );
            }
            Call::ClearFloatSignal { name } => {
                return self.apply(
                    client,
                    WorldCommand::ClearFloatSignal { name: name.clone() },
                )
            }
            Call::SetStringSignal { name, value } => {
                let old = self.world.signals.strings().get(name).map(Vec::len);
                self.check_signal_room(name, value.len(), old)?;
                return self.apply(
                    client,
                    WorldCommand::SetStringSignal {
                        name: name.clone(),
                        value: value.clone(),
                    },
                );
            }
            Call::ClearStringSignal { name } => {
                return self.apply(
                    client,
                    WorldCommand::ClearStringSignal { name: name.clone() },
                )
            }
            Call::StartSimulation => {
                if self.state != RunState::Running {
                    self.state = RunState::Running;
                    self.next_free_step = Instant::now();
                }
                Value::None
            }
            Call::PauseSimulation => {
                if self.state == RunState::Stopped {
                    return Err(Error::NotAllowed(
                        "cannot pause: the simulation is not running".into(),
                    ));
                }
                self.state = RunState::Paused;
                // No step runs while paused: the triggers waiting for one are answered now.
                self.fail_pending("the simulation was paused");
                Value::None
            }
            Call::StopSimulation => {
                self.state = RunState::Stopped;
                self.started_stepping = false;
                self.epoch += 1;
                self.fail_pending("the simulation was stopped");
                return self.apply(client, WorldCommand::Reset);
            }
            Call::Synchronous { enable } => {
                if let Some(c) = self.clients.get_mut(&client) {
                    c.synchronous = *enable;
                }
                Value::None
            }
            Call::SynchronousTrigger => unreachable!("handled in execute"),
            Call::Ping => Value::None,
            Call::GetDigest => Value::Digest {
                step: self.world.steps(),
                digest: self.digest(),
            },
            Call::ClaimRobot { robot } => {
                let r = self.robot_for(*robot)?;
                match self.claims.get(&r) {
                    Some(&owner) if owner != client => {
                        return Err(Error::Claimed {
                            robot: self.world.scene().robots[r].name.clone(),
                            owner,
                        })
                    }
                    _ => {
                        self.claims.insert(r, client);
                    }
                }
                Value::None
            }
            Call::GetCollisionCount { robot } => {
                let r = self.robot_for(*robot)?;
                Value::Int(self.world.robots()[r].collisions.min(i32::MAX as u64) as i32)
            }
            Call::ReleaseRobot { robot } => {
                let r = self.robot_for(*robot)?;
                if self.claims.get(&r) == Some(&client) {
                    self.claims.remove(&r);
                }
                Value::None
            }
        })
    }

    fn digest(&mut self) -> u64 {
        *self.digest.get_or_insert_with(|| self.world.digest())
    }

    fn header(&mut self) -> ReplyHeader {
        let state = match self.state {
            RunState::Stopped => 0,
            RunState::Running => 1,
            RunState::Paused => 3,
        };
        ReplyHeader {
            step: self.world.steps(),
            sim_time_ms: (self.world.time() * 1000.0).round() as u64,
            server_state: state,
            digest: self.digest(),
        }
    }

    fn make_reply(&mut self, client: u32, seq: u64, results: Vec<CallResult>) -> ServerFrame {
        let header = self.header();
        let now = (self.epoch, self.world.steps());
        let mut streams = Vec::new();
        let mut budget = REPLY_BUDGET.saturating_sub(results.iter().map(result_size).sum());
        if let Some(c) = self.clients.get(&client) {
            if c.streams_sent_step != Some(now) && !c.streams.is_empty() {
                // The calls themselves go out with their values; REPLY_RESERVE holds them.
                let calls: Vec<Call> = c.streams.values().cloned().collect();
                for call in calls {
                    let res = match self.call(client, &call) {
                        Ok(v) => CallResult::Ok(v),
                        Err(e) => CallResult::Err(e.to_string()),
                    };
                    streams.push((call, charge(&mut budget, res)));
                }
            }
        }
        if let Some(c) = self.clients.get_mut(&client) {
            c.streams_sent_step = Some(now);
        }
        ServerFrame::Reply(Reply {
            seq,
            header,
            results,
            streams,
        })
    }

    /// Answer every deferred trigger, after `edit` has had a say on its results.
    fn answer_pending(&mut self, edit: impl Fn(&mut Pending)) {
        let ids: Vec<u32> = self
            .clients
            .iter()
            .filter(|(_, c)| c.pending.is_some())
            .map(|(id, _)| *id)
            .collect();
        for id in ids {
            if let Some(mut p) = self.clients.get_mut(&id).and_then(|c| c.pending.take()) {
                edit(&mut p);
                let frame = self.make_reply(id, p.seq, p.results);
                let _ = p.reply.send(frame);
            }
        }
    }

    fn fail_pending(&mut self, why: &str) {
        self.answer_pending(|p| p.results[p.trigger_index] = CallResult::Err(why.to_string()));
    }

    /// Step as the pacing and the barrier allow, and answer the triggers a step released.
    fn advance(&mut self) {
        if self.state != RunState::Running {
            return;
        }
        if self.any_synchronous() {
            self.drop_stalled();
            let sync: Vec<&ClientState> = self.clients.values().filter(|c| c.synchronous).collect();
            let waiting = sync.iter().filter(|c| c.pending.is_some()).count();
            let quorum = self.started_stepping || sync.len() >= self.config.sync_clients;
            let ready = quorum
                && match self.config.sync_rule {
                    SyncRule::All => !sync.is_empty() && waiting == sync.len(),
                    SyncRule::Any => waiting > 0,
                };
            if ready {
                self.step();
                self.answer_pending(|_| {});
            }
            return;
        }
        match self.config.pacing {
            Pacing::Sync => {}
            Pacing::Fast => self.step(),
            Pacing::RealTime => {
                let now = Instant::now();
                if now >= self.next_free_step {
                    self.step();
                    let dt = Duration::from_secs_f64(self.world.time_step());
                    self.next_free_step += dt;
                    if self.next_free_step < now {
                        // Fell behind by more than a step: do not try to catch up in a burst.
                        self.next_free_step = now + dt;
                    }
                }
            }
        }
    }

    fn drop_stalled(&mut self) {
        let timeout = self.config.client_timeout;
        if !self.clients.values().any(|c| c.pending.is_some()) {
            return;
        }
        let stalled: Vec<u32> = self
            .clients
            .iter()
            .filter(|(_, c)| {
                c.synchronous && c.pending.is_none() && c.last_activity.elapsed() > timeout
            })
            .map(|(id, _)| *id)
            .collect();
        for id in stalled {
            warn!(
                client = id,
                "synchronous client did not trigger within the time-out: dropping it"
            );
            self.remove_client(id, "timed out at the barrier");
        }
    }

    fn step(&mut self) {
        self.started_stepping = true;
        self.world.step();
        let digest = self.world.digest();
        self.digest = Some(digest);
        if let Some(rec) = &mut self.recorder {
            if let Err(e) = rec.write(&RecordEntry::Step {
                step: self.world.steps(),
                digest,
            }) {
                warn!(error = %e, "recording failed; recording stops");
                self.recorder = None;
            }
        }
        debug!(step = self.world.steps(), "stepped");
    }

    /// Flush the record if its buffered entries are due, so that a server
    /// killed hard loses at most [`crate::record::RECORD_FLUSH_DELAY`] of it.
    fn flush_record_if_due(&mut self) {
        if let Some(rec) = &mut self.recorder {
            if rec.flush_due().is_some_and(|due| Instant::now() >= due) {
                if let Err(e) = rec.flush() {
                    warn!(error = %e, "recording failed; recording stops");
                    self.recorder = None;
                }
            }
        }
    }

    fn shutdown(&mut self) {
        for c in self.clients.values_mut() {
            if let Some(p) = c.pending.take() {
                let _ = p.reply.send(ServerFrame::Shutdown);
            }
        }
        if let Some(rec) = &mut self.recorder {
            if let Err(e) = rec.flush() {
                warn!(error = %e, "could not flush the record file");
            }
        }
    }
}

/// The two auxiliary packets of `simxReadVisionSensor` for one fastHokuyo
/// sensor: 15 default values (min, max, mean of intensity, r, g, b, depth),
/// then width, height and (x, y, z, distance) per point (youbot-hokuyo.md §5.4).
fn vision_packets(points: &[[f64; 4]], range: f64) -> Value {
    let depths: Vec<f64> = points.iter().map(|p| p[2] / range).collect();
    let min = depths.iter().copied().fold(f64::INFINITY, f64::min);
    let max = depths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mean = depths.iter().sum::<f64>() / depths.len().max(1) as f64;
    let mut first = vec![0f32; 15];
    first[4] = min as f32;
    first[9] = max as f32;
    first[14] = mean as f32;
    let mut second = Vec::with_capacity(2 + 4 * points.len());
    second.push(points.len() as f32);
    second.push(1.0);
    for p in points {
        second.extend(p.iter().map(|v| *v as f32));
    }
    let detection = points.iter().any(|p| p[3] < range * 0.99998);
    Value::Vision {
        detection,
        packets: vec![first, second],
    }
}

/// Most signals (of all three kinds together) the server holds.
pub const MAX_SIGNALS: usize = 65_536;
/// Most bytes of signal names and string values the server holds, 64 MiB.
pub const MAX_SIGNAL_BYTES: usize = 64 << 20;
/// Most values one client may stream.
pub const MAX_STREAMS: usize = 1024;
/// Room in every reply frame for what the budget does not count: the
/// header, a reply-full error for every command and stream (at most 96
/// bytes of text each), and the streamed calls themselves (names of at most
/// [`MAX_NAME_LEN`] bytes). A test encodes the worst case to check it.
const REPLY_RESERVE: usize =
    4096 + (MAX_COMMANDS_PER_REQUEST + MAX_STREAMS) * (16 + 96) + MAX_STREAMS * (32 + MAX_NAME_LEN);
/// Most bytes of values in one reply (about 14 MiB): the frame limit less
/// [`REPLY_RESERVE`], so that any reply to an accepted request fits a frame.
const REPLY_BUDGET: usize = simx_protocol::MAX_FRAME_LEN as usize - REPLY_RESERVE;

fn reply_full() -> String {
    format!(
        "the reply would pass {} MiB: ask for less in one request",
        REPLY_BUDGET >> 20
    )
}

/// Charge `result` to what is left of a reply's `budget` (bytes). A result
/// that does not fit becomes a reply-full error and leaves no budget.
fn charge(budget: &mut usize, result: CallResult) -> CallResult {
    match budget.checked_sub(result_size(&result)) {
        Some(left) => {
            *budget = left;
            result
        }
        None => {
            *budget = 0;
            CallResult::Err(reply_full())
        }
    }
}

/// An upper estimate of the encoded size of a result, bytes.
fn result_size(result: &CallResult) -> usize {
    16 + match result {
        CallResult::Err(why) => why.len(),
        CallResult::Ok(Value::Bytes(b)) => b.len(),
        CallResult::Ok(Value::Vision { packets, .. }) => {
            packets.iter().map(|p| 8 + 4 * p.len()).sum::<usize>()
        }
        CallResult::Ok(Value::Hokuyo(scan)) => 64 + 8 * scan.ranges.len() + 16 * scan.points.len(),
        CallResult::Ok(_) => 32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encoded_len(frame: &ServerFrame) -> usize {
        simx_protocol::encode_frame(frame).unwrap().len()
    }

    fn reply(results: Vec<CallResult>, streams: Vec<(Call, CallResult)>) -> ServerFrame {
        ServerFrame::Reply(Reply {
            seq: u64::MAX,
            header: ReplyHeader {
                step: u64::MAX,
                sim_time_ms: u64::MAX,
                server_state: u8::MAX,
                digest: u64::MAX,
            },
            results,
            streams,
        })
    }

    #[test]
    fn the_reserve_holds_the_worst_reply_beyond_the_budget() {
        assert!(reply_full().len() <= 96, "{}", reply_full());
        let refused = CallResult::Err(reply_full());
        let long_name = "n".repeat(MAX_NAME_LEN);
        let worst = reply(
            vec![refused.clone(); MAX_COMMANDS_PER_REQUEST],
            vec![(Call::GetStringSignal { name: long_name }, refused); MAX_STREAMS],
        );
        let len = encoded_len(&worst);
        assert!(len <= REPLY_RESERVE, "{len} bytes > {REPLY_RESERVE}");
    }

    #[test]
    fn result_sizes_are_upper_bounds_of_their_encoding() {
        let scan = HokuyoScan {
            step: u64::MAX,
            origin: [f64::MAX; 2],
            ranges: vec![5.0; 684],
            points: vec![[1.0, 2.0]; 684],
            range_max: 5.0,
        };
        let samples = [
            CallResult::Ok(Value::None),
            CallResult::Ok(Value::Handle(-1)),
            CallResult::Ok(Value::Vec3([f64::MAX; 3])),
            CallResult::Ok(Value::Float(f64::MIN)),
            CallResult::Ok(Value::Int(i32::MIN)),
            CallResult::Ok(Value::Bytes(vec![0xff; 1000])),
            CallResult::Ok(Value::Hokuyo(scan)),
            CallResult::Ok(Value::Vision {
                detection: true,
                packets: vec![vec![1.0; 15], vec![2.0; 1370]],
            }),
            CallResult::Ok(Value::Digest {
                step: u64::MAX,
                digest: u64::MAX,
            }),
            CallResult::Err("x".repeat(5000)),
        ];
        let empty = encoded_len(&reply(vec![], vec![]));
        for r in samples {
            let len = encoded_len(&reply(vec![r.clone()], vec![])) - empty;
            assert!(len <= result_size(&r), "{r:?}: {len} > {}", result_size(&r));
        }
    }
}
