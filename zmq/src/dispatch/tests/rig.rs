//! A small fake of the native simulation task, and a rig that drives the
//! hub against it.

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use simx_protocol::{
    Call, CallResult, Reply, ReplyHeader, SignalKind, SignalValue, Value as Native,
};

use crate::cbor::{decode, encode, CborLimits, Value};
use crate::hub::{Hub, HubConfig, NativeAnswer, NativeWork, Outcome};
use crate::session::{ConnectionId, SessionEvent, SessionId};
use crate::tree::{ObjectNode, ObjectTree};

/// `youBot` (0) with parts 1…4, `youBot#0` (10) with parts 11…14, `Wall1` (20).
fn tree() -> ObjectTree {
    let parts = [
        "youBot_center",
        "rollingJoint_fl",
        "fastHokuyo_sensor1",
        "fastHokuyo_sensor2",
    ];
    let mut nodes = Vec::new();
    for (root, suffix) in [(0, ""), (10, "#0")] {
        nodes.extend(ObjectNode::youbot(root, suffix, &parts));
    }
    nodes.push(ObjectNode::root(20, "Wall1"));
    ObjectTree::new(nodes).unwrap()
}

pub(super) const DT: f64 = 0.05;

/// A fake simulation: state bits, steps, signals, synchronous sessions.
#[derive(Default)]
pub(super) struct FakeSim {
    pub(super) state: u8,
    pub(super) step: u64,
    pub(super) signals: BTreeMap<(SignalKind, String), SignalValue>,
    pub(super) synchronous: BTreeSet<SessionId>,
    /// Steps the fake takes by itself before answering each empty request,
    /// while no session is synchronous.
    pub(super) free_steps_per_poll: u64,
}

impl FakeSim {
    pub(super) fn answer(&mut self, session: SessionId, calls: &[Call]) -> Reply {
        if calls.is_empty() && self.state == 1 && self.synchronous.is_empty() {
            self.step += self.free_steps_per_poll;
        }
        let results = calls.iter().map(|c| self.call(session, c)).collect();
        Reply {
            seq: 0,
            header: ReplyHeader {
                step: self.step,
                sim_time_ms: 0,
                server_state: self.state,
                digest: 0,
            },
            results,
            streams: Vec::new(),
        }
    }

    fn call(&mut self, session: SessionId, call: &Call) -> CallResult {
        let ok = CallResult::Ok;
        let none = || CallResult::Err("no such signal".into());
        match call {
            Call::GetObjectPosition {
                object,
                relative_to,
            } => ok(Native::Vec3([
                f64::from(*object),
                f64::from(*relative_to),
                0.5,
            ])),
            Call::GetObjectOrientation { object, .. } => {
                ok(Native::Vec3([0.0, 0.0, f64::from(*object) * 0.1]))
            }
            Call::SetJointTargetVelocity { velocity, .. } if velocity.is_finite() => {
                ok(Native::None)
            }
            Call::SetJointTargetVelocity { .. } => CallResult::Err("not finite".into()),
            Call::GetJointPosition { joint } => ok(Native::Float(f64::from(*joint) * 0.01)),
            Call::GetJointVelocity { joint } => ok(Native::Float(f64::from(*joint) * -0.5)),
            Call::GetObjectVelocity { object } => ok(Native::Velocity {
                linear: [f64::from(*object), 0.25, 0.0],
                angular: [0.0, 0.0, -1.5],
            }),
            Call::ReadVisionSensor {
                sensor: 3 | 4 | 13 | 14,
            } => ok(Native::Vision {
                detection: true,
                packets: vec![vec![0.5; 15].into(), vec![342.0, 1.0, 0.1, 0.2].into()],
            }),
            Call::ReadVisionSensor { .. } => CallResult::Err("not a Hokuyo sensor".into()),
            Call::SetSignal { name, value } => {
                self.signals
                    .insert((value.kind(), name.clone()), value.clone());
                ok(Native::None)
            }
            Call::GetSignal { kind, name } => {
                self.signals
                    .get(&(*kind, name.clone()))
                    .map_or_else(none, |v| match v {
                        SignalValue::Integer(i) => ok(Native::Int(*i)),
                        SignalValue::Float(f) => ok(Native::Float(*f)),
                        SignalValue::String(b) => ok(Native::Bytes(b.clone())),
                    })
            }
            Call::ClearSignal { kind, name } => {
                self.signals.remove(&(*kind, name.clone()));
                ok(Native::None)
            }
            Call::StartSimulation => {
                self.state = 1;
                ok(Native::None)
            }
            Call::PauseSimulation if self.state == 0 => CallResult::Err("not running".into()),
            Call::PauseSimulation => {
                self.state = 3;
                ok(Native::None)
            }
            Call::StopSimulation => {
                (self.state, self.step) = (0, 0);
                ok(Native::None)
            }
            Call::Synchronous { enable } => {
                if *enable {
                    self.synchronous.insert(session);
                } else {
                    self.synchronous.remove(&session);
                }
                ok(Native::None)
            }
            Call::SynchronousTrigger if self.state == 1 && self.synchronous.contains(&session) => {
                self.step += 1;
                ok(Native::None)
            }
            Call::SynchronousTrigger => CallResult::Err("not synchronous or not running".into()),
            other => CallResult::Err(format!("the fake does not answer {other:?}")),
        }
    }
}

/// One native work item: the caller, its calls, the other sessions' calls, the delay.
type Work = (SessionId, Vec<Call>, Vec<(SessionId, Vec<Call>)>, Duration);

pub(super) struct Rig {
    pub(super) hub: Hub,
    pub(super) sim: FakeSim,
    pub(super) now: Instant,
    pub(super) events: Vec<SessionEvent>,
    /// Every native work item seen, for tests about what was sent.
    pub(super) works: Vec<Work>,
}

impl Rig {
    pub(super) fn new() -> Rig {
        Rig {
            hub: Hub::new(tree(), HubConfig::new(DT)),
            // A free-running simulation: it steps between any two polls.
            sim: FakeSim {
                free_steps_per_poll: 1,
                ..FakeSim::default()
            },
            now: Instant::now(),
            events: Vec::new(),
            works: Vec::new(),
        }
    }

    /// Send one request from client `uuid` on connection `conn` and drive it to its reply.
    pub(super) fn raw(&mut self, conn: ConnectionId, body: &[u8]) -> Value {
        let mut outcome = self.hub.handle(conn, body, self.now);
        loop {
            self.events.extend(self.hub.take_events());
            match outcome {
                Outcome::Reply(bytes) => return decode(&bytes, &CborLimits::default()).unwrap(),
                Outcome::Native(NativeWork {
                    session,
                    calls,
                    others,
                    delay,
                    pending,
                }) => {
                    self.now += delay;
                    let reply = self.sim.answer(session, &calls);
                    for (s, c) in &others {
                        self.sim.answer(*s, c);
                    }
                    self.works.push((session, calls, others, delay));
                    outcome = self
                        .hub
                        .resume(pending, &NativeAnswer::Reply(reply), self.now);
                }
            }
        }
    }

    pub(super) fn call_as(&mut self, conn: u64, uuid: &str, func: &str, args: Vec<Value>) -> Value {
        let n = args.len() as i64;
        let req = Value::map([
            ("func", Value::text(func)),
            ("args", Value::Array(args)),
            ("argsL", Value::from(n)),
            ("uuid", Value::text(uuid)),
        ]);
        self.raw(ConnectionId(conn), &encode(&req))
    }

    pub(super) fn call(&mut self, func: &str, args: Vec<Value>) -> Value {
        self.call_as(1, "uuid-a", func, args)
    }

    /// The `ret` array of a reply that must succeed.
    pub(super) fn ret(&mut self, func: &str, args: Vec<Value>) -> Vec<Value> {
        match self.call(func, args) {
            Value::Map(m) if m.len() == 1 && m[0].0.as_str() == Some("ret") => match &m[0].1 {
                Value::Array(v) => v.clone(),
                other => panic!("ret is {other:?}"),
            },
            other => panic!("{func}: {other:?}"),
        }
    }

    pub(super) fn err(&mut self, func: &str, args: Vec<Value>) -> String {
        let reply = self.call(func, args);
        reply
            .get("err")
            .and_then(Value::as_str)
            .unwrap_or_else(|| panic!("{func}: {reply:?}"))
            .to_string()
    }
}

pub(super) fn t(s: &str) -> Value {
    Value::text(s)
}

pub(super) fn i(n: i64) -> Value {
    Value::from(n)
}

pub(super) fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a
            .iter()
            .map(|x| {
                if let Value::Float(f) = x {
                    *f
                } else {
                    panic!("{x:?}")
                }
            })
            .collect(),
        other => panic!("{other:?}"),
    }
}
