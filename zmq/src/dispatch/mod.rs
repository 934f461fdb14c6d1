//! The `sim.*` functions simx serves: each reads its arguments and either
//! answers at once or names the native simx calls to run and how to turn
//! their results into the reply ([`then::Then`]).
//!
//! One file per family of calls: [`objects`] (lookup, poses), [`sensors`]
//! (joints, the Hokuyo's vision sensors), [`simulation`] (time, state,
//! start/stop, stepping, parameters), [`signals`] (signals and 4.8+
//! properties). The table below is the only list: `zmqRemoteApi.info`
//! is made from it, so what a client sees is what is served.

pub(crate) mod args;
mod objects;
mod sensors;
mod signals;
mod simulation;
pub(crate) mod then;

use std::time::Duration;

use simx_protocol::Call;

use crate::cbor::Value;
use crate::hub::HubConfig;
use crate::session::{SessionId, Sessions};
use crate::tree::ObjectTree;
use args::{ApiResult, Args};
use then::Then;

/// What a handler may look at and change.
pub(crate) struct Ctx<'a> {
    pub(crate) tree: &'a ObjectTree,
    pub(crate) config: &'a HubConfig,
    pub(crate) sessions: &'a mut Sessions,
    pub(crate) session: SessionId,
}

/// A handler's answer.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Step {
    /// Reply `{"ret": values}` now.
    Ret(Vec<Value>),
    /// Run native calls first.
    Native(Native),
}

/// Native calls to run for the caller, and what to make of their results.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Native {
    /// The caller's calls, in one native request.
    pub(crate) calls: Vec<Call>,
    /// Calls for other sessions, each in its own request, sent right after.
    pub(crate) others: Vec<(SessionId, Vec<Call>)>,
    /// What the results become.
    pub(crate) then: Then,
    /// How long to wait before sending (when polling for a step).
    pub(crate) delay: Duration,
}

impl Step {
    /// Run `calls` for the caller, then `then`.
    pub(crate) fn native(calls: Vec<Call>, then: Then) -> Step {
        Step::Native(Native {
            calls,
            others: Vec::new(),
            then,
            delay: Duration::ZERO,
        })
    }
}

type Handler = fn(&mut Ctx<'_>, Args<'_>) -> ApiResult<Step>;

/// Every `sim.*` function served, by its name without `sim.`.
const FUNCTIONS: &[(&str, Handler)] = &[
    ("getObject", objects::get_object),
    ("getObjectHandle", objects::get_object_handle),
    ("getObjectAlias", objects::get_object_alias),
    ("getObjectPosition", objects::get_object_position),
    ("getObjectOrientation", objects::get_object_orientation),
    ("getObjectQuaternion", objects::get_object_quaternion),
    ("getObjectPose", objects::get_object_pose),
    ("getObjectVelocity", objects::get_object_velocity),
    ("getVelocity", objects::get_object_velocity),
    ("setJointTargetVelocity", sensors::set_joint_target_velocity),
    ("getJointPosition", sensors::get_joint_position),
    ("getJointVelocity", sensors::get_joint_velocity),
    ("readVisionSensor", sensors::read_vision_sensor),
    ("getSimulationTime", simulation::get_simulation_time),
    (
        "getSimulationTimeStep",
        simulation::get_simulation_time_step,
    ),
    ("getSimulationState", simulation::get_simulation_state),
    ("startSimulation", simulation::start_simulation),
    ("pauseSimulation", simulation::pause_simulation),
    ("stopSimulation", simulation::stop_simulation),
    ("setStepping", simulation::set_stepping),
    ("step", simulation::step),
    ("getInt32Param", simulation::get_int32_param),
    ("getFloatParam", simulation::get_float_param),
    ("getBoolParam", simulation::get_bool_param),
    ("addLog", simulation::add_log),
    ("setInt32Signal", signals::set_int32_signal),
    ("getInt32Signal", signals::get_int32_signal),
    ("clearInt32Signal", signals::clear_int32_signal),
    ("setFloatSignal", signals::set_float_signal),
    ("getFloatSignal", signals::get_float_signal),
    ("clearFloatSignal", signals::clear_float_signal),
    ("setStringSignal", signals::set_string_signal),
    ("getStringSignal", signals::get_string_signal),
    ("clearStringSignal", signals::clear_string_signal),
    ("setBufferSignal", signals::set_string_signal),
    ("getBufferSignal", signals::get_buffer_signal),
    ("clearBufferSignal", signals::clear_string_signal),
    ("setIntProperty", signals::set_int_property),
    ("getIntProperty", signals::get_int_property),
    ("setFloatProperty", signals::set_float_property),
    ("getFloatProperty", signals::get_float_property),
    ("setStringProperty", signals::set_string_property),
    ("getStringProperty", signals::get_string_property),
    ("setBufferProperty", signals::set_buffer_property),
    ("getBufferProperty", signals::get_buffer_property),
    ("removeProperty", signals::remove_property),
];

/// The names of every served `sim.*` function, without `sim.`.
pub(crate) fn function_names() -> impl Iterator<Item = &'static str> {
    FUNCTIONS.iter().map(|(name, _)| *name)
}

/// Run `sim.<name>`; `None` if simx does not serve it.
pub(crate) fn call(ctx: &mut Ctx<'_>, name: &str, args: &[Value]) -> Option<ApiResult<Step>> {
    let (_, handler) = FUNCTIONS.iter().find(|(n, _)| *n == name)?;
    Some(handler(ctx, Args::new(args)))
}

#[cfg(test)]
mod tests;
