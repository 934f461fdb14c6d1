//! Command ids (`simx_cmd_*`) of the commands this crate knows, and the
//! parameter ids it answers (CoppeliaRobotics/include, simConst-old.h and
//! simConst.h at eb39eb1; values computed from the enum).

/// `simxSynchronous(true)`: stepping mode on.
pub const SYNCHRONOUS_ENABLE: u16 = 0x0001;
/// `simxSynchronous(false)`: stepping mode off.
pub const SYNCHRONOUS_DISABLE: u16 = 0x0002;
/// `simxSynchronousTrigger`: run one step.
pub const SYNCHRONOUS_TRIGGER: u16 = 0x0003;
/// Sent by `simxFinish`: answer, then close.
pub const KILL_CONNECTION: u16 = 0x000A;
/// `simxGetJointPosition`.
pub const GET_JOINT_POSITION: u16 = 0x1001;
/// `simxSetJointPosition`.
pub const SET_JOINT_POSITION: u16 = 0x1002;
/// `simxStartSimulation` / `simxPauseSimulation` / `simxStopSimulation` (command data 0 / 1 / 2).
pub const SIMULATION_CONTROL: u16 = 0x1007;
/// `simxSetJointTargetVelocity`.
pub const SET_JOINT_TARGET_VELOCITY: u16 = 0x1008;
/// `simxSetJointTargetPosition`.
pub const SET_JOINT_TARGET_POSITION: u16 = 0x100C;
/// `simxGetJointForce`.
pub const GET_JOINT_FORCE: u16 = 0x100D;
/// `simxSetJointForce` (= `simxSetJointMaxForce`).
pub const SET_JOINT_FORCE: u16 = 0x100E;
/// `simxReadVisionSensor`.
pub const READ_VISION_SENSOR: u16 = 0x1011;
/// `simxGetObjectOrientation` of clients before V-REP 3.2 (relative frame in the pure data).
pub const GET_OBJECT_ORIENTATION_OLD: u16 = 0x1018;
/// `simxGetObjectPosition` of clients before V-REP 3.2 (relative frame in the pure data).
pub const GET_OBJECT_POSITION_OLD: u16 = 0x1019;
/// `simxSetObjectOrientation`.
pub const SET_OBJECT_ORIENTATION: u16 = 0x101A;
/// `simxSetObjectPosition`.
pub const SET_OBJECT_POSITION: u16 = 0x101B;
/// `simxGetBooleanParameter`.
pub const GET_BOOLEAN_PARAMETER: u16 = 0x101F;
/// `simxGetIntegerParameter` (also behind `simxGetPingTime`).
pub const GET_INTEGER_PARAMETER: u16 = 0x1021;
/// `simxSetObjectQuaternion`.
pub const SET_OBJECT_QUATERNION: u16 = 0x1801;
/// `simxGetObjectFloatParameter`.
pub const GET_OBJECT_FLOAT_PARAMETER: u16 = 0x2007;
/// `simxGetObjectGroupData`.
pub const GET_OBJECT_GROUP_DATA: u16 = 0x200C;
/// `simxGetObjectOrientation`.
pub const GET_OBJECT_ORIENTATION: u16 = 0x200D;
/// `simxGetObjectPosition`.
pub const GET_OBJECT_POSITION: u16 = 0x200E;
/// `simxGetObjectQuaternion`.
pub const GET_OBJECT_QUATERNION: u16 = 0x2801;
/// `simxGetObjectHandle`.
pub const GET_OBJECT_HANDLE: u16 = 0x3001;
/// `simxClearFloatSignal`.
pub const CLEAR_FLOAT_SIGNAL: u16 = 0x300D;
/// `simxClearIntegerSignal`.
pub const CLEAR_INTEGER_SIGNAL: u16 = 0x300E;
/// `simxClearStringSignal`.
pub const CLEAR_STRING_SIGNAL: u16 = 0x300F;
/// `simxGetFloatSignal`.
pub const GET_FLOAT_SIGNAL: u16 = 0x3010;
/// `simxGetIntegerSignal`.
pub const GET_INTEGER_SIGNAL: u16 = 0x3011;
/// `simxGetStringSignal`.
pub const GET_STRING_SIGNAL: u16 = 0x3012;
/// `simxSetFloatSignal`.
pub const SET_FLOAT_SIGNAL: u16 = 0x3013;
/// `simxSetIntegerSignal`.
pub const SET_INTEGER_SIGNAL: u16 = 0x3014;
/// `simxSetStringSignal`.
pub const SET_STRING_SIGNAL: u16 = 0x3015;
/// `simxAppendStringSignal` (= `simxWriteStringStream`).
pub const APPEND_STRING_SIGNAL: u16 = 0x3016;
/// `simxGetAndClearStringSignal`.
pub const GET_AND_CLEAR_STRING_SIGNAL: u16 = 0x3017;
/// `simxReadStringStream`.
pub const READ_STRING_STREAM: u16 = 0x3018;
/// `simxCallScriptFunction`.
pub const CALL_SCRIPT_FUNCTION: u16 = 0x3401;

/// `sim_intparam_program_version`: what `simxGetPingTime` asks for.
pub const INTPARAM_PROGRAM_VERSION: i32 = 1;
/// `sim_jointfloatparam_velocity`: what DQ Robotics' `get_joint_velocity` asks for.
pub const FLOATPARAM_JOINT_VELOCITY: i32 = 2012;
/// `sim_boolparam_waiting_for_trigger`.
pub const BOOLPARAM_WAITING_FOR_TRIGGER: i32 = 45;
