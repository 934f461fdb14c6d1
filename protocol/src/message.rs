//! Messages: the handshake, requests carrying remote-API calls, and replies.

use serde::{Deserialize, Serialize};

use crate::signal::{SignalKind, SignalValue};

/// Protocol name sent in the handshake.
pub const PROTOCOL_NAME: &str = "simx";
/// Protocol version; a server refuses any other (3: one get, set and clear
/// call for the three kinds of signal; 4: object and joint velocities).
pub const PROTOCOL_VERSION: u32 = 4;

/// Every frame a client sends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ClientFrame {
    /// The first frame of a connection.
    Hello {
        /// Must be [`PROTOCOL_NAME`].
        protocol: String,
        /// Must be [`PROTOCOL_VERSION`].
        version: u32,
        /// Free text naming the client, for logs.
        client_name: String,
    },
    /// A batch of calls, answered by one [`Reply`] with the same `seq`.
    Request(Request),
}

/// Every frame a server sends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ServerFrame {
    /// The handshake was accepted.
    Welcome {
        /// The server's protocol version.
        version: u32,
        /// Id of this connection on the server.
        client_id: u32,
        /// Name of the loaded scene.
        scene: String,
        /// Simulation time step, seconds.
        time_step: f64,
    },
    /// The handshake was refused; the server closes the connection.
    Refused {
        /// Why.
        reason: String,
    },
    /// The answer to a [`Request`].
    Reply(Reply),
    /// A fatal error on this connection (bad frame, time-out); the server closes it.
    Fatal {
        /// What went wrong.
        reason: String,
    },
    /// The server is shutting down; pending calls will not be answered.
    Shutdown,
}

/// How the server treats one command of a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WireMode {
    /// Execute once and answer (V-REP oneshot and oneshot_wait).
    Once,
    /// Execute now and again after every step, sending each new value (streaming).
    Stream,
    /// Stop a stream with the same key (discontinue).
    Discontinue,
}

/// One remote-API call with its wire mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// The call.
    pub call: Call,
    /// How to execute it.
    pub mode: WireMode,
}

impl Command {
    /// An upper bound of this command's encoded size, bytes: its name and
    /// string value plus 64 for the tags, numbers and lengths.
    pub fn encoded_len_bound(&self) -> usize {
        let value = match &self.call {
            Call::SetSignal { value, .. } => value.byte_len(),
            _ => 0,
        };
        64 + self.call.name().len() + value
    }
}

/// Room in a frame for a request's own fields around its commands, bytes.
pub const REQUEST_OVERHEAD: usize = 64;

/// Most commands in one [`Request`]. A server refuses a longer request
/// before running any of it; the client library splits its outbox into
/// requests of at most this many. The cap keeps every reply within a frame
/// and bounds how long one request holds up the other clients.
pub const MAX_COMMANDS_PER_REQUEST: usize = 8192;

/// Longest object or signal name a call may carry, bytes. V-REP names are
/// a few dozen; the cap bounds what a stream or an error message repeats.
pub const MAX_NAME_LEN: usize = 1024;

/// A batch of commands sent together (one `simxPauseCommunication` batch, or one call).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// Sequence number chosen by the client, echoed in the reply.
    pub seq: u64,
    /// The commands, executed in order against the same world state.
    pub commands: Vec<Command>,
}

/// The remote-API calls, named after their `simx` functions. Handles are
/// V-REP object handles; `-1` as `relative_to` means the world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Call {
    /// `simxGetObjectHandle`.
    GetObjectHandle {
        /// V-REP object name, e.g. `youBot#0` or `rollingJoint_fl`.
        name: String,
    },
    /// `simxGetObjectPosition`: metres.
    GetObjectPosition {
        /// Object.
        object: i32,
        /// Frame the position is expressed in (−1: world).
        relative_to: i32,
    },
    /// `simxGetObjectOrientation`: V-REP Euler angles α, β, γ, radians.
    GetObjectOrientation {
        /// Object.
        object: i32,
        /// Frame the orientation is expressed in (−1: world).
        relative_to: i32,
    },
    /// `simxSetJointTargetVelocity`: rad/s.
    SetJointTargetVelocity {
        /// Joint.
        joint: i32,
        /// Target velocity, rad/s.
        velocity: f64,
    },
    /// `simxGetJointPosition`: radians.
    GetJointPosition {
        /// Joint.
        joint: i32,
    },
    /// `simxReadVisionSensor` on a fastHokuyo sensor: the 15-value packet and the point packet.
    ReadVisionSensor {
        /// `fastHokuyo_sensor1` or `fastHokuyo_sensor2` (or a copy's).
        sensor: i32,
    },
    /// The typed scan of the Hokuyo that `sensor` belongs to: ranges and world points.
    ReadHokuyo {
        /// Either of the robot's two Hokuyo sensors, or the robot itself.
        sensor: i32,
    },
    /// `simxGetIntegerSignal`, `simxGetFloatSignal` or `simxGetStringSignal`.
    GetSignal {
        /// Which of the three namespaces.
        kind: SignalKind,
        /// Signal name.
        name: String,
    },
    /// `simxSetIntegerSignal`, `simxSetFloatSignal` or `simxSetStringSignal`:
    /// the value's kind is the namespace.
    SetSignal {
        /// Signal name.
        name: String,
        /// The value.
        value: SignalValue,
    },
    /// `simxClearIntegerSignal`, `simxClearFloatSignal` or
    /// `simxClearStringSignal` (an empty name clears every signal of the kind).
    ClearSignal {
        /// Which of the three namespaces.
        kind: SignalKind,
        /// Signal name.
        name: String,
    },
    /// `simxStartSimulation`.
    StartSimulation,
    /// `simxPauseSimulation`.
    PauseSimulation,
    /// `simxStopSimulation`: restores the scene's initial state and seed.
    StopSimulation,
    /// `simxSynchronous`.
    Synchronous {
        /// Enable stepping mode for this client.
        enable: bool,
    },
    /// `simxSynchronousTrigger`: answered once the step it enabled has run.
    SynchronousTrigger,
    /// The round trip behind `simxGetPingTime`.
    Ping,
    /// The world digest after the latest step.
    GetDigest,
    /// How many contacts the robot has had (blocked motions after free ones).
    GetCollisionCount {
        /// The robot or any of its parts.
        robot: i32,
    },
    /// Claim a robot's joints for this client.
    ClaimRobot {
        /// The robot or any of its parts.
        robot: i32,
    },
    /// Release a claim.
    ReleaseRobot {
        /// The robot or any of its parts.
        robot: i32,
    },
    /// `simxGetObjectVelocity`: the object's linear (m/s) and angular
    /// (rad/s) velocity in the world frame over the latest step.
    GetObjectVelocity {
        /// Object.
        object: i32,
    },
    /// A joint's velocity, rad/s (`simxGetObjectFloatParameter` with
    /// `sim_jointfloatparam_velocity`, CoppeliaSim's `sim.getJointVelocity`).
    GetJointVelocity {
        /// Joint.
        joint: i32,
    },
}

/// Identifies a call for inbox and stream purposes: the call without its
/// values (V-REP's command id plus command data).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct CallKey {
    /// Which function.
    pub kind: u16,
    /// First handle argument (or 0).
    pub a: i32,
    /// Second handle argument (or 0).
    pub b: i32,
    /// Name argument (or empty).
    pub name: String,
}

impl Call {
    /// The key of this call.
    pub fn key(&self) -> CallKey {
        let (kind, a, b) = match self {
            Call::GetObjectHandle { .. } => (1, 0, 0),
            Call::GetObjectPosition {
                object,
                relative_to,
            } => (2, *object, *relative_to),
            Call::GetObjectOrientation {
                object,
                relative_to,
            } => (3, *object, *relative_to),
            Call::SetJointTargetVelocity { joint, .. } => (4, *joint, 0),
            Call::GetJointPosition { joint } => (5, *joint, 0),
            Call::ReadVisionSensor { sensor } => (6, *sensor, 0),
            Call::ReadHokuyo { sensor } => (7, *sensor, 0),
            // The kind is part of the key, as each kind has its own V-REP
            // command id (11 to 16 were the per-kind ids of version 2).
            Call::GetSignal { kind, .. } => (8, *kind as i32, 0),
            Call::SetSignal { value, .. } => (9, value.kind() as i32, 0),
            Call::ClearSignal { kind, .. } => (10, *kind as i32, 0),
            Call::StartSimulation => (17, 0, 0),
            Call::PauseSimulation => (18, 0, 0),
            Call::StopSimulation => (19, 0, 0),
            Call::Synchronous { enable } => (20, *enable as i32, 0),
            Call::SynchronousTrigger => (21, 0, 0),
            Call::Ping => (22, 0, 0),
            Call::GetDigest => (23, 0, 0),
            Call::ClaimRobot { robot } => (24, *robot, 0),
            Call::ReleaseRobot { robot } => (25, *robot, 0),
            Call::GetCollisionCount { robot } => (26, *robot, 0),
            Call::GetObjectVelocity { object } => (27, *object, 0),
            Call::GetJointVelocity { joint } => (28, *joint, 0),
        };
        CallKey {
            kind,
            a,
            b,
            name: self.name().to_string(),
        }
    }

    /// The object or signal name the call carries, empty if it has none.
    pub fn name(&self) -> &str {
        match self {
            Call::GetObjectHandle { name }
            | Call::GetSignal { name, .. }
            | Call::SetSignal { name, .. }
            | Call::ClearSignal { name, .. } => name,
            _ => "",
        }
    }

    /// True for reads whose value can change with every step (may be streamed).
    pub fn is_streamable(&self) -> bool {
        matches!(
            self,
            Call::GetObjectPosition { .. }
                | Call::GetObjectOrientation { .. }
                | Call::GetJointPosition { .. }
                | Call::ReadVisionSensor { .. }
                | Call::ReadHokuyo { .. }
                | Call::GetSignal { .. }
                | Call::GetDigest
                | Call::GetCollisionCount { .. }
                | Call::GetObjectVelocity { .. }
                | Call::GetJointVelocity { .. }
        )
    }
}

/// A value a call returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Value {
    /// No value (set calls, control calls).
    None,
    /// An object handle.
    Handle(i32),
    /// Three numbers: a position (m) or Euler angles (rad).
    Vec3([f64; 3]),
    /// A float (joint position, float signal).
    Float(f64),
    /// An integer signal.
    Int(i32),
    /// A string signal.
    Bytes(#[serde(with = "crate::packed::bytes")] Vec<u8>),
    /// `simxReadVisionSensor`'s result.
    Vision {
        /// Detection state.
        detection: bool,
        /// Auxiliary packets: the 15 default values, then width, height and (x, y, z, d) per point.
        packets: Vec<crate::PackedF32s>,
    },
    /// A typed Hokuyo scan.
    Hokuyo(HokuyoScan),
    /// A world digest.
    Digest {
        /// Steps taken.
        step: u64,
        /// 64-bit digest of the world state.
        digest: u64,
    },
    /// An object's velocity in the world frame.
    Velocity {
        /// Linear velocity (x, y, z), m/s.
        linear: [f64; 3],
        /// Angular velocity about x, y, z, rad/s.
        angular: [f64; 3],
    },
}

/// One full scan of a robot's Hokuyo, both sensors, counter-clockwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HokuyoScan {
    /// Step after which the scan was taken.
    pub step: u64,
    /// Sensor origin in the world, metres.
    pub origin: [f64; 2],
    /// Distance per beam from the sensor origin, metres (the range where nothing was hit).
    #[serde(with = "crate::packed::vec")]
    pub ranges: Vec<f64>,
    /// Beam end points in the world frame, metres.
    #[serde(with = "crate::packed::vec")]
    pub points: Vec<[f64; 2]>,
    /// Maximum range, metres.
    pub range_max: f64,
}

/// The outcome of one call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum CallResult {
    /// It worked.
    Ok(Value),
    /// The server refused it (V-REP's remote error); the text says why.
    Err(String),
}

/// What every reply carries about the server.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReplyHeader {
    /// Steps taken.
    pub step: u64,
    /// Simulation time of the last step, milliseconds.
    pub sim_time_ms: u64,
    /// V-REP server state bits: 1 = not stopped, 2 = paused.
    pub server_state: u8,
    /// Digest of the world after the last step.
    pub digest: u64,
}

/// The answer to a request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reply {
    /// The request's `seq`.
    pub seq: u64,
    /// Server state when the reply was made.
    pub header: ReplyHeader,
    /// One result per command, in order.
    pub results: Vec<CallResult>,
    /// Fresh values of this client's streams, when a step has run since they were last sent.
    pub streams: Vec<(Call, CallResult)>,
}
