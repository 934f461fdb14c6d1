//! The TRS toolbox helpers the thesis calls, ported with their behaviour:
//! `youbot_init`, `youbot_hokuyo_init`, `youbot_hokuyo`, `youbot_drive`,
//! `vrchk` and `cleanup_vrep` (ULgRobotics/trs, `matlab/youbot_init.m`,
//! `matlab/youbot_hokuyo_init.m`, `matlab/youbot_hokuyo.m`,
//! `matlab/youbot_drive.m`, `matlab/vrchk.m`, `matlab/cleanup_vrep.m`).
//!
//! Called in the TRS order: `youbot_init`, `youbot_hokuyo_init`, then per
//! step `youbot_drive` (keep the handles it returns), a trigger or a
//! pause, and buffer reads of the pose and `youbot_hokuyo`. A helper that
//! fails names itself in its error ("youbot_drive", not the
//! `simxSetJointTargetVelocity` inside it), with the server's reason.

use simx_protocol::{OpMode, ReturnCode};

use crate::error::{ClientError, Result};
use crate::failure::last_failure_on_this_thread;
use crate::remote::Simx;

/// The handles and state `youbot_init` returns (MATLAB's `h` struct).
#[derive(Debug, Clone, Default)]
pub struct YoubotHandles {
    /// Wheel joints fl, rl, rr, fr.
    pub wheel_joints: [i32; 4],
    /// `youbot_drive`'s ramp memory, wheel units (rad/s).
    pub previous_forw_back_vel: f64,
    /// Ramp memory.
    pub previous_left_right_vel: f64,
    /// Ramp memory.
    pub previous_rot_vel: f64,
    /// `fastHokuyo_sensor1`.
    pub hokuyo1: i32,
    /// `fastHokuyo_sensor2`.
    pub hokuyo2: i32,
    /// `youBot_center`: the pose reference.
    pub reference: i32,
    /// `youBot_ref`.
    pub arm_ref: i32,
    /// Arm joints 0..4.
    pub arm_joints: [i32; 5],
    /// `youBot_gripperPositionTip`.
    pub ptip: i32,
    /// `youBot_gripperOrientationTip`.
    pub otip: i32,
    /// `Rectangle22`.
    pub r22: i32,
    /// Sensor 1 pose relative to `youBot_center` (set by `youbot_hokuyo_init`): position (m), Euler (rad).
    pub hokuyo1_pose: ([f64; 3], [f64; 3]),
    /// Sensor 2 pose relative to `youBot_center`.
    pub hokuyo2_pose: ([f64; 3], [f64; 3]),
}

/// `vrchk(vrep, res, buffer)`: 0 is fine; 1 is fine only for buffer reads
/// (`buffer = true`); anything else is an error (compared by equality, as
/// in `vrchk.m`: 3 is an error even for buffer reads). `call` names the
/// call in the error, which MATLAB's `vrchk` cannot.
///
/// The error also gives the reason, which MATLAB's cannot either: the
/// server's text for a remote error (8), the client's for a local one. It
/// is the latest failure a [`Simx`] call returned on this thread
/// ([`crate::failure`]) if its code is `res`, so check a code before the
/// next failing call.
///
/// ```no_run
/// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
/// use simx_client::{trs::vrchk, OpMode};
///
/// let (rc, _) = simx.get_object_handle("youbot_center", OpMode::OneshotWait);
/// if let Err(e) = vrchk(rc, false, "simxGetObjectHandle") {
///     // remote API function simxGetObjectHandle failed with return code 8: the function
///     // caused an error on the server side (simx_return_remote_error_flag): no object
///     // named "youbot_center"
///     eprintln!("{e}");
/// }
/// # Ok::<(), simx_client::ClientError>(())
/// ```
pub fn vrchk(res: ReturnCode, buffer: bool, call: &str) -> Result<()> {
    let explanation = match res.0 {
        0 => return Ok(()),
        1 if buffer => return Ok(()),
        1 => "there is no command reply in the input buffer (simx_return_novalue_flag)",
        2 => "the function timed out (simx_return_timeout_flag)",
        4 => "the operation mode is not supported (simx_return_illegal_opmode_flag)",
        8 => "the function caused an error on the server side (simx_return_remote_error_flag)",
        16 => "the communication thread is still processing a split command (simx_return_split_progress_flag)",
        32 => "the function caused an error on the client side (simx_return_local_error_flag)",
        64 => "simxStart was not yet called (simx_return_initialize_error_flag)",
        _ => "undefined error",
    };
    let reason = last_failure_on_this_thread()
        .filter(|f| f.code == res)
        .map(|f| f.reason);
    Err(ClientError::Vrchk {
        call: call.into(),
        code: res.0,
        explanation: explanation.into(),
        reason,
    })
}

fn handle(simx: &mut Simx, name: &str) -> Result<i32> {
    let (rc, h) = simx.get_object_handle(name, OpMode::OneshotWait);
    vrchk(rc, false, "youbot_init")?;
    Ok(h)
}

/// `youbot_init`: look up the robot's handles (with the `#k` suffix of a copy),
/// stop the wheels, and start the streams a control loop reads.
pub fn youbot_init(simx: &mut Simx, suffix: &str) -> Result<YoubotHandles> {
    let mut h = YoubotHandles::default();
    for (k, w) in ["fl", "rl", "rr", "fr"].iter().enumerate() {
        h.wheel_joints[k] = handle(simx, &format!("rollingJoint_{w}{suffix}"))?;
    }
    for j in h.wheel_joints {
        // As in the TRS file, these oneshots seed the inbox that youbot_drive's vrchk relies on.
        simx.set_joint_target_velocity(j, 0.0, OpMode::Oneshot);
    }
    h.hokuyo1 = handle(simx, &format!("fastHokuyo_sensor1{suffix}"))?;
    h.hokuyo2 = handle(simx, &format!("fastHokuyo_sensor2{suffix}"))?;
    for name in ["xyzSensor", "rgbSensor", "rgbdSensor"] {
        handle(simx, &format!("{name}{suffix}"))?;
    }
    h.reference = handle(simx, &format!("youBot_center{suffix}"))?;
    h.arm_ref = handle(simx, &format!("youBot_ref{suffix}"))?;
    h.ptip = handle(simx, &format!("youBot_gripperPositionTip{suffix}"))?;
    handle(simx, &format!("youBot_gripperPositionTarget{suffix}"))?;
    h.otip = handle(simx, &format!("youBot_gripperOrientationTip{suffix}"))?;
    handle(simx, &format!("youBot_gripperOrientationTarget{suffix}"))?;
    h.r22 = handle(simx, &format!("Rectangle22{suffix}"))?;
    for k in 0..5 {
        h.arm_joints[k] = handle(simx, &format!("youBotArmJoint{k}{suffix}"))?;
    }
    handle(simx, "map")?;
    handle(simx, "Landmarks")?;

    for j in h.wheel_joints {
        vrchk(
            simx.get_joint_position(j, OpMode::Streaming).0,
            true,
            "youbot_init",
        )?;
    }
    vrchk(
        simx.get_object_position(h.reference, -1, OpMode::Streaming)
            .0,
        true,
        "youbot_init",
    )?;
    vrchk(
        simx.get_object_orientation(h.reference, -1, OpMode::Streaming)
            .0,
        true,
        "youbot_init",
    )?;
    // Before handle_xy_sensor is set the sensors have no data: a remote error that buffer reads skip.
    let _ = simx.read_vision_sensor(h.hokuyo1, OpMode::Streaming);
    let _ = simx.read_vision_sensor(h.hokuyo2, OpMode::Streaming);
    vrchk(
        simx.get_object_position(h.ptip, h.arm_ref, OpMode::Streaming)
            .0,
        true,
        "youbot_init",
    )?;
    vrchk(
        simx.get_object_orientation(h.otip, h.r22, OpMode::Streaming)
            .0,
        true,
        "youbot_init",
    )?;
    for j in h.arm_joints {
        vrchk(
            simx.get_joint_position(j, OpMode::Streaming).0,
            true,
            "youbot_init",
        )?;
    }
    vrchk(simx.get_ping_time().0, false, "youbot_init")?;
    Ok(h)
}

/// The opening of a TRS script (ULgRobotics/trs, `youbot/youbot.m`):
/// `simxStartSimulation`, then `youbot_init` for the robot whose name ends
/// in `suffix` (`""` for `youBot`, `"#0"` for `youBot#0`) and
/// `youbot_hokuyo_init`, which starts both Hokuyos streaming.
pub fn start_youbot_with_hokuyo(simx: &mut Simx, suffix: &str) -> Result<YoubotHandles> {
    vrchk(
        simx.start_simulation(OpMode::OneshotWait),
        false,
        "simxStartSimulation",
    )?;
    let h = youbot_init(simx, suffix)?;
    youbot_hokuyo_init(simx, h)
}

/// `youbot_hokuyo_init`: switch the laser to continuous scanning and read
/// the two sensor poses relative to `youBot_center` once.
pub fn youbot_hokuyo_init(simx: &mut Simx, mut h: YoubotHandles) -> Result<YoubotHandles> {
    simx.set_integer_signal("handle_xy_sensor", 2, OpMode::Oneshot);
    simx.set_integer_signal("displaylasers", 1, OpMode::Oneshot);
    let (rc, p1) = simx.get_object_position(h.hokuyo1, h.reference, OpMode::OneshotWait);
    vrchk(rc, false, "youbot_hokuyo_init")?;
    let (rc, e1) = simx.get_object_orientation(h.hokuyo1, h.reference, OpMode::OneshotWait);
    vrchk(rc, false, "youbot_hokuyo_init")?;
    let (rc, p2) = simx.get_object_position(h.hokuyo2, h.reference, OpMode::OneshotWait);
    vrchk(rc, false, "youbot_hokuyo_init")?;
    let (rc, e2) = simx.get_object_orientation(h.hokuyo2, h.reference, OpMode::OneshotWait);
    vrchk(rc, false, "youbot_hokuyo_init")?;
    h.hokuyo1_pose = (p1, e1);
    h.hokuyo2_pose = (p2, e2);
    Ok(h)
}

/// A homogeneous transform as a 3×4 row-major matrix (RTB `transl·trotx·troty·trotz`).
pub type Transform = [[f64; 4]; 3];

/// `transl(p) * trotx(a) * troty(b) * trotz(c)`.
pub fn transform(p: [f64; 3], e: [f64; 3]) -> Transform {
    let (sa, ca) = libm::sincos(e[0]);
    let (sb, cb) = libm::sincos(e[1]);
    let (sc, cc) = libm::sincos(e[2]);
    // Rx(a)·Ry(b)·Rz(c)
    [
        [cb * cc, -cb * sc, sb, p[0]],
        [
            ca * sc + sa * sb * cc,
            ca * cc - sa * sb * sc,
            -sa * cb,
            p[1],
        ],
        [
            sa * sc - ca * sb * cc,
            sa * cc + ca * sb * sc,
            ca * cb,
            p[2],
        ],
    ]
}

/// `a * b` for two transforms.
pub fn compose(a: &Transform, b: &Transform) -> Transform {
    let mut out = [[0.0; 4]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for j in 0..4 {
            let mut v = if j == 3 { a[i][3] } else { 0.0 };
            for k in 0..3 {
                v += a[i][k] * b[k][j];
            }
            row[j] = v;
        }
    }
    out
}

#[inline]
fn apply(t: &Transform, p: [f64; 3]) -> [f64; 3] {
    let row = |r: &[f64; 4]| r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + r[3];
    [row(&t[0]), row(&t[1]), row(&t[2])]
}

/// `youbot_hokuyo(vrep, h, opmode, trans)`: the 684 points (3 × n) and their
/// `contacts` (distance < 4.9999 m). A sensor whose read does not return
/// exactly 0 contributes nothing, as in the TRS file. With `trans` the
/// points are in that frame (the world, for the thesis), else in `youBot_center`'s.
pub fn youbot_hokuyo(
    simx: &mut Simx,
    h: &YoubotHandles,
    mode: OpMode,
    trans: Option<&Transform>,
) -> (Vec<[f64; 3]>, Vec<bool>) {
    let mut pts = Vec::with_capacity(684);
    let mut contacts = Vec::with_capacity(684);
    for (sensor, pose) in [(h.hokuyo1, h.hokuyo1_pose), (h.hokuyo2, h.hokuyo2_pose)] {
        let (rc, _, aux, _) = simx.read_vision_sensor(sensor, mode);
        if rc != ReturnCode::OK || aux.len() < 17 {
            continue;
        }
        let t_sensor = transform(pose.0, pose.1);
        let t = match trans {
            Some(tr) => compose(tr, &t_sensor),
            None => t_sensor,
        };
        for q in aux[17..].chunks_exact(4) {
            let p = [q[0] as f64, q[1] as f64, q[2] as f64];
            pts.push(apply(&t, p));
            contacts.push(q[3] < 4.9999);
        }
    }
    (pts, contacts)
}

/// `youbot_drive(vrep, h, forwBackVel, leftRightVel, rotVel)`: scale (×20,
/// ×10), clamp (12 for the translation vector, 4 for rotation), ramp against
/// the previous call (±0.6, ±0.2), and send the four wheel targets in one
/// paused batch. Returns the updated handles, which the caller must keep.
///
/// Units are the TRS ones: `forw_back_vel` and `left_right_vel` in m/s of
/// body speed (at most 0.6 m/s), `rot_vel` in rad/s (at most ≈ 0.52).
/// Negative `forw_back_vel` drives towards the Hokuyo (local −y, the TRS
/// "forward"), positive `left_right_vel` towards local +x, positive
/// `rot_vel` turns counter-clockwise.
///
/// `youbot_drive.m` `vrchk`s its oneshot sets without the buffer flag and
/// so relies on `youbot_init`'s zero-velocity oneshots having left a reply
/// in the inbox; here "no reply yet" (1) is accepted, so that the first
/// call also works with handles from elsewhere. A bad joint's remote
/// error reaches the next call, as any oneshot error does, named
/// `youbot_drive`, with the server's reason.
pub fn youbot_drive(
    simx: &mut Simx,
    mut h: YoubotHandles,
    forw_back_vel: f64,
    left_right_vel: f64,
    rot_vel: f64,
) -> Result<YoubotHandles> {
    let (f, l, r) = drive_ramp(&h, forw_back_vel, left_right_vel, rot_vel);
    h.previous_forw_back_vel = f;
    h.previous_left_right_vel = l;
    h.previous_rot_vel = r;
    let targets = [-f - l + r, -f + l + r, -f - l - r, -f + l - r];
    send_wheel_targets(simx, &h, targets, "youbot_drive")?;
    Ok(h)
}

/// Stop the base outright: the four wheel targets set to zero in one
/// paused batch, without `youbot_drive`'s ramp (which lowers a turn of
/// 4 wheel rad/s by only 0.2 per call, so one `youbot_drive(0, 0, 0)`
/// leaves the robot moving for whoever steps the world next). For the end
/// of a program; the returned handles ramp from rest.
pub fn youbot_stop(simx: &mut Simx, mut h: YoubotHandles) -> Result<YoubotHandles> {
    h.previous_forw_back_vel = 0.0;
    h.previous_left_right_vel = 0.0;
    h.previous_rot_vel = 0.0;
    send_wheel_targets(simx, &h, [0.0; 4], "youbot_stop")?;
    Ok(h)
}

/// The four wheel target velocities (rad/s, TRS order) as oneshots in one
/// paused batch; errors are named `caller`.
fn send_wheel_targets(
    simx: &mut Simx,
    h: &YoubotHandles,
    targets: [f64; 4],
    caller: &str,
) -> Result<()> {
    simx.pause_communication(true);
    let mut codes = [ReturnCode::OK; 4];
    for k in 0..4 {
        codes[k] = simx.set_joint_target_velocity(h.wheel_joints[k], targets[k], OpMode::Oneshot);
    }
    vrchk(simx.pause_communication(false), false, caller)?;
    for c in codes {
        vrchk(c, true, caller)?;
    }
    Ok(())
}

/// The scaled, clamped and ramped wheel-unit values `(f, l, r)` youbot_drive would send.
pub fn drive_ramp(
    h: &YoubotHandles,
    forw_back_vel: f64,
    left_right_vel: f64,
    rot_vel: f64,
) -> (f64, f64, f64) {
    let mut f = 20.0 * forw_back_vel;
    let mut l = 20.0 * left_right_vel;
    let mut r = 10.0 * rot_vel;
    let norm = (f * f + l * l).sqrt();
    if norm > 12.0 {
        f *= 12.0 / norm;
        l *= 12.0 / norm;
    }
    r = r.clamp(-4.0, 4.0);
    let ramp = |new: f64, prev: f64, cap: f64| prev + (new - prev).clamp(-cap, cap);
    (
        ramp(f, h.previous_forw_back_vel, 0.6),
        ramp(l, h.previous_left_right_vel, 0.6),
        ramp(r, h.previous_rot_vel, 0.2),
    )
}

/// `cleanup_vrep(vrep, id)`: stop the simulation (blocking) and close the connection.
pub fn cleanup_vrep(simx: &mut Simx) {
    tracing::info!("closing connection");
    let _ = simx.stop_simulation(OpMode::OneshotWait);
    simx.finish();
    tracing::info!("program ended");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drive_ramp_scales_clamps_and_ramps() {
        let mut h = YoubotHandles::default();
        // First call from rest: full speed asked, 0.6 per call granted.
        let (f, l, r) = drive_ramp(&h, -1.0, 0.0, 1.0);
        assert!((f + 0.6).abs() < 1e-12 && l == 0.0 && (r - 0.2).abs() < 1e-12);
        // After many calls it saturates at the clamps: |f| = 12, |r| = 4.
        for _ in 0..40 {
            let (f, l, r) = drive_ramp(&h, -1.0, 0.0, 1.0);
            h.previous_forw_back_vel = f;
            h.previous_left_right_vel = l;
            h.previous_rot_vel = r;
        }
        assert!((h.previous_forw_back_vel + 12.0).abs() < 1e-9);
        assert!((h.previous_rot_vel - 4.0).abs() < 1e-9);
        // The translation clamp keeps the direction.
        let h0 = YoubotHandles {
            previous_forw_back_vel: 6.0,
            previous_left_right_vel: 8.0,
            ..Default::default()
        };
        let (f, l, _) = drive_ramp(&h0, 3.0, 4.0, 0.0);
        // (60, 80) is clamped to (7.2, 9.6), then ramped from (6, 8) by at most 0.6 each.
        assert!((f - 6.6).abs() < 1e-9 && (l - 8.6).abs() < 1e-9, "{f} {l}");
    }

    #[test]
    fn vrchk_rules() {
        assert!(vrchk(ReturnCode(0), false, "x").is_ok());
        assert!(vrchk(ReturnCode(1), true, "x").is_ok());
        assert!(vrchk(ReturnCode(1), false, "x").is_err());
        // Equality, not bit tests: 3 is an error even for buffer reads.
        assert!(vrchk(ReturnCode(3), true, "x").is_err());
        let e = vrchk(ReturnCode(8), false, "simxGetObjectHandle")
            .unwrap_err()
            .to_string();
        assert!(e.contains("server side"), "{e}");
    }

    #[test]
    fn transform_matches_vrep_euler_order() {
        let t = transform([1.0, 2.0, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let p = apply(&t, [1.0, 0.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 3.0).abs() < 1e-12);
        let s = transform(
            [0.0; 3],
            [
                std::f64::consts::FRAC_PI_2,
                -std::f64::consts::FRAC_PI_3,
                0.0,
            ],
        );
        // The sensor-1 view axis (sensor z) points to −150° in the robot frame.
        let z = apply(&s, [0.0, 0.0, 1.0]);
        let angle = libm::atan2(z[1], z[0]).to_degrees();
        assert!((angle + 150.0).abs() < 1e-9, "{angle}");
    }
}
