//! Running one batch of commands: the wire modes (once, stream,
//! discontinue), the name limit, the reply budget, and the reply with the
//! client's fresh stream values.

use std::time::Instant;

use simx_protocol::{Call, CallResult, Command, ReplyHeader, Value, WireMode, MAX_NAME_LEN};
use tokio::sync::oneshot;

use super::budget::{charge, reply_full, result_size, REPLY_BUDGET};
use super::clients::Pending;
use super::{Answer, BatchReply, RunState, Sim};

/// Most values one client may stream.
pub const MAX_STREAMS: usize = 1024;

impl Sim {
    /// Run `commands` for `client` and answer on `reply`, now or, if the
    /// batch holds an accepted trigger, once its step has run.
    pub(super) fn run_batch(
        &mut self,
        client: u32,
        commands: Vec<Command>,
        reply: oneshot::Sender<Answer>,
    ) {
        let Some(state) = self.clients.get_mut(&client) else {
            let _ = reply.send(Answer::Refused("unknown client".into()));
            return;
        };
        // Empty batches are the client library's keep-alive polls, not a sign of a live control loop.
        if !commands.is_empty() {
            state.last_activity = Instant::now();
        }
        if state.pending.is_some() {
            let why = "a request arrived while a trigger was pending";
            let _ = reply.send(Answer::Refused(why.into()));
            return;
        }
        let (mut results, mut trigger_index) = self.execute_all(client, &commands);
        if let Some(i) = trigger_index {
            // A later call of the same batch (stop, pause, synchronous(false))
            // may have made the trigger's step impossible: say so now rather
            // than leave the reply waiting for a step that will not come.
            if let Err(why) = self.trigger_allowed(client) {
                results[i] = CallResult::Err(format!(
                    "a later call in the same request cancelled this trigger: {why}"
                ));
                trigger_index = None;
            }
        }
        match (trigger_index, self.clients.get_mut(&client)) {
            (Some(trigger_index), Some(state)) => {
                state.pending = Some(Pending {
                    trigger_index,
                    results,
                    reply,
                });
            }
            _ => {
                let answer = self.answer(client, results);
                let _ = reply.send(answer);
            }
        }
    }

    /// Execute every command within the reply budget; the results, and
    /// where the accepted trigger is, if any.
    fn execute_all(
        &mut self,
        client: u32,
        commands: &[Command],
    ) -> (Vec<CallResult>, Option<usize>) {
        let mut results = Vec::with_capacity(commands.len());
        let mut trigger_index = None;
        let mut budget = REPLY_BUDGET;
        for (i, cmd) in commands.iter().enumerate() {
            if budget == 0 {
                // The reply is full: the rest of the batch is refused, not run.
                results.push(CallResult::Err(reply_full()));
                continue;
            }
            let result = self.execute(client, cmd);
            if is_accepted_trigger(cmd, &result) {
                trigger_index = Some(i);
            }
            // Only getters return large values, so dropping one undoes nothing.
            results.push(charge(&mut budget, result));
        }
        (results, trigger_index)
    }

    /// Execute one command in its wire mode.
    fn execute(&mut self, client: u32, cmd: &Command) -> CallResult {
        let name_len = cmd.call.name().len();
        if name_len > MAX_NAME_LEN {
            return CallResult::Err(format!(
                "names are at most {MAX_NAME_LEN} bytes; this one has {name_len}"
            ));
        }
        match cmd.mode {
            WireMode::Discontinue => {
                if let Some(c) = self.clients.get_mut(&client) {
                    c.streams.remove(&cmd.call.key());
                }
                return CallResult::Ok(Value::None);
            }
            WireMode::Stream => {
                if let Err(why) = self.start_stream(client, &cmd.call) {
                    return CallResult::Err(why);
                }
            }
            WireMode::Once => {}
        }
        self.call_result(client, &cmd.call)
    }

    /// Add `call` to the client's streams (replacing one with the same key).
    fn start_stream(&mut self, client: u32, call: &Call) -> Result<(), String> {
        if !call.is_streamable() {
            return Err(format!("{:?} cannot be streamed", call.key().kind));
        }
        if let Some(c) = self.clients.get_mut(&client) {
            let key = call.key();
            if !c.streams.contains_key(&key) && c.streams.len() >= MAX_STREAMS {
                return Err(format!(
                    "a client may stream at most {MAX_STREAMS} values: discontinue some first"
                ));
            }
            c.streams.insert(key, call.clone());
        }
        Ok(())
    }

    /// [`Sim::call`], its error as the text the client gets.
    fn call_result(&mut self, client: u32, call: &Call) -> CallResult {
        match self.call(client, call) {
            Ok(v) => CallResult::Ok(v),
            Err(e) => CallResult::Err(e.to_string()),
        }
    }

    /// The world's digest, computed at most once per state.
    pub(super) fn digest(&mut self) -> u64 {
        *self.digest.get_or_insert_with(|| self.world.digest())
    }

    fn header(&mut self) -> ReplyHeader {
        // V-REP's server state bits: 1 = not stopped, 2 = paused.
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

    /// The answer to a batch of `results`, with the client's streams if a
    /// step has run since they were last sent.
    pub(super) fn answer(&mut self, client: u32, results: Vec<CallResult>) -> Answer {
        let header = self.header();
        let now = (self.epoch, self.world.steps());
        let mut streams = Vec::new();
        let mut budget = REPLY_BUDGET.saturating_sub(results.iter().map(result_size).sum());
        if let Some(c) = self.clients.get(&client) {
            if c.streams_sent_step != Some(now) && !c.streams.is_empty() {
                // The calls themselves go out with their values; the budget's reserve holds them.
                let calls: Vec<Call> = c.streams.values().cloned().collect();
                for call in calls {
                    let result = self.call_result(client, &call);
                    streams.push((call, charge(&mut budget, result)));
                }
            }
        }
        if let Some(c) = self.clients.get_mut(&client) {
            c.streams_sent_step = Some(now);
        }
        Answer::Reply(BatchReply {
            header,
            results,
            streams,
        })
    }
}

/// True for a trigger that ran (in once mode: a discontinue only drops a
/// stream) and passed its checks: its answer waits for its step.
fn is_accepted_trigger(cmd: &Command, result: &CallResult) -> bool {
    matches!(cmd.call, Call::SynchronousTrigger)
        && cmd.mode == WireMode::Once
        && matches!(result, CallResult::Ok(_))
}
