//! Legacy requests onto simx calls, and simx results back into the pure
//! data the legacy client decodes (CoppeliaRobotics/remoteApi, extApi.c:
//! what each `simx*` function reads from its reply).
//!
//! This is the one file that knows both [`LegacyRequest`] and
//! [`simx_protocol::Call`]: when the server grows a call (setting a pose,
//! appending to a string signal), one arm here changes from "not served"
//! to a mapping.

use simx_protocol::{Call, CallResult, PackedF32s, SignalValue, Value};

use crate::ids::{
    BOOLPARAM_WAITING_FOR_TRIGGER, FLOATPARAM_JOINT_VELOCITY, INTPARAM_PROGRAM_VERSION,
};
use crate::request::{LegacyRequest, SignalKind, SimulationControl};

/// How a request is answered.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Planned {
    /// By running these calls, then shaping their results.
    Native {
        /// The calls, in order (one, or two for get-and-clear).
        calls: Vec<Call>,
        /// What the reply's pure data is made of.
        shape: Shape,
    },
    /// By the session alone: the kill command.
    Answered,
    /// Not at all: the reply carries status bit 0 and this reason.
    Refused(String),
}

/// What a reply's pure data is made of, given its calls' results.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Shape {
    /// No pure data (sets, controls).
    Nothing,
    /// An i32 from [`Value::Handle`].
    Handle,
    /// An i32 from [`Value::Int`].
    Int,
    /// An f32 from [`Value::Float`].
    Float,
    /// Three f32 from [`Value::Vec3`].
    Vec3,
    /// Four f32 (x, y, z, w) from the Euler angles of a [`Value::Vec3`].
    Quaternion,
    /// The raw bytes of [`Value::Bytes`].
    Bytes,
    /// The `simxReadVisionSensor` layout from [`Value::Vision`].
    Vision,
    /// A constant i32 once the call succeeded (the program version).
    Const(i32),
    /// 1 if this connection is in stepping mode and the simulation runs
    /// (not paused, not stopped), else 0.
    WaitingForTrigger,
    /// No pure data; on success stepping mode is now as given.
    Synchronous(bool),
    /// No pure data; on success a step ran after this message's commands.
    Trigger,
}

/// What the session knows when it shapes results.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ShapeContext {
    /// The connection is in stepping mode.
    pub synchronous: bool,
    /// Server state bits after the calls ran (1: not stopped, 2: paused).
    pub server_state: u8,
}

/// The program version answered to `simxGetIntegerParameter(1)` unless
/// configured: V-REP 3.6.2 (x.y.z as x·10000 + y·100 + z), the last
/// release under the V-REP name. Clients only time this call.
pub const DEFAULT_PROGRAM_VERSION: i32 = 30602;

/// How `request` is answered. `program_version` is the value of integer
/// parameter 1.
pub(crate) fn plan(request: &LegacyRequest, program_version: i32) -> Planned {
    use LegacyRequest as R;
    let one = |call: Call, shape: Shape| Planned::Native {
        calls: vec![call],
        shape,
    };
    match request {
        R::Synchronous { enable } => one(
            Call::Synchronous { enable: *enable },
            Shape::Synchronous(*enable),
        ),
        R::SynchronousTrigger => one(Call::SynchronousTrigger, Shape::Trigger),
        R::Kill => Planned::Answered,
        R::Simulation(control) => one(simulation_call(*control), Shape::Nothing),
        R::GetObjectHandle { name } => {
            one(Call::GetObjectHandle { name: name.clone() }, Shape::Handle)
        }
        R::GetObjectPosition {
            object,
            relative_to,
        } => one(
            Call::GetObjectPosition {
                object: *object,
                relative_to: *relative_to,
            },
            Shape::Vec3,
        ),
        R::GetObjectOrientation {
            object,
            relative_to,
        } => one(orientation(*object, *relative_to), Shape::Vec3),
        R::GetObjectQuaternion {
            object,
            relative_to,
        } => one(orientation(*object, *relative_to), Shape::Quaternion),
        R::GetJointPosition { joint } => {
            one(Call::GetJointPosition { joint: *joint }, Shape::Float)
        }
        R::SetJointTargetVelocity { joint, velocity } => one(
            Call::SetJointTargetVelocity {
                joint: *joint,
                velocity: f64::from(*velocity),
            },
            Shape::Nothing,
        ),
        R::ReadVisionSensor { sensor } => {
            one(Call::ReadVisionSensor { sensor: *sensor }, Shape::Vision)
        }
        R::GetBooleanParameter { parameter } if *parameter == BOOLPARAM_WAITING_FOR_TRIGGER => {
            one(Call::Ping, Shape::WaitingForTrigger)
        }
        R::GetIntegerParameter { parameter } if *parameter == INTPARAM_PROGRAM_VERSION => {
            one(Call::Ping, Shape::Const(program_version))
        }
        R::GetObjectFloatParameter { object, parameter }
            if *parameter == FLOATPARAM_JOINT_VELOCITY =>
        {
            one(Call::GetJointVelocity { joint: *object }, Shape::Float)
        }
        _ => plan_signal(request),
    }
}

fn orientation(object: i32, relative_to: i32) -> Call {
    Call::GetObjectOrientation {
        object,
        relative_to,
    }
}

fn simulation_call(control: SimulationControl) -> Call {
    match control {
        SimulationControl::Start => Call::StartSimulation,
        SimulationControl::Pause => Call::PauseSimulation,
        SimulationControl::Stop => Call::StopSimulation,
    }
}

/// The signal requests, and the refusal of everything else.
fn plan_signal(request: &LegacyRequest) -> Planned {
    use LegacyRequest as R;
    let one = |call: Call, shape: Shape| Planned::Native {
        calls: vec![call],
        shape,
    };
    let set = |name: &String, value: SignalValue| {
        one(
            Call::SetSignal {
                name: name.clone(),
                value,
            },
            Shape::Nothing,
        )
    };
    match request {
        R::GetSignal { kind, name } => {
            let shape = match kind {
                SignalKind::Integer => Shape::Int,
                SignalKind::Float => Shape::Float,
                SignalKind::String => Shape::Bytes,
            };
            one(get_call(*kind, name.clone()), shape)
        }
        R::ClearSignal { kind, name } => one(clear_call(*kind, name.clone()), Shape::Nothing),
        R::SetIntegerSignal { name, value } => set(name, SignalValue::Integer(*value)),
        R::SetFloatSignal { name, value } => set(name, SignalValue::Float(f64::from(*value))),
        R::SetStringSignal { name, value } => set(name, SignalValue::String(value.clone())),
        R::GetAndClearStringSignal { name } => Planned::Native {
            calls: vec![
                get_call(SignalKind::String, name.clone()),
                clear_call(SignalKind::String, name.clone()),
            ],
            shape: Shape::Bytes,
        },
        other => Planned::Refused(refusal(other)),
    }
}

/// The native signal namespace of a legacy one.
fn native_kind(kind: SignalKind) -> simx_protocol::SignalKind {
    match kind {
        SignalKind::Integer => simx_protocol::SignalKind::Integer,
        SignalKind::Float => simx_protocol::SignalKind::Float,
        SignalKind::String => simx_protocol::SignalKind::String,
    }
}

fn get_call(kind: SignalKind, name: String) -> Call {
    Call::GetSignal {
        kind: native_kind(kind),
        name,
    }
}

fn clear_call(kind: SignalKind, name: String) -> Call {
    Call::ClearSignal {
        kind: native_kind(kind),
        name,
    }
}

fn refusal(request: &LegacyRequest) -> String {
    match request {
        LegacyRequest::Unknown { id } => format!("command {id:#06x} is not known"),
        LegacyRequest::Malformed { id, why } => format!("command {id:#06x}: {why}"),
        LegacyRequest::GetBooleanParameter { parameter } => {
            format!("boolean parameter {parameter} is not served (only 45)")
        }
        LegacyRequest::GetIntegerParameter { parameter } => {
            format!("integer parameter {parameter} is not served (only 1)")
        }
        other => format!("not served by this server: {other:?}")
            .chars()
            .take(200)
            .collect(),
    }
}

/// The status (true: success) and pure data of a reply, from the results
/// of its calls. Any failed call fails the reply; a value of the wrong
/// type (a server bug) fails it too rather than sending garbage.
pub(crate) fn shape_results(
    shape: Shape,
    results: &[CallResult],
    context: ShapeContext,
) -> (bool, Vec<u8>) {
    if results.iter().any(|r| matches!(r, CallResult::Err(_))) {
        return (false, Vec::new());
    }
    let value = match results.first() {
        Some(CallResult::Ok(v)) => v,
        _ => &Value::None,
    };
    match shape_value(shape, value, context) {
        Some(pure) => (true, pure),
        None => (false, Vec::new()),
    }
}

fn shape_value(shape: Shape, value: &Value, context: ShapeContext) -> Option<Vec<u8>> {
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    Some(match (shape, value) {
        (Shape::Nothing | Shape::Synchronous(_) | Shape::Trigger, _) => Vec::new(),
        (Shape::Handle, Value::Handle(h)) | (Shape::Int, Value::Int(h)) => h.to_le_bytes().to_vec(),
        (Shape::Float, Value::Float(x)) => f32s(&[*x as f32]),
        (Shape::Vec3, Value::Vec3(v)) => f32s(&v.map(|x| x as f32)),
        (Shape::Quaternion, Value::Vec3(euler)) => f32s(&quaternion_of_euler(*euler)),
        (Shape::Bytes, Value::Bytes(b)) => b.clone(),
        (Shape::Vision, Value::Vision { detection, packets }) => vision_pure(*detection, packets),
        (Shape::Const(v), _) => v.to_le_bytes().to_vec(),
        (Shape::WaitingForTrigger, _) => {
            let running = context.server_state & 0b11 == 0b01;
            i32::from(context.synchronous && running)
                .to_le_bytes()
                .to_vec()
        }
        _ => return None,
    })
}

/// The unit quaternion (x, y, z, w) of V-REP Euler angles (α, β, γ), i.e.
/// of R = Rx(α)·Ry(β)·Rz(γ): the product qx(α)·qy(β)·qz(γ).
pub(crate) fn quaternion_of_euler([a, b, g]: [f64; 3]) -> [f32; 4] {
    let half = |t: f64| (libm::sin(t / 2.0), libm::cos(t / 2.0));
    let ((sa, ca), (sb, cb), (sg, cg)) = (half(a), half(b), half(g));
    // qx·qy = (sa·cb, ca·sb, sa·sb, ca·cb); then times qz = (0, 0, sg, cg).
    let (x1, y1, z1, w1) = (sa * cb, ca * sb, sa * sb, ca * cb);
    let x = x1 * cg + y1 * sg;
    let y = y1 * cg - x1 * sg;
    let z = z1 * cg + w1 * sg;
    let w = w1 * cg - z1 * sg;
    [x as f32, y as f32, z as f32, w as f32]
}

/// `simxReadVisionSensor`'s pure data: u8 detection state, i32 packet
/// count, the i32 value count of each packet, then every value as f32.
fn vision_pure(detection: bool, packets: &[PackedF32s]) -> Vec<u8> {
    let values: usize = packets.iter().map(PackedF32s::len).sum();
    let mut out = Vec::with_capacity(5 + 4 * packets.len() + 4 * values);
    out.push(u8::from(detection));
    out.extend_from_slice(&(packets.len() as i32).to_le_bytes());
    for p in packets {
        out.extend_from_slice(&(p.len() as i32).to_le_bytes());
    }
    // The packets are already little-endian f32s: one copy each.
    for p in packets {
        out.extend_from_slice(p.as_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests;
