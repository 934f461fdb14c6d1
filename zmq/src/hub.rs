//! The session/dispatch layer a ZMQ listener drives: request bytes in,
//! reply bytes or native simx calls out, with per-uuid state (stepping,
//! idle time-outs) kept here. Pure: no I/O, no clock but the `now` passed in.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use simx_protocol::{Call, Reply};

use crate::cbor::{CborLimits, Value};
use crate::dispatch::then::{finish, Answer, Next, Then};
use crate::dispatch::{self, Ctx, Step};
use crate::info::sim_info;
use crate::reply;
use crate::request::{parse_request, Call as ApiCall, Request};
use crate::session::{ConnectionId, SessionEvent, SessionId, SessionLimits, Sessions};
use crate::tree::ObjectTree;

/// What the hub needs to know about the server.
#[derive(Debug, Clone, PartialEq)]
pub struct HubConfig {
    /// The simulation time step, seconds (`sim.getSimulationTimeStep`; the
    /// simulation time is steps × this).
    pub time_step: f64,
    /// Bounds on sessions.
    pub sessions: SessionLimits,
    /// Bounds on decoding a request.
    pub cbor: CborLimits,
}

impl HubConfig {
    /// Default limits for a scene with this time step, seconds.
    pub fn new(time_step: f64) -> HubConfig {
        HubConfig {
            time_step,
            sessions: SessionLimits::default(),
            cbor: CborLimits::default(),
        }
    }
}

/// What the listener does with a request.
#[derive(Debug)]
pub enum Outcome {
    /// Send these bytes as the reply (in the request's envelope).
    Reply(Vec<u8>),
    /// Run native calls, then hand the answer to [`Hub::resume`].
    Native(NativeWork),
}

/// Native calls to run on behalf of sessions.
///
/// Submit `calls` (one native request from `session`'s native client)
/// and then each of `others` (one request each, answers ignored) on the
/// simulation's channel at once, in that order and before another hub call
/// can submit anything: a remote stop's "stepping off" for the other
/// clients must reach the simulation before those clients' next calls.
/// When `delay` is not zero (polling for a step), wait that long first.
#[derive(Debug)]
pub struct NativeWork {
    /// Whose native client sends `calls`.
    pub session: SessionId,
    /// The calls, in one native request (possibly empty: a poll for the header).
    pub calls: Vec<Call>,
    /// Requests for other sessions' native clients.
    pub others: Vec<(SessionId, Vec<Call>)>,
    /// How long to wait before submitting.
    pub delay: Duration,
    /// Give this back to [`Hub::resume`] with the answer to `calls`.
    pub pending: Pending,
}

/// A call waiting for its native results.
#[derive(Debug)]
pub struct Pending {
    session: SessionId,
    connection: ConnectionId,
    func: String,
    then: Then,
}

/// What the simulation answered a native request.
#[derive(Debug, Clone, PartialEq)]
pub enum NativeAnswer {
    /// Its reply.
    Reply(Reply),
    /// No reply: a fatal frame, a shutdown or a lost channel; the reason.
    Failed(String),
}

/// Every ZMQ client of one server.
#[derive(Debug)]
pub struct Hub {
    tree: ObjectTree,
    config: HubConfig,
    sessions: Sessions,
    next_connection: u64,
}

/// The reply to `zmqRemoteApi.info('sim')`, made once.
fn info_reply() -> Vec<u8> {
    static INFO: OnceLock<Vec<u8>> = OnceLock::new();
    INFO.get_or_init(|| reply::ret(vec![sim_info()])).clone()
}

impl Hub {
    /// A hub over the scene's objects.
    pub fn new(tree: ObjectTree, config: HubConfig) -> Hub {
        Hub {
            tree,
            config,
            sessions: Sessions::default(),
            next_connection: 0,
        }
    }

    /// A new connection's id.
    pub fn connect(&mut self) -> ConnectionId {
        self.next_connection += 1;
        ConnectionId(self.next_connection)
    }

    /// A connection closed: the sessions it was the last connection of end
    /// (the Python client 2.0.4 never says `_*end*_`, and its process is
    /// gone when its socket is); see [`Hub::take_events`].
    pub fn disconnect(&mut self, connection: ConnectionId) {
        self.sessions.disconnect(connection);
    }

    /// End a session from outside, e.g. when the simulation dropped its
    /// native client (a synchronous client that stalled the barrier).
    pub fn close_session(&mut self, id: SessionId) {
        self.sessions.close(id, "the simulation dropped it");
    }

    /// End the sessions idle for longer than their time-out.
    pub fn evict_idle(&mut self, now: Instant) {
        self.sessions.evict_idle(now);
    }

    /// When [`Hub::evict_idle`] would next end a session, if ever.
    pub fn next_idle_deadline(&self) -> Option<Instant> {
        self.sessions.next_idle_deadline()
    }

    /// Sessions opened and closed since the last call, in order.
    pub fn take_events(&mut self) -> Vec<SessionEvent> {
        self.sessions.take_events()
    }

    /// How many sessions there are.
    pub fn session_count(&self) -> usize {
        self.sessions.len()
    }

    /// Handle one request body from `connection`.
    pub fn handle(&mut self, connection: ConnectionId, body: &[u8], now: Instant) -> Outcome {
        let call = match parse_request(body, &self.config.cbor) {
            Ok(Request::Call(call)) => call,
            Ok(Request::Version1) => return Outcome::Reply(reply::version_mismatch()),
            Ok(Request::Eval) => {
                return Outcome::Reply(reply::err("simx does not run Lua code (eval)"))
            }
            Err(e) => return Outcome::Reply(reply::err(&format!("simx: {e}"))),
        };
        if call.func == "_*end*_" {
            if let Some(id) = self.sessions.id_of(&call.uuid) {
                self.sessions.close(id, "it said _*end*_");
            }
            return Outcome::Reply(reply::empty());
        }
        let session = match self.sessions.touch(
            &call.uuid,
            connection,
            call.timeout,
            &self.config.sessions,
            now,
        ) {
            Ok(id) => id,
            Err(refusal) => return Outcome::Reply(reply::err(&refusal.message())),
        };
        if self
            .sessions
            .get(session)
            .is_some_and(|s| s.stepping_call.is_some())
        {
            return Outcome::Reply(reply::err(
                "this client is waiting in sim.step on another connection; simx runs one call at a time per client uuid while it waits",
            ));
        }
        self.call(session, connection, call)
    }

    fn call(&mut self, session: SessionId, connection: ConnectionId, call: ApiCall) -> Outcome {
        let func = call.func.as_str();
        match func {
            "_*executed*_" => return Outcome::Reply(reply::ret(vec![])),
            "zmqRemoteApi.require" => return Outcome::Reply(require(&call.args)),
            "zmqRemoteApi.info" if call.args.first().and_then(Value::as_str) == Some("sim") => {
                return Outcome::Reply(info_reply())
            }
            "zmqRemoteApi.info" => return Outcome::Reply(reply::ret(vec![Value::Null])),
            _ => {}
        }
        let Some(name) = func.strip_prefix("sim.") else {
            return Outcome::Reply(reply::err(&format!("No such function: {func}")));
        };
        let mut ctx = Ctx {
            tree: &self.tree,
            config: &self.config,
            sessions: &mut self.sessions,
            session,
        };
        match dispatch::call(&mut ctx, name, &call.args) {
            None => Outcome::Reply(reply::err(&format!("No such function: {func}"))),
            Some(Err(msg)) => Outcome::Reply(reply::err(&format!("in {func}: {msg}"))),
            Some(Ok(Step::Ret(values))) => Outcome::Reply(reply::ret(values)),
            Some(Ok(Step::Native(native))) => {
                let pending = Pending {
                    session,
                    connection,
                    func: call.func,
                    then: native.then,
                };
                self.native_work(pending, native.calls, native.others, native.delay)
            }
        }
    }

    fn native_work(
        &mut self,
        pending: Pending,
        calls: Vec<Call>,
        others: Vec<(SessionId, Vec<Call>)>,
        delay: Duration,
    ) -> Outcome {
        if pending.then.is_step() {
            if let Some(s) = self.sessions.get_mut(pending.session) {
                s.stepping_call = Some(pending.connection);
            }
        }
        Outcome::Native(NativeWork {
            session: pending.session,
            calls,
            others,
            delay,
            pending,
        })
    }

    /// Continue a call with the simulation's answer to its native calls.
    pub fn resume(&mut self, pending: Pending, answer: &NativeAnswer, now: Instant) -> Outcome {
        let answer = match answer {
            NativeAnswer::Reply(r) => Answer::Reply(r),
            NativeAnswer::Failed(why) => Answer::Failed(why),
        };
        let next = finish(pending.then.clone(), answer, self.config.time_step);
        let alive = self.sessions.get(pending.session).is_some();
        let bytes = match next {
            Next::Again(native) if alive => {
                let p = Pending {
                    then: native.then,
                    ..pending
                };
                return self.native_work(p, native.calls, native.others, native.delay);
            }
            // The client ended while it waited for a step: the step is over for it.
            Next::Again(_) => reply::ret(vec![]),
            Next::Ret(values) => reply::ret(values),
            Next::Encoded(bytes) => bytes,
            Next::Err(msg) => reply::err(&format!("in {}: {msg}", pending.func)),
        };
        if let Some(s) = self.sessions.get_mut(pending.session) {
            s.last_active = now;
            if pending.then.is_step() {
                s.stepping_call = None;
            }
        }
        Outcome::Reply(bytes)
    }
}

/// `zmqRemoteApi.require(name)`: `sim` is the one module simx serves.
fn require(args: &[Value]) -> Vec<u8> {
    match args.first().and_then(Value::as_str) {
        Some("sim") => reply::ret(vec![]),
        Some(other) => reply::err(&format!(
            "module '{other}' not found: simx serves the 'sim' module only"
        )),
        None => reply::err("in zmqRemoteApi.require: the function requires more arguments."),
    }
}
