//! The simulation task as every listener sees it, whatever its wire
//! protocol: register a client, run batches of [`Command`]s for it, and let
//! it go.

use simx_protocol::{Call, CallResult, Command, ReplyHeader};
use tokio::sync::mpsc::{unbounded_channel, UnboundedSender};
use tokio::sync::{oneshot, watch};
use tokio::task::JoinHandle;

use super::{run_sim, SimConfig};
use crate::error::Result;

/// A message to the simulation task.
#[derive(Debug)]
pub(super) enum SimMsg {
    /// A client has come.
    Connect {
        /// Its id.
        client: u32,
        /// Its name, for logs.
        name: String,
        /// Set to true when the task drops the client.
        kill: watch::Sender<bool>,
    },
    /// A batch to run.
    Request {
        /// The client it is for.
        client: u32,
        /// Its commands, run in order against one world state.
        commands: Vec<Command>,
        /// Where the answer goes.
        reply: oneshot::Sender<Answer>,
    },
    /// A client has gone.
    Disconnect {
        /// Its id.
        client: u32,
    },
    /// Stop the task, answering every pending batch with [`Answer::Shutdown`].
    Shutdown,
}

/// What the simulation answers to a batch.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// The batch ran.
    Reply(BatchReply),
    /// The batch was not run, and the client should be told why and let go
    /// (an unknown client, or a batch while its trigger is still pending).
    Refused(String),
    /// The server is shutting down: the batch will not be answered.
    Shutdown,
}

/// The results of a batch that ran.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchReply {
    /// The server's state when the answer was made.
    pub header: ReplyHeader,
    /// One result per command, in order.
    pub results: Vec<CallResult>,
    /// Fresh values of the client's streams, when a step has run since
    /// they were last sent.
    pub streams: Vec<(Call, CallResult)>,
}

/// A cheap, clonable handle on the simulation task.
#[derive(Debug, Clone)]
pub struct SimHandle {
    tx: UnboundedSender<SimMsg>,
}

impl SimHandle {
    /// Start the simulation task on the current tokio runtime. The task
    /// ends on [`SimHandle::shutdown`] or once every handle and session is
    /// gone; its result is the record's (a record file that could not be
    /// created, say).
    pub fn spawn(config: SimConfig) -> (SimHandle, JoinHandle<Result<()>>) {
        let (tx, rx) = unbounded_channel();
        (SimHandle { tx }, tokio::spawn(run_sim(config, rx)))
    }

    /// Make `client` (an id no other live client has) known to the
    /// simulation under `name`. `None` if the simulation has stopped.
    pub fn register(&self, client: u32, name: String) -> Option<ClientSession> {
        let (kill, dropped) = watch::channel(false);
        self.tx.send(SimMsg::Connect { client, name, kill }).ok()?;
        Some(ClientSession {
            id: client,
            sim: self.clone(),
            dropped,
        })
    }

    /// Stop the simulation: every batch waiting for a step is answered
    /// with [`Answer::Shutdown`], and the record is flushed.
    pub fn shutdown(&self) {
        let _ = self.tx.send(SimMsg::Shutdown);
    }
}

/// A client's registration with the simulation. Dropping it tells the
/// simulation the client has gone: it forgets the client's streams,
/// releases its claims and no longer waits for its trigger.
#[derive(Debug)]
pub struct ClientSession {
    id: u32,
    sim: SimHandle,
    dropped: watch::Receiver<bool>,
}

impl ClientSession {
    /// The client's id.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// Run `commands` in order against one world state. A batch with an
    /// accepted `SynchronousTrigger` is answered once its step has run.
    /// Dropping the future before it completes leaves the batch run but
    /// its answer untaken.
    pub async fn run(&self, commands: Vec<Command>) -> Answer {
        self.send(commands).await
    }

    /// Submit `commands` now (before this returns, so batches sent in turn
    /// reach the simulation in that order) and give the future of its
    /// answer, as [`ClientSession::run`] would.
    pub fn send(&self, commands: Vec<Command>) -> impl std::future::Future<Output = Answer> {
        let (reply, answer) = oneshot::channel();
        let msg = SimMsg::Request {
            client: self.id,
            commands,
            reply,
        };
        let sent = self.sim.tx.send(msg).is_ok();
        async move {
            if !sent {
                return Answer::Shutdown;
            }
            answer.await.unwrap_or(Answer::Shutdown)
        }
    }

    /// Completes once the simulation has dropped this client, because it
    /// kept the others waiting at the barrier for longer than the client
    /// time-out. Never completes once the simulation has stopped: its end
    /// is the listeners' shutdown signal and [`Answer::Shutdown`].
    pub async fn dropped(&self) {
        let mut dropped = self.dropped.clone();
        if dropped.wait_for(|dropped| *dropped).await.is_err() {
            std::future::pending::<()>().await;
        }
    }
}

impl Drop for ClientSession {
    fn drop(&mut self) {
        let _ = self.sim.tx.send(SimMsg::Disconnect { client: self.id });
    }
}
