//! The youBot's mecanum forward kinematics, from wheel joint angles.
//!
//! Wheel order is the TRS toolbox's `h.wheelJoints` (`youbot_init.m`):
//! `rollingJoint_fl`, `rollingJoint_rl`, `rollingJoint_rr`,
//! `rollingJoint_fr`. Joint angles are positive by the right-hand rule about
//! the joints' common axis, the body +x of `youBot_center`. With wheel
//! radius R = 0.05 m and half track + half wheelbase a + b = 0.1585 m +
//! 0.228 m = 0.3865 m (the V-REP youBot model in the TRS house scene), the
//! body twist in the `youBot_center` frame is
//!
//! - v_x = (R/4)·(−q̇_fl + q̇_rl − q̇_rr + q̇_fr)
//! - v_y = −(R/4)·(q̇_fl + q̇_rl + q̇_rr + q̇_fr)
//! - ω = R/(4(a + b))·(q̇_fl + q̇_rl − q̇_rr − q̇_fr)
//!
//! which inverts `youbot_drive.m`'s mapping (fl = −f − l + r, rl = −f + l +
//! r, rr = −f − l − r, fr = −f + l − r) to v_y = R·f, v_x = R·l,
//! ω = R·r/(a + b). So all four joints turning positive drive the body
//! along −y, towards the Hokuyo: the TRS "forward".

use crate::error::{check_finite, EstimationError};
use crate::pose::Increment;
use simx_geometry::wrap_to_pi;

/// Wheel radius of the youBot model, metres.
pub const WHEEL_RADIUS: f64 = 0.05;
/// Half track a (x distance from `youBot_center` to a wheel), metres.
pub const HALF_TRACK: f64 = 0.1585;
/// Half wheelbase b (y distance from `youBot_center` to an axle), metres.
pub const HALF_WHEELBASE: f64 = 0.228;

/// Four wheel joint angles or increments, radians, in the order fl, rl, rr, fr.
pub type Wheels = [f64; 4];

/// The geometry of a mecanum base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mecanum {
    /// Wheel radius, metres.
    pub wheel_radius: f64,
    /// a + b, metres.
    pub a_plus_b: f64,
}

impl Default for Mecanum {
    /// The youBot of the TRS scene.
    fn default() -> Mecanum {
        Mecanum {
            wheel_radius: WHEEL_RADIUS,
            a_plus_b: HALF_TRACK + HALF_WHEELBASE,
        }
    }
}

impl Mecanum {
    /// The body twist times dt, `[dx, dy, dyaw]` in the body frame, produced by
    /// wheel angle increments `dq` (fl, rl, rr, fr), radians.
    pub fn body_motion(&self, dq: Wheels) -> Increment {
        let [fl, rl, rr, fr] = dq;
        let r4 = self.wheel_radius / 4.0;
        [
            r4 * (-fl + rl - rr + fr),
            -r4 * (fl + rl + rr + fr),
            r4 / self.a_plus_b * (fl + rl - rr - fr),
        ]
    }
}

/// Wheel angle increments from successive `simxGetJointPosition` readings,
/// which wrap: each difference is wrapped to [−π, π). Unambiguous while a
/// wheel turns less than π per reading (the youBot's fastest wheel turns
/// about 21 rad/s, 1.05 rad per 50 ms step).
#[derive(Debug, Clone, Default)]
pub struct WheelEncoders {
    last: Option<Wheels>,
}

impl WheelEncoders {
    /// No reading yet.
    pub fn new() -> WheelEncoders {
        WheelEncoders::default()
    }

    /// Takes the joint angles of this step and returns the increments since
    /// the previous reading (zeros on the first).
    pub fn increments(&mut self, angles: Wheels) -> Result<Wheels, EstimationError> {
        check_finite("wheel joint angle", &angles)?;
        let dq = match self.last {
            None => [0.0; 4],
            Some(prev) => std::array::from_fn(|i| wrap_to_pi(angles[i] - prev[i])),
        };
        self.last = Some(angles);
        Ok(dq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// youbot_drive.m's mapping, as joint speeds (rad/s) for f, l, r.
    fn drive(f: f64, l: f64, r: f64) -> Wheels {
        [-f - l + r, -f + l + r, -f - l - r, -f + l - r]
    }

    #[test]
    fn inverts_youbot_drive() {
        let m = Mecanum::default();
        let (f, l, r) = (1.5, -0.7, 0.4);
        let t = m.body_motion(drive(f, l, r));
        assert!((t[0] - WHEEL_RADIUS * l).abs() < 1e-15);
        assert!((t[1] - WHEEL_RADIUS * f).abs() < 1e-15);
        assert!((t[2] - WHEEL_RADIUS * r / 0.3865).abs() < 1e-15);
    }

    #[test]
    fn all_joints_positive_is_towards_the_sensors() {
        let t = Mecanum::default().body_motion([1.0; 4]);
        assert!(t[1] < 0.0 && t[0].abs() < 1e-15 && t[2].abs() < 1e-15);
    }

    #[test]
    fn encoder_increments_unwrap() {
        let mut e = WheelEncoders::new();
        assert_eq!(e.increments([3.0, -3.0, 0.0, 1.0]).unwrap(), [0.0; 4]);
        let dq = e.increments([-3.0, 3.0, 0.5, 1.0]).unwrap();
        let two_pi = 2.0 * std::f64::consts::PI;
        assert!((dq[0] - (two_pi - 6.0)).abs() < 1e-12);
        assert!((dq[1] + (two_pi - 6.0)).abs() < 1e-12);
        assert!((dq[2] - 0.5).abs() < 1e-12 && dq[3] == 0.0);
        assert!(e.increments([f64::NAN; 4]).is_err());
    }
}
