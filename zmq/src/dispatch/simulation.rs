//! Simulation time, state, start/pause/stop, stepping, parameters and the
//! log, as the ZMQ add-on shadows them (`ZMQ remote API server.lua`:
//! `sim.setStepping`, `sim.step`, the `sim.stopSimulation` wrapper).

use std::time::Duration;

use simx_protocol::Call;

use super::args::{ApiResult, Args};
use super::then::Then;
use super::{Ctx, Native, Step};
use crate::cbor::Value;
use crate::consts::{
    BOOLPARAM_DISPLAY_ENABLED, BOOLPARAM_EXECUNSAFEEXT, BOOLPARAM_HEADLESS,
    FLOATPARAM_SIMULATION_TIME_STEP, INTPARAM_PROCESSID, INTPARAM_PROGRAM_REVISION,
    INTPARAM_PROGRAM_VERSION, PROGRAM_VERSION,
};

/// `sim.getSimulationTime()`: seconds, steps × time step.
pub(crate) fn get_simulation_time(_: &mut Ctx<'_>, _: Args<'_>) -> ApiResult<Step> {
    Ok(Step::native(Vec::new(), Then::SimTime))
}

/// `sim.getSimulationTimeStep()`: seconds.
pub(crate) fn get_simulation_time_step(ctx: &mut Ctx<'_>, _: Args<'_>) -> ApiResult<Step> {
    Ok(Step::Ret(vec![Value::Float(ctx.config.time_step)]))
}

/// `sim.getSimulationState()`: `sim.simulation_stopped`, `…_paused` or `…_advancing_running`.
pub(crate) fn get_simulation_state(_: &mut Ctx<'_>, _: Args<'_>) -> ApiResult<Step> {
    Ok(Step::native(Vec::new(), Then::SimState))
}

/// `sim.startSimulation()`: nothing returned (4.7's calltip).
pub(crate) fn start_simulation(_: &mut Ctx<'_>, _: Args<'_>) -> ApiResult<Step> {
    Ok(Step::native(vec![Call::StartSimulation], Then::Unit))
}

/// `sim.pauseSimulation()`: pausing a stopped simulation does nothing.
pub(crate) fn pause_simulation(_: &mut Ctx<'_>, _: Args<'_>) -> ApiResult<Step> {
    Ok(Step::native(vec![Call::PauseSimulation], Then::Ignore))
}

/// `sim.stopSimulation(wait)`: as the add-on's wrapper, first switch
/// stepping off for every client (each must call `setStepping(true)` again
/// for the next run), then stop; simx's stop restores the scene.
pub(crate) fn stop_simulation(ctx: &mut Ctx<'_>, _: Args<'_>) -> ApiResult<Step> {
    let mut calls = vec![Call::StopSimulation];
    let mut others = Vec::new();
    for s in ctx.sessions.iter_mut() {
        if s.stepping > 0 {
            s.stepping = 0;
            let off = vec![Call::Synchronous { enable: false }];
            if s.id == ctx.session {
                calls.extend(off);
            } else {
                others.push((s.id, off));
            }
        }
    }
    Ok(Step::Native(Native {
        calls,
        others,
        then: Then::Ignore,
        delay: Duration::ZERO,
    }))
}

/// `sim.setStepping(enable)`: a counter, as in the add-on; returns the
/// previous level. The native client is synchronous while it is above 0.
pub(crate) fn set_stepping(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let enable = args.truthy(0);
    let session = ctx.sessions.get_mut(ctx.session).ok_or("no such client")?;
    let previous = session.stepping;
    session.stepping = if enable {
        previous.saturating_add(1)
    } else {
        previous.saturating_sub(1)
    };
    let now = session.stepping;
    let prev = Then::Previous(i64::from(previous));
    if (previous == 0) != (now == 0) {
        return Ok(Step::native(
            vec![Call::Synchronous { enable: now > 0 }],
            prev,
        ));
    }
    Ok(Step::Ret(vec![Value::from(i64::from(previous))]))
}

/// `sim.step()`: in stepping mode, trigger the barrier and return once the
/// step has run; otherwise wait for the next step without holding the
/// simulation. Either way it returns at once when the simulation is
/// stopped or paused. Its arguments are ignored.
pub(crate) fn step(ctx: &mut Ctx<'_>, _: Args<'_>) -> ApiResult<Step> {
    let stepping = ctx
        .sessions
        .get(ctx.session)
        .is_some_and(|s| s.stepping > 0);
    if stepping {
        return Ok(Step::native(vec![Call::SynchronousTrigger], Then::StepDone));
    }
    Ok(Step::native(Vec::new(), Then::AwaitStep { from: None }))
}

/// `sim.getInt32Param(param)`: the program version (4.7.0), revision and process id.
pub(crate) fn get_int32_param(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let value = match args.int(0)? {
        INTPARAM_PROGRAM_VERSION => PROGRAM_VERSION,
        INTPARAM_PROGRAM_REVISION | INTPARAM_PROCESSID => 0,
        p => return Err(format!("simx does not serve int32 parameter {p}")),
    };
    Ok(Step::Ret(vec![Value::from(value)]))
}

/// `sim.getFloatParam(param)`: the time step.
pub(crate) fn get_float_param(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    match args.int(0)? {
        FLOATPARAM_SIMULATION_TIME_STEP => Ok(Step::Ret(vec![Value::Float(ctx.config.time_step)])),
        p => Err(format!("simx does not serve float parameter {p}")),
    }
}

/// `sim.getBoolParam(param)`: headless, no display, no unsafe extensions.
pub(crate) fn get_bool_param(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let value = match args.int(0)? {
        BOOLPARAM_HEADLESS => true,
        BOOLPARAM_DISPLAY_ENABLED | BOOLPARAM_EXECUNSAFEEXT => false,
        p => return Err(format!("simx does not serve bool parameter {p}")),
    };
    Ok(Step::Ret(vec![Value::Bool(value)]))
}

/// `sim.addLog(verbosity, message)`: accepted and dropped (simx has no console).
pub(crate) fn add_log(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    args.int(0)?;
    args.bytes(1)?;
    Ok(Step::Ret(vec![]))
}
