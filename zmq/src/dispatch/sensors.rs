//! Joints and the fastHokuyo's two vision sensors.

use simx_protocol::Call;

use super::args::{ApiResult, Args};
use super::objects::NO_OBJECT;
use super::then::Then;
use super::{Ctx, Step};

fn known_handle(ctx: &Ctx<'_>, args: Args<'_>) -> ApiResult<i32> {
    let h = args.handle(0)?;
    if !ctx.tree.contains(h) {
        return Err(NO_OBJECT.into());
    }
    Ok(h)
}

/// `sim.setJointTargetVelocity(handle, velocity, motionParams = {})`:
/// rad/s; the motion parameters are ignored (simx's wheels follow their
/// target within the youBot's acceleration limit).
pub(crate) fn set_joint_target_velocity(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let joint = known_handle(ctx, args)?;
    let velocity = args.number(1)?;
    Ok(Step::native(
        vec![Call::SetJointTargetVelocity { joint, velocity }],
        Then::Unit,
    ))
}

/// `sim.getJointPosition(handle)`: radians.
pub(crate) fn get_joint_position(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let joint = known_handle(ctx, args)?;
    Ok(Step::native(
        vec![Call::GetJointPosition { joint }],
        Then::Float,
    ))
}

/// `sim.getJointVelocity(handle)`: rad/s (a wheel's actual speed; the arm
/// and the Hokuyo joints hold still).
pub(crate) fn get_joint_velocity(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let joint = known_handle(ctx, args)?;
    Ok(Step::native(
        vec![Call::GetJointVelocity { joint }],
        Then::Float,
    ))
}

/// `sim.readVisionSensor(handle)`: `[result, packet1, packet2]` with the
/// 15 default values and the fastHokuyo's (width, height, then x, y, z,
/// distance per point) packet; `-1` alone when the sensor has no data.
pub(crate) fn read_vision_sensor(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let sensor = known_handle(ctx, args)?;
    Ok(Step::native(
        vec![Call::ReadVisionSensor { sensor }],
        Then::Vision,
    ))
}
