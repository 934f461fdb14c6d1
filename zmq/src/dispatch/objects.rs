//! Object lookup and poses: `sim.getObject` and its legacy twin
//! `sim.getObjectHandle`, `sim.getObjectAlias`, and positions,
//! orientations, quaternions and poses relative to the world, the parent or
//! any object.

use simx_protocol::Call;

use super::args::{ApiResult, Args};
use super::then::Then;
use super::{Ctx, Step};
use crate::cbor::Value;
use crate::consts::{HANDLEFLAG_AXIS, HANDLEFLAG_WXYZQUAT, HANDLE_PARENT, HANDLE_WORLD};
use crate::path::PathError;

/// CoppeliaSim's text for a path that finds nothing (apiErrors.h).
const NO_OBJECT_AT_PATH: &str = "object does not exist, or alias/path is ill formatted.";
/// CoppeliaSim's text for an unknown handle (apiErrors.h).
pub(crate) const NO_OBJECT: &str = "object does not exist.";

/// `sim.getObject(path, {index, proxy, noError})` (sim.lua 4.7, a wrapper
/// of `sim._getObject`): the handle, `-1` with `noError`, else an error.
pub(crate) fn get_object(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let path = args.text(0)?;
    let opts = args.options(1)?;
    let index = opts.int("index")?.unwrap_or(-1);
    let proxy = match opts.int("proxy")? {
        None | Some(-1) => None,
        Some(p) => {
            let p = i32::try_from(p).ok().filter(|&p| ctx.tree.contains(p));
            Some(p.ok_or_else(|| "invalid proxy object.".to_string())?)
        }
    };
    match ctx.tree.resolve(path, index, proxy) {
        Ok(Some(h)) => Ok(Step::Ret(vec![Value::from(h)])),
        Ok(None) if opts.flag("noError") => Ok(Step::Ret(vec![Value::from(-1)])),
        Ok(None) => Err(format!("{NO_OBJECT_AT_PATH} (path {path:?})")),
        Err(PathError::TooLong) => Err(format!(
            "paths are at most {} bytes",
            crate::tree::MAX_NAME_LEN
        )),
        Err(PathError::TooComplex) => Err("the path's wildcards make the search too long".into()),
    }
}

/// `sim.getObjectHandle(name, options)`, deprecated in 4.x but served for
/// ports of legacy clients: a path as for `getObject`, or a legacy name
/// such as `youBot#0` or `rollingJoint_fl#0`.
pub(crate) fn get_object_handle(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let name = args.text(0)?;
    if name.starts_with(['/', '.', ':']) {
        return get_object(ctx, args);
    }
    match ctx.tree.handle_of_name(name) {
        Some(h) => Ok(Step::Ret(vec![Value::from(h)])),
        None if args.options(1)?.flag("noError") => Ok(Step::Ret(vec![Value::from(-1)])),
        None => Err(format!("{NO_OBJECT_AT_PATH} (name {name:?})")),
    }
}

/// `sim.getObjectAlias(handle, options = -1)`.
pub(crate) fn get_object_alias(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let handle = args.handle(0)?;
    let options = args.int_or(1, -1)?;
    match ctx.tree.alias_of(handle, options) {
        None => Err(NO_OBJECT.into()),
        Some(Ok(alias)) => Ok(Step::Ret(vec![Value::Text(alias)])),
        Some(Err(())) => Err(format!(
            "simx computes aliases for options -1, 0, 2, 3 and 4, not {options}"
        )),
    }
}

/// The object and reference-frame handles of a pose getter, checked
/// against the tree; `-11` (`sim.handle_parent`) becomes the parent's
/// handle or the world. Returns whether `sim.handleflag_wxyzquat` was set.
fn object_and_frame(ctx: &Ctx<'_>, args: Args<'_>) -> ApiResult<(i32, i32, bool)> {
    let mut object = args.handle(0)?;
    let wxyz = object >= 0 && i64::from(object) & HANDLEFLAG_WXYZQUAT != 0;
    if wxyz {
        object &= !(HANDLEFLAG_WXYZQUAT as i32);
    }
    if !ctx.tree.contains(object) {
        return Err(NO_OBJECT.into());
    }
    let frame = match args.int_or(1, HANDLE_WORLD)? {
        HANDLE_WORLD => -1,
        HANDLE_PARENT => ctx.tree.parent_of(object).flatten().unwrap_or(-1),
        f => {
            let f = i32::try_from(f).ok().filter(|&f| ctx.tree.contains(f));
            f.ok_or_else(|| NO_OBJECT.to_string())?
        }
    };
    Ok((object, frame, wxyz))
}

/// `sim.getObjectPosition(handle, relativeTo = -1)`: `[x, y, z]`, metres.
pub(crate) fn get_object_position(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let (object, relative_to, _) = object_and_frame(ctx, args)?;
    Ok(Step::native(
        vec![Call::GetObjectPosition {
            object,
            relative_to,
        }],
        Then::Vec3,
    ))
}

/// `sim.getObjectOrientation(handle, relativeTo = -1)`: Euler angles α, β, γ, radians.
pub(crate) fn get_object_orientation(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let (object, relative_to, _) = object_and_frame(ctx, args)?;
    Ok(Step::native(
        vec![Call::GetObjectOrientation {
            object,
            relative_to,
        }],
        Then::Vec3,
    ))
}

/// `sim.getObjectQuaternion(handle, relativeTo = -1)`: `[x, y, z, w]`
/// (`[w, x, y, z]` with `sim.handleflag_wxyzquat` added to the handle).
pub(crate) fn get_object_quaternion(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let (object, relative_to, wxyz) = object_and_frame(ctx, args)?;
    Ok(Step::native(
        vec![Call::GetObjectOrientation {
            object,
            relative_to,
        }],
        Then::Quaternion { wxyz },
    ))
}

/// `sim.getObjectVelocity(handle)` and its older name `sim.getVelocity`:
/// `[vx, vy, vz], [wx, wy, wz]`, m/s and rad/s in the world frame over the
/// latest step. The angular velocity is the axis form (about the world's
/// axes) with or without `sim.handleflag_axis` on the handle: simx's objects
/// turn about z only.
pub(crate) fn get_object_velocity(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let mut object = args.handle(0)?;
    if object >= 0 {
        object &= !(HANDLEFLAG_AXIS as i32);
    }
    if !ctx.tree.contains(object) {
        return Err(NO_OBJECT.into());
    }
    Ok(Step::native(
        vec![Call::GetObjectVelocity { object }],
        Then::Velocity,
    ))
}

/// `sim.getObjectPose(handle, relativeTo = -1)`: `[x, y, z, qx, qy, qz, qw]`.
pub(crate) fn get_object_pose(ctx: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let (object, relative_to, wxyz) = object_and_frame(ctx, args)?;
    Ok(Step::native(
        vec![
            Call::GetObjectPosition {
                object,
                relative_to,
            },
            Call::GetObjectOrientation {
                object,
                relative_to,
            },
        ],
        Then::Pose { wxyz },
    ))
}
