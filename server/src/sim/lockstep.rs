//! The lockstep barrier: synchronous clients step the world by triggering,
//! each trigger's answer waits for its step, and a client that keeps the
//! others waiting too long is dropped.

use simx_protocol::CallResult;
use tracing::warn;

use super::clients::{ClientState, Pending};
use super::{RunState, Sim, SyncRule};

impl Sim {
    /// Whether `client` may trigger a step now; the reason if not.
    pub(super) fn trigger_allowed(&self, client: u32) -> Result<(), String> {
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

    /// With synchronous clients, step once the rule says the barrier is
    /// passed (and, at the start of a run, enough clients are there), and
    /// answer the triggers the step released.
    pub(super) fn step_at_the_barrier(&mut self) {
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
    }

    /// Drop the synchronous clients that have not triggered within the
    /// client time-out while others wait at the barrier. Under V-REP's
    /// rule (`SyncRule::Any`) a trigger never waits for another client,
    /// so a silent one keeps nobody waiting and is not dropped.
    fn drop_stalled(&mut self) {
        let timeout = self.config.client_timeout;
        let waiting = self.clients.values().any(|c| c.pending.is_some());
        if !waiting || self.config.sync_rule == SyncRule::Any {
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
                let answer = self.answer(id, p.results);
                let _ = p.reply.send(answer);
            }
        }
    }

    /// Answer every deferred trigger with `why` as its error: no step will
    /// come for it (the simulation was paused or stopped).
    pub(super) fn fail_pending(&mut self, why: &str) {
        self.answer_pending(|p| p.results[p.trigger_index] = CallResult::Err(why.to_string()));
    }
}
