//! What a legacy command asks of the world, typed: the abstract requests
//! that the thesis's MATLAB code, the TRS youBot toolbox and DQ Robotics
//! send (command data and pure data layouts: CoppeliaRobotics/remoteApi,
//! extApi.c, one `simx*` function each; simExtRemoteApi simxCmd.cpp).
//!
//! Parsing knows nothing of the simx server; the private `native` module
//! maps these requests onto its calls.

use crate::command::{data_class, DataClass};
use crate::header::i32_at;
use crate::ids::*;

/// The three signal types of the legacy API.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalKind {
    /// Integer (`simx*IntegerSignal`).
    Integer,
    /// Float (`simx*FloatSignal`).
    Float,
    /// String: raw bytes (`simx*StringSignal`).
    String,
}

/// `simxStartSimulation` / `simxPauseSimulation` / `simxStopSimulation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimulationControl {
    /// Start or resume.
    Start,
    /// Pause.
    Pause,
    /// Stop (the scene returns to its initial state).
    Stop,
}

/// One legacy command as a world request. Handles are V-REP object
/// handles (−1 as a frame: the world); lengths in metres, angles in
/// radians, Euler angles as V-REP's (R = Rx(α)·Ry(β)·Rz(γ)), quaternions
/// as (x, y, z, w).
#[derive(Debug, Clone, PartialEq)]
pub enum LegacyRequest {
    /// Stepping mode on or off for this connection.
    Synchronous {
        /// On.
        enable: bool,
    },
    /// Run one step once every stepping client has triggered.
    SynchronousTrigger,
    /// `simxFinish`: answer this message, then close.
    Kill,
    /// Start, pause or stop the simulation.
    Simulation(SimulationControl),
    /// A handle by object name.
    GetObjectHandle {
        /// The name as sent (no NUL).
        name: String,
    },
    /// Position of `object` in the frame of `relative_to` (m).
    GetObjectPosition {
        /// Object.
        object: i32,
        /// Frame.
        relative_to: i32,
    },
    /// Euler angles of `object` in the frame of `relative_to` (rad).
    GetObjectOrientation {
        /// Object.
        object: i32,
        /// Frame.
        relative_to: i32,
    },
    /// Unit quaternion (x, y, z, w) of `object` in the frame of `relative_to`.
    GetObjectQuaternion {
        /// Object.
        object: i32,
        /// Frame.
        relative_to: i32,
    },
    /// Move `object` to `position` in the frame of `relative_to`.
    SetObjectPosition {
        /// Object.
        object: i32,
        /// Frame.
        relative_to: i32,
        /// Position, m.
        position: [f32; 3],
    },
    /// Turn `object` to Euler angles `euler` in the frame of `relative_to`.
    SetObjectOrientation {
        /// Object.
        object: i32,
        /// Frame.
        relative_to: i32,
        /// Euler angles, rad.
        euler: [f32; 3],
    },
    /// Turn `object` to `quaternion` in the frame of `relative_to`.
    SetObjectQuaternion {
        /// Object.
        object: i32,
        /// Frame.
        relative_to: i32,
        /// (x, y, z, w).
        quaternion: [f32; 4],
    },
    /// A joint's position (rad or m).
    GetJointPosition {
        /// Joint.
        joint: i32,
    },
    /// Set a joint's position at once (rad or m).
    SetJointPosition {
        /// Joint.
        joint: i32,
        /// Position.
        position: f32,
    },
    /// A joint's target velocity (rad/s or m/s).
    SetJointTargetVelocity {
        /// Joint.
        joint: i32,
        /// Target velocity.
        velocity: f32,
    },
    /// A joint's target position (rad or m).
    SetJointTargetPosition {
        /// Joint.
        joint: i32,
        /// Target position.
        position: f32,
    },
    /// The force or torque a joint applies (N or N·m).
    GetJointForce {
        /// Joint.
        joint: i32,
    },
    /// A joint's maximum force or torque (N or N·m).
    SetJointForce {
        /// Joint.
        joint: i32,
        /// Force.
        force: f32,
    },
    /// A float parameter of an object (DQ reads 2012, a joint's velocity).
    GetObjectFloatParameter {
        /// Object.
        object: i32,
        /// `sim_*floatparam_*` id.
        parameter: i32,
    },
    /// A vision sensor's detection state and auxiliary packets.
    ReadVisionSensor {
        /// Sensor.
        sensor: i32,
    },
    /// A boolean simulator parameter (45: waiting for a trigger).
    GetBooleanParameter {
        /// `sim_boolparam_*` id.
        parameter: i32,
    },
    /// An integer simulator parameter (1: program version, the ping).
    GetIntegerParameter {
        /// `sim_intparam_*` id.
        parameter: i32,
    },
    /// Read a signal.
    GetSignal {
        /// Its type.
        kind: SignalKind,
        /// Its name.
        name: String,
    },
    /// Set an integer signal.
    SetIntegerSignal {
        /// Name.
        name: String,
        /// Value.
        value: i32,
    },
    /// Set a float signal.
    SetFloatSignal {
        /// Name.
        name: String,
        /// Value.
        value: f32,
    },
    /// Set a string signal.
    SetStringSignal {
        /// Name.
        name: String,
        /// Raw value (any bytes, NUL included).
        value: Vec<u8>,
    },
    /// Append to a string signal.
    AppendStringSignal {
        /// Name.
        name: String,
        /// Bytes to append.
        value: Vec<u8>,
    },
    /// Clear a signal (an empty name: every signal of that type).
    ClearSignal {
        /// Its type.
        kind: SignalKind,
        /// Its name.
        name: String,
    },
    /// Read a string signal and clear it (`simxGetAndClearStringSignal`,
    /// `simxReadStringStream`).
    GetAndClearStringSignal {
        /// Name.
        name: String,
    },
    /// Call a function of a script.
    CallScriptFunction {
        /// Script type (0 main, 1 child, 6 customization).
        script_type: i32,
        /// The object the script is attached to.
        script: String,
        /// The function.
        function: String,
        /// The packed arguments (four i32 counts, then ints, floats, strings
        /// and a buffer; extApi.c `simxCallScriptFunction`), as sent.
        arguments: Vec<u8>,
    },
    /// Handles and data of a group of objects.
    GetObjectGroupData {
        /// `sim_object_*_type`.
        object_type: i32,
        /// What to return.
        data_type: i32,
    },
    /// A command id this crate does not know.
    Unknown {
        /// The id.
        id: u16,
    },
    /// A known command whose data does not hold what the command needs
    /// (a short value, a name that is not UTF-8).
    Malformed {
        /// The id.
        id: u16,
        /// What is wrong.
        why: String,
    },
}

/// Reads the pure data of a command, refusing short input by name.
struct Pure<'a> {
    id: u16,
    bytes: &'a [u8],
}

impl Pure<'_> {
    fn need(&self, n: usize, what: &str) -> Result<(), LegacyRequest> {
        if self.bytes.len() >= n {
            return Ok(());
        }
        Err(LegacyRequest::Malformed {
            id: self.id,
            why: format!(
                "{what} needs {n} bytes of pure data, got {}",
                self.bytes.len()
            ),
        })
    }

    fn i32(&self, at: usize, what: &str) -> Result<i32, LegacyRequest> {
        self.need(at + 4, what)?;
        Ok(i32_at(self.bytes, at))
    }

    fn f32s<const N: usize>(&self, at: usize, what: &str) -> Result<[f32; N], LegacyRequest> {
        self.need(at + 4 * N, what)?;
        Ok(std::array::from_fn(|i| {
            f32::from_bits(i32_at(self.bytes, at + 4 * i) as u32)
        }))
    }
}

/// The UTF-8 text of a NUL-terminated command-data string starting at
/// `from`, and where the next one starts.
fn string_at(id: u16, data: &[u8], from: usize) -> Result<(String, usize), LegacyRequest> {
    let rest = data.get(from..).unwrap_or_default();
    let len = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
    match std::str::from_utf8(&rest[..len]) {
        Ok(s) => Ok((s.to_owned(), from + len + 1)),
        Err(e) => Err(LegacyRequest::Malformed {
            id,
            why: format!("a name must be UTF-8: {e}"),
        }),
    }
}

impl LegacyRequest {
    /// The request a complete command makes. `data` is its command data
    /// (as [`crate::decode_message`] cut it) and `pure` its whole pure data.
    pub fn parse(id: u16, data: &[u8], pure: &[u8]) -> LegacyRequest {
        let int = |at: usize| data_int(id, data, at);
        let parsed = match data_class(id) {
            DataClass::Null | DataClass::Unknown => Ok(parse_null(id)),
            DataClass::OneInt => {
                int(0).and_then(|a| parse_one_int(id, a, &Pure { id, bytes: pure }))
            }
            DataClass::TwoInts => int(0).and_then(|a| Ok(parse_two_ints(id, a, int(4)?))),
            DataClass::OneString => {
                string_at(id, data, 0).map(|(name, _)| parse_string(id, name, pure))
            }
            DataClass::IntTwoStrings => parse_script_call(id, data, pure),
        };
        parsed.unwrap_or_else(|malformed| malformed)
    }
}

/// The i32 at `at` in command data `data`.
fn data_int(id: u16, data: &[u8], at: usize) -> Result<i32, LegacyRequest> {
    match data.get(at..at + 4) {
        Some(b) => Ok(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        None => Err(LegacyRequest::Malformed {
            id,
            why: format!("command data of {} bytes has no i32 at {at}", data.len()),
        }),
    }
}

fn parse_null(id: u16) -> LegacyRequest {
    match id {
        SYNCHRONOUS_ENABLE => LegacyRequest::Synchronous { enable: true },
        SYNCHRONOUS_DISABLE => LegacyRequest::Synchronous { enable: false },
        SYNCHRONOUS_TRIGGER => LegacyRequest::SynchronousTrigger,
        KILL_CONNECTION => LegacyRequest::Kill,
        _ => LegacyRequest::Unknown { id },
    }
}

fn parse_one_int(id: u16, a: i32, pure: &Pure<'_>) -> Result<LegacyRequest, LegacyRequest> {
    use LegacyRequest as R;
    let (object, joint, sensor) = (a, a, a);
    Ok(match id {
        GET_JOINT_POSITION => R::GetJointPosition { joint },
        SET_JOINT_POSITION => R::SetJointPosition {
            joint,
            position: pure.f32s::<1>(0, "a joint position")?[0],
        },
        SIMULATION_CONTROL => simulation_control(a)?,
        SET_JOINT_TARGET_VELOCITY => R::SetJointTargetVelocity {
            joint,
            velocity: pure.f32s::<1>(0, "a target velocity")?[0],
        },
        SET_JOINT_TARGET_POSITION => R::SetJointTargetPosition {
            joint,
            position: pure.f32s::<1>(0, "a target position")?[0],
        },
        GET_JOINT_FORCE => R::GetJointForce { joint },
        SET_JOINT_FORCE => R::SetJointForce {
            joint,
            force: pure.f32s::<1>(0, "a force")?[0],
        },
        READ_VISION_SENSOR => R::ReadVisionSensor { sensor },
        GET_OBJECT_ORIENTATION_OLD => R::GetObjectOrientation {
            object,
            relative_to: pure.i32(0, "a relative frame")?,
        },
        GET_OBJECT_POSITION_OLD => R::GetObjectPosition {
            object,
            relative_to: pure.i32(0, "a relative frame")?,
        },
        _ => return parse_pose_set(id, a, pure),
    })
}

/// The one-int commands that set a pose, and the parameter reads.
fn parse_pose_set(id: u16, object: i32, pure: &Pure<'_>) -> Result<LegacyRequest, LegacyRequest> {
    use LegacyRequest as R;
    Ok(match id {
        SET_OBJECT_ORIENTATION => R::SetObjectOrientation {
            object,
            relative_to: pure.i32(0, "a relative frame")?,
            euler: pure.f32s(4, "Euler angles")?,
        },
        SET_OBJECT_POSITION => R::SetObjectPosition {
            object,
            relative_to: pure.i32(0, "a relative frame")?,
            position: pure.f32s(4, "a position")?,
        },
        SET_OBJECT_QUATERNION => R::SetObjectQuaternion {
            object,
            relative_to: pure.i32(0, "a relative frame")?,
            quaternion: pure.f32s(4, "a quaternion")?,
        },
        GET_BOOLEAN_PARAMETER => R::GetBooleanParameter { parameter: object },
        GET_INTEGER_PARAMETER => R::GetIntegerParameter { parameter: object },
        _ => R::Unknown { id },
    })
}

fn simulation_control(what: i32) -> Result<LegacyRequest, LegacyRequest> {
    Ok(LegacyRequest::Simulation(match what {
        0 => SimulationControl::Start,
        1 => SimulationControl::Pause,
        2 => SimulationControl::Stop,
        other => {
            return Err(LegacyRequest::Malformed {
                id: SIMULATION_CONTROL,
                why: format!("simulation control {other} is none of 0 start, 1 pause, 2 stop"),
            })
        }
    }))
}

fn parse_two_ints(id: u16, a: i32, b: i32) -> LegacyRequest {
    use LegacyRequest as R;
    let (object, relative_to) = (a, b);
    match id {
        GET_OBJECT_FLOAT_PARAMETER => R::GetObjectFloatParameter {
            object,
            parameter: b,
        },
        GET_OBJECT_GROUP_DATA => R::GetObjectGroupData {
            object_type: a,
            data_type: b,
        },
        GET_OBJECT_ORIENTATION => R::GetObjectOrientation {
            object,
            relative_to,
        },
        GET_OBJECT_POSITION => R::GetObjectPosition {
            object,
            relative_to,
        },
        GET_OBJECT_QUATERNION => R::GetObjectQuaternion {
            object,
            relative_to,
        },
        _ => R::Unknown { id },
    }
}

fn parse_string(id: u16, name: String, pure: &[u8]) -> LegacyRequest {
    use LegacyRequest as R;
    use SignalKind::{Float, Integer, String as Text};
    let p = Pure { id, bytes: pure };
    let parsed = match id {
        GET_OBJECT_HANDLE => Ok(R::GetObjectHandle { name }),
        CLEAR_FLOAT_SIGNAL => Ok(R::ClearSignal { kind: Float, name }),
        CLEAR_INTEGER_SIGNAL => Ok(R::ClearSignal {
            kind: Integer,
            name,
        }),
        CLEAR_STRING_SIGNAL => Ok(R::ClearSignal { kind: Text, name }),
        GET_FLOAT_SIGNAL => Ok(R::GetSignal { kind: Float, name }),
        GET_INTEGER_SIGNAL => Ok(R::GetSignal {
            kind: Integer,
            name,
        }),
        GET_STRING_SIGNAL => Ok(R::GetSignal { kind: Text, name }),
        SET_FLOAT_SIGNAL => p
            .f32s::<1>(0, "a float signal")
            .map(|[value]| R::SetFloatSignal { name, value }),
        SET_INTEGER_SIGNAL => p
            .i32(0, "an integer signal")
            .map(|value| R::SetIntegerSignal { name, value }),
        SET_STRING_SIGNAL => Ok(R::SetStringSignal {
            name,
            value: pure.to_vec(),
        }),
        APPEND_STRING_SIGNAL => Ok(R::AppendStringSignal {
            name,
            value: pure.to_vec(),
        }),
        GET_AND_CLEAR_STRING_SIGNAL | READ_STRING_STREAM => Ok(R::GetAndClearStringSignal { name }),
        _ => Ok(R::Unknown { id }),
    };
    parsed.unwrap_or_else(|malformed| malformed)
}

fn parse_script_call(id: u16, data: &[u8], pure: &[u8]) -> Result<LegacyRequest, LegacyRequest> {
    if id != CALL_SCRIPT_FUNCTION {
        return Ok(LegacyRequest::Unknown { id });
    }
    let script_type = data_int(id, data, 0)?;
    let (script, next) = string_at(id, data, 4)?;
    let (function, _) = string_at(id, data, next)?;
    Ok(LegacyRequest::CallScriptFunction {
        script_type,
        script,
        function,
        arguments: pure.to_vec(),
    })
}

#[cfg(test)]
mod tests;
