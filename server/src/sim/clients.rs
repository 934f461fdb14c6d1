//! The client registry: who is connected, who is synchronous, what each
//! streams and waits for, and who claims which robot.

use std::collections::BTreeMap;
use std::time::Instant;

use simx_protocol::{Call, CallKey, CallResult};
use tokio::sync::{oneshot, watch};
use tracing::info;

use super::{Answer, Sim};
use crate::error::{Error, Result};

/// A batch whose trigger waits for its step.
pub(super) struct Pending {
    /// Where the trigger is among the batch's results.
    pub trigger_index: usize,
    /// The batch's results, ready but for the trigger's.
    pub results: Vec<CallResult>,
    pub reply: oneshot::Sender<Answer>,
}

/// What the simulation keeps of one client.
pub(super) struct ClientState {
    pub name: String,
    pub synchronous: bool,
    pub pending: Option<Pending>,
    /// The calls this client streams, by key (the order replies list them in).
    pub streams: BTreeMap<CallKey, Call>,
    /// `(epoch, step)` when its streams were last sent.
    pub streams_sent_step: Option<(u64, u64)>,
    /// When it last sent a batch that was not empty.
    pub last_activity: Instant,
    kill: watch::Sender<bool>,
}

impl Sim {
    pub(super) fn connect(&mut self, client: u32, name: String, kill: watch::Sender<bool>) {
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

    /// Forget `client`, tell its connection it is dropped, and release its claims.
    pub(super) fn remove_client(&mut self, client: u32, why: &str) {
        if let Some(c) = self.clients.remove(&client) {
            info!(client, name = %c.name, why, "client left");
            let _ = c.kill.send(true);
        }
        self.claims.retain(|_, owner| *owner != client);
    }

    pub(super) fn any_synchronous(&self) -> bool {
        self.clients.values().any(|c| c.synchronous)
    }

    /// Refuse a command to robot part `handle` if another client claims the robot.
    pub(super) fn check_claim(&self, client: u32, handle: i32) -> Result<()> {
        if let Some(robot) = self.world.robot_of(handle)? {
            if let Some(&owner) = self.claims.get(&robot) {
                if owner != client {
                    return Err(self.claimed(robot, owner));
                }
            }
        }
        Ok(())
    }

    /// The error for a robot that `owner` claims.
    pub(super) fn claimed(&self, robot: usize, owner: u32) -> Error {
        Error::Claimed {
            robot: self.world.scene().robots[robot].name.clone(),
            owner,
        }
    }
}
