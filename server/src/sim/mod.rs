//! The simulation task: the one owner of the [`World`].
//!
//! Listeners reach it through a [`SimHandle`]: they register a client
//! (getting a [`ClientSession`]), run batches of protocol [`Call`]s through
//! it and get [`CallResult`]s back, and the session's drop tells the task
//! the client has gone. Nothing else touches the world, so no lock is ever
//! held across an await. The task steps the world according to the pacing
//! mode and the lockstep barrier, executes every command of a batch against
//! the same state, and attaches fresh stream values to replies. It runs on
//! the same runtime as the connections, so a lockstep round trip costs no
//! thread hand-over inside the server.
//!
//! | file | what it holds |
//! |---|---|
//! | `mod.rs` | configuration, the task's loop and its pacing |
//! | `handle.rs` | [`SimHandle`], [`ClientSession`], [`Answer`]: the listeners' side |
//! | `clients.rs` | the client registry: who is connected, synchronous, claims which robot |
//! | `batch.rs` | running one batch: wire modes, streams, the reply |
//! | `lockstep.rs` | the barrier: when synchronous clients step the world, and deferred triggers |
//! | `lookahead.rs` | the next step, computed while the clients think, and used if they changed nothing |
//! | `budget.rs` | the reply budget that keeps any reply within one frame |
//! | `recording.rs` | applying world commands and stepping, with the record |
//! | `viewing.rs` | the live view and MCAP log: frames after steps, map signals (kept out of the world) |
//! | `hokuyo_packets.rs` | the fastHokuyo's `simxReadVisionSensor` packets |
//! | `calls/` | the calls themselves, one file per family |
//!
//! [`Call`]: simx_protocol::Call
//! [`CallResult`]: simx_protocol::CallResult

mod batch;
mod budget;
mod calls;
mod clients;
mod handle;
mod hokuyo_packets;
mod lockstep;
mod lookahead;
mod recording;
pub(crate) mod viewing;

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use simx_scenes::Scene;
use tokio::sync::mpsc::error::TryRecvError;
use tokio::sync::mpsc::UnboundedReceiver;
use tracing::info;

use crate::error::Result;
use crate::record::Recorder;
use crate::view::ViewTap;
use crate::world::World;
pub use batch::MAX_STREAMS;
pub use calls::signals::{MAX_SIGNALS, MAX_SIGNAL_BYTES};
use clients::ClientState;
use handle::SimMsg;
pub use handle::{Answer, BatchReply, ClientSession, SimHandle};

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
    /// The live view's hub: while a page streams, a frame is published
    /// after a step at most 30 times a second of wall clock; map signals
    /// are handed to it. `None`: no view.
    pub view: Option<simx_view::ViewHub>,
    /// Log the run to this MCAP file (Foxglove's schemas; see [`crate::view`]).
    pub mcap: Option<std::path::PathBuf>,
    /// In lockstep, step a copy of the world while the clients think, and
    /// take that step when their commands left the world as it was (see
    /// `lookahead.rs`). The results are the same either way; only the
    /// time of a round trip changes. Worth it with a core to spare.
    pub lookahead: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RunState {
    Stopped,
    Running,
    Paused,
}

/// The simulation state owned by the task.
struct Sim {
    config: SimConfig,
    world: World,
    state: RunState,
    /// Incremented on every reset, so stream freshness survives step counts going back to 0.
    epoch: u64,
    /// Whether the run has stepped since the last start (see `SimConfig::sync_clients`).
    started_stepping: bool,
    clients: BTreeMap<u32, ClientState>,
    /// Robot index → the client that claims it.
    claims: BTreeMap<usize, u32>,
    /// The world's digest, while no command or step has changed it.
    digest: Option<u64>,
    recorder: Option<Recorder>,
    view: ViewTap,
    next_free_step: Instant,
    lookahead: lookahead::Lookahead,
}

/// Steps run back to back in fast mode before the task lets the connections run.
const FAST_BURST: Duration = Duration::from_millis(1);

/// Run the simulation until it is told to shut down or every sender is gone.
async fn run_sim(config: SimConfig, mut rx: UnboundedReceiver<SimMsg>) -> Result<()> {
    let mut sim = Sim::new(config)?;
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
        let steps = sim.world.steps();
        sim.advance();
        if sim.world.steps() == steps {
            sim.view_idle();
        } else if sim.wants_lookahead() {
            // The connections write the step's replies first; the guess fills the wait for the next triggers.
            crate::task::after_woken_tasks().await;
            if rx.is_empty() {
                sim.lookahead.prepare(&sim.world);
            }
        }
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
    fn new(config: SimConfig) -> Result<Sim> {
        let world = World::new(config.scene.clone(), config.seed);
        let recorder = match &config.record {
            Some(path) => Some(Recorder::create(path, &world)?),
            None => None,
        };
        let view = ViewTap::new(config.view.clone(), config.mcap.as_deref(), &config.scene)?;
        Ok(Sim {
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
            view,
            next_free_step: Instant::now(),
            lookahead: lookahead::Lookahead::default(),
            config,
        })
    }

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

    fn handle(&mut self, msg: SimMsg) {
        match msg {
            SimMsg::Connect { client, name, kill } => self.connect(client, name, kill),
            SimMsg::Request {
                client,
                commands,
                reply,
            } => self.run_batch(client, commands, reply),
            SimMsg::Disconnect { client } => self.remove_client(client, "disconnected"),
            SimMsg::Shutdown => {}
        }
    }

    /// Whether to step a copy of the world for the next triggers: running in
    /// lockstep, with look-ahead on, no guess made yet, guesses paying (see
    /// [`lookahead::Lookahead::due`]) and signals small enough to copy.
    fn wants_lookahead(&self) -> bool {
        self.config.lookahead
            && self.state == RunState::Running
            && self.any_synchronous()
            && self.lookahead.due()
            && self.world.signals.bytes() <= lookahead::MAX_GUESSED_SIGNAL_BYTES
    }

    /// Running, with nobody synchronous and a pacing that steps on its own.
    fn free_running(&self) -> bool {
        self.state == RunState::Running
            && !self.any_synchronous()
            && self.config.pacing != Pacing::Sync
    }

    /// When the task must wake up without a message: a record flush, a
    /// real-time step, a look at the barrier for stalled clients, or a
    /// frame for the live view.
    fn next_deadline(&self) -> Option<Instant> {
        let record_flush = self.recorder.as_ref().and_then(Recorder::flush_due);
        let free_step = (self.free_running() && self.config.pacing == Pacing::RealTime)
            .then_some(self.next_free_step);
        let stall_check =
            self.clients.values().any(|c| c.pending.is_some()).then(|| {
                Instant::now() + Duration::from_millis(100).min(self.config.client_timeout)
            });
        [record_flush, free_step, stall_check, self.view.next_due()]
            .into_iter()
            .flatten()
            .min()
    }

    /// Step as the pacing and the barrier allow, and answer the triggers a step released.
    fn advance(&mut self) {
        if self.state != RunState::Running {
            return;
        }
        if self.any_synchronous() {
            self.step_at_the_barrier();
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

    /// Answer every pending call with a shutdown, and complete the record.
    fn shutdown(&mut self) {
        let (hits, misses) = (self.lookahead.hits, self.lookahead.misses);
        if hits + misses > 0 {
            info!(hits, misses, "steps computed ahead: taken, and not taken");
        }
        for c in self.clients.values_mut() {
            if let Some(p) = c.pending.take() {
                let _ = p.reply.send(Answer::Shutdown);
            }
        }
        self.finish_record();
        self.view.finish();
    }
}
