//! What the native results of a call become: the reply's `ret` values, an
//! error, or another round of native calls (waiting for a step).

use std::time::Duration;

use simx_protocol::{CallResult, PackedF32s, Reply, Value as Native};

use super::Native as NativeStep;
use crate::cbor::{Value, Writer};
use crate::consts::{SIMULATION_ADVANCING_RUNNING, SIMULATION_PAUSED, SIMULATION_STOPPED};
use crate::quat::quaternion_from_euler;

/// How to read a signal's native value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Read {
    /// An int32 signal or int property.
    Int,
    /// A float signal or property.
    Float,
    /// A string: text if it is UTF-8, else bytes (never invalid text, which
    /// the Python client could not decode).
    Text,
    /// A buffer: bytes.
    Bytes,
}

/// What a missing signal or property gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Missing {
    /// `ret: []` (a legacy signal getter: Python gets `None`).
    Nothing,
    /// `ret: [null]` (a property getter with `noError`).
    Null,
    /// An error (a property getter without `noError`).
    Error,
}

/// The continuation of a call waiting for native results.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Then {
    /// Nothing to return; a native error is the call's error.
    Unit,
    /// Nothing to return, whatever happened (pause when stopped, stop).
    Ignore,
    /// A position or Euler angles.
    Vec3,
    /// Euler angles turned into `[x, y, z, w]` (or `[w, x, y, z]`).
    Quaternion {
        /// w first.
        wxyz: bool,
    },
    /// Position, then Euler angles: `[x, y, z, qx, qy, qz, qw]`.
    Pose {
        /// w first.
        wxyz: bool,
    },
    /// A float (a joint position or velocity).
    Float,
    /// `getObjectVelocity`: `[[vx, vy, vz], [wx, wy, wz]]`.
    Velocity,
    /// `readVisionSensor`: `[result, packet1, packet2]`, or `[-1]` on failure.
    Vision,
    /// A signal or property value.
    Signal {
        /// Its kind.
        read: Read,
        /// What a missing one gives.
        missing: Missing,
    },
    /// `setStepping`: the previous level.
    Previous(i64),
    /// `sim.step` in stepping mode: done when the trigger is answered.
    StepDone,
    /// `sim.step` outside stepping mode: done once the step count moves
    /// on from `from` (the first poll learns it) or the simulation is not running.
    AwaitStep {
        /// The step count when the call came.
        from: Option<u64>,
    },
    /// The simulation time, from the reply header.
    SimTime,
    /// The simulation state, from the reply header.
    SimState,
}

impl Then {
    /// Whether this continuation is a `sim.step` under way.
    pub(crate) fn is_step(&self) -> bool {
        matches!(self, Then::StepDone | Then::AwaitStep { .. })
    }
}

/// The native outcome of a request.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Answer<'a> {
    /// The simulation's reply.
    Reply(&'a Reply),
    /// No reply (the connection to the simulation failed or it shut down).
    Failed(&'a str),
}

/// What comes after the native results.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Next {
    /// Reply with these `ret` values.
    Ret(Vec<Value>),
    /// Reply with this reply body, already encoded (a large one).
    Encoded(Vec<u8>),
    /// Reply with this error (without the `in sim.f:` prefix).
    Err(String),
    /// Run these native calls and continue.
    Again(NativeStep),
}

/// How often `sim.step` outside stepping mode looks for the next step.
pub(crate) const STEP_POLL: Duration = Duration::from_millis(5);

/// Turn native results into what comes next; `time_step` in seconds.
pub(crate) fn finish(then: Then, answer: Answer<'_>, time_step: f64) -> Next {
    let reply = match answer {
        Answer::Reply(r) => r,
        Answer::Failed(why) => {
            return match then {
                Then::StepDone | Then::AwaitStep { .. } | Then::Ignore => Next::Ret(vec![]),
                Then::Vision => Next::Ret(vec![Value::from(-1)]),
                _ => Next::Err(format!("simx could not run the call: {why}")),
            }
        }
    };
    match then {
        Then::SimTime => Next::Ret(vec![Value::Float(reply.header.step as f64 * time_step)]),
        Then::SimState => Next::Ret(vec![Value::from(state_of(reply.header.server_state))]),
        Then::AwaitStep { from } => await_step(from, reply),
        Then::StepDone | Then::Ignore => Next::Ret(vec![]),
        Then::Previous(level) => Next::Ret(vec![Value::from(level)]),
        then => from_results(then, &reply.results),
    }
}

/// CoppeliaSim's state for simx's state bits (1 running, 2 paused).
fn state_of(bits: u8) -> i64 {
    match bits {
        0 => SIMULATION_STOPPED,
        b if b & 2 != 0 => SIMULATION_PAUSED,
        _ => SIMULATION_ADVANCING_RUNNING,
    }
}

fn await_step(from: Option<u64>, reply: &Reply) -> Next {
    let running = reply.header.server_state == 1;
    match from {
        Some(step) if !running || reply.header.step != step => Next::Ret(vec![]),
        None if !running => Next::Ret(vec![]),
        _ => Next::Again(NativeStep {
            calls: Vec::new(),
            others: Vec::new(),
            then: Then::AwaitStep {
                from: from.or(Some(reply.header.step)),
            },
            delay: STEP_POLL,
        }),
    }
}

fn from_results(then: Then, results: &[CallResult]) -> Next {
    let expected = format!("{then:?}");
    let unexpected = |what: &str| {
        Next::Err(format!(
            "simx answered {what} where {expected} was expected"
        ))
    };
    let vec3 = |r: Option<&CallResult>| match r {
        Some(CallResult::Ok(Native::Vec3(v))) => Ok(*v),
        Some(CallResult::Err(e)) => Err(Next::Err(e.clone())),
        other => Err(unexpected(&format!("{other:?}"))),
    };
    match then {
        Then::Unit => match results.first() {
            Some(CallResult::Err(e)) => Next::Err(e.clone()),
            _ => Next::Ret(vec![]),
        },
        Then::Vec3 => {
            vec3(results.first()).map_or_else(|e| e, |v| Next::Ret(vec![Value::from(&v[..])]))
        }
        Then::Quaternion { wxyz } => vec3(results.first()).map_or_else(
            |e| e,
            |e| {
                Next::Ret(vec![Value::from(
                    &order(quaternion_from_euler(e), wxyz)[..],
                )])
            },
        ),
        Then::Pose { wxyz } => match (vec3(results.first()), vec3(results.get(1))) {
            (Ok(p), Ok(e)) => {
                let mut pose = p.to_vec();
                pose.extend(order(quaternion_from_euler(e), wxyz));
                Next::Ret(vec![Value::from(&pose[..])])
            }
            (Err(e), _) | (_, Err(e)) => e,
        },
        Then::Float => match results.first() {
            Some(CallResult::Ok(Native::Float(x))) => Next::Ret(vec![Value::Float(*x)]),
            Some(CallResult::Err(e)) => Next::Err(e.clone()),
            other => unexpected(&format!("{other:?}")),
        },
        Then::Velocity => match results.first() {
            Some(CallResult::Ok(Native::Velocity { linear, angular })) => {
                Next::Ret(vec![Value::from(&linear[..]), Value::from(&angular[..])])
            }
            Some(CallResult::Err(e)) => Next::Err(e.clone()),
            other => unexpected(&format!("{other:?}")),
        },
        Then::Vision => vision(results.first()),
        Then::Signal { read, missing } => signal(read, missing, results.first()),
        _ => unexpected("results"),
    }
}

fn order([x, y, z, w]: [f64; 4], wxyz: bool) -> [f64; 4] {
    if wxyz {
        [w, x, y, z]
    } else {
        [x, y, z, w]
    }
}

/// `[detection, packet1, packet2, …]`, at least two packets; `[-1]` when
/// the sensor gave nothing (never handled, or not a sensor), as
/// CoppeliaSim's `sim.readVisionSensor` does. Encoded straight from the
/// native floats: a fastHokuyo packet of 1,370 floats as a tree of
/// [`Value`]s would cost more to build, encode and free than to send.
fn vision(result: Option<&CallResult>) -> Next {
    let Some(CallResult::Ok(Native::Vision { detection, packets })) = result else {
        return Next::Ret(vec![Value::from(-1)]);
    };
    let floats: usize = packets.iter().map(PackedF32s::len).sum();
    let mut w = Writer::with_capacity(16 + 9 * floats + 9 * packets.len());
    let items = 1 + packets.len().max(2);
    w.map(1).value(&Value::text("ret")).array(items);
    w.value(&Value::from(i32::from(*detection)));
    for p in packets {
        w.floats(p.iter().map(f64::from));
    }
    for _ in packets.len()..2 {
        w.array(0);
    }
    Next::Encoded(w.into_bytes())
}

fn signal(read: Read, missing: Missing, result: Option<&CallResult>) -> Next {
    let value = match (read, result) {
        (Read::Int, Some(CallResult::Ok(Native::Int(i)))) => Value::from(*i),
        (Read::Float, Some(CallResult::Ok(Native::Float(x)))) => Value::Float(*x),
        (Read::Text, Some(CallResult::Ok(Native::Bytes(b)))) => {
            match String::from_utf8(b.clone()) {
                Ok(s) => Value::Text(s),
                Err(e) => Value::Bytes(e.into_bytes()),
            }
        }
        (Read::Bytes, Some(CallResult::Ok(Native::Bytes(b)))) => Value::Bytes(b.clone()),
        // The name was checked before the call, so a refusal means "no such signal".
        _ => {
            return match missing {
                Missing::Nothing => Next::Ret(vec![]),
                Missing::Null => Next::Ret(vec![Value::Null]),
                Missing::Error => Next::Err("property is unknown.".into()),
            }
        }
    };
    Next::Ret(vec![value])
}
