//! The youBot base: dimensions, mecanum kinematics and limits.
//!
//! Frames and signs follow the V-REP youBot model as the TRS scene has it
//! (ULgRobotics/trs, `youbot/house-no-landmark-objects.ttt`, whose wheel
//! scripts put the rollers at 45° in an X pattern): in the `youBot_center`
//! frame a positive body velocity along +y is "backwards" (away from the
//! sensors), and positive joint speeds roll the body towards −y. Wheel
//! order everywhere is the TRS order of `youbot_init.m`'s `wheelJoints`:
//! fl, rl, rr, fr. Dimensions are the scene's (wheel radius 0.05 m, half
//! track 0.1585 m, half wheelbase 0.228 m), within a centimetre of the KUKA
//! youBot's data sheet.

/// Wheel radius, metres.
pub const WHEEL_RADIUS: f64 = 0.05;
/// Half track a plus half wheelbase b (0.1585 + 0.2280), metres.
pub const A_PLUS_B: f64 = 0.3865;
/// Largest wheel joint speed the model allows, rad/s (youbot_drive can ask for 21).
pub const MAX_WHEEL_SPEED: f64 = 25.0;
/// Largest wheel joint acceleration, rad/s². The 2.5 N·m motors track
/// youbot_drive's ramp (12 rad/s² at one call per 50 ms step) at once.
pub const MAX_WHEEL_ACCELERATION: f64 = 200.0;

/// Index of a wheel in [`WheelSpeeds`] and in the TRS `wheelJoints` array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wheel {
    /// Front left (`rollingJoint_fl`).
    FrontLeft = 0,
    /// Rear left (`rollingJoint_rl`).
    RearLeft = 1,
    /// Rear right (`rollingJoint_rr`).
    RearRight = 2,
    /// Front right (`rollingJoint_fr`).
    FrontRight = 3,
}

/// Joint speeds of the four wheels in TRS order fl, rl, rr, fr, rad/s.
pub type WheelSpeeds = [f64; 4];

/// A body twist in the `youBot_center` frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyTwist {
    /// Velocity along the body x axis, m/s.
    pub vx: f64,
    /// Velocity along the body y axis, m/s.
    pub vy: f64,
    /// Angular velocity about z (counter-clockwise positive), rad/s.
    pub omega: f64,
}

/// Forward kinematics: the body twist produced by the wheel joint speeds,
/// for mecanum wheels rolling without slip across their rollers (the
/// standard X-pattern model, e.g. Taheri, Qiao and Ghaeminezhad, "Kinematic
/// model of a four mecanum wheeled mobile robot", IJCA 113(3), 2015), with
/// the TRS scene's signs.
pub fn twist_from_wheels(q: WheelSpeeds) -> BodyTwist {
    let [fl, rl, rr, fr] = q;
    let r4 = WHEEL_RADIUS / 4.0;
    BodyTwist {
        vx: r4 * (-fl + rl - rr + fr),
        vy: -r4 * (fl + rl + rr + fr),
        omega: r4 / A_PLUS_B * (fl + rl - rr - fr),
    }
}

/// Inverse kinematics: the wheel joint speeds that produce `twist`.
pub fn wheels_from_twist(t: BodyTwist) -> WheelSpeeds {
    let f = t.vy / WHEEL_RADIUS;
    let l = t.vx / WHEEL_RADIUS;
    let r = t.omega * A_PLUS_B / WHEEL_RADIUS;
    // The mapping of ULgRobotics/trs `matlab/youbot_drive.m`, with f, l, r in rad/s.
    [-f - l + r, -f + l + r, -f - l - r, -f + l - r]
}

/// Move `current` towards `target` by at most `max_step`, per wheel, then clamp to the speed limit.
pub fn approach(current: WheelSpeeds, target: WheelSpeeds, max_step: f64) -> WheelSpeeds {
    let mut out = current;
    for k in 0..4 {
        let t = target[k].clamp(-MAX_WHEEL_SPEED, MAX_WHEEL_SPEED);
        let d = (t - current[k]).clamp(-max_step, max_step);
        out[k] = current[k] + d;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn pure_forward_towards_the_sensors() {
        // TRS "forward" is −y: all four joints turn positively.
        let q = wheels_from_twist(BodyTwist {
            vx: 0.0,
            vy: -0.5,
            omega: 0.0,
        });
        assert!(q.iter().all(|w| close(*w, 10.0)), "{q:?}");
        let t = twist_from_wheels(q);
        assert!(
            close(t.vx, 0.0) && close(t.vy, -0.5) && close(t.omega, 0.0),
            "{t:?}"
        );
    }

    #[test]
    fn pure_sideways_to_plus_x() {
        let q = wheels_from_twist(BodyTwist {
            vx: 0.3,
            vy: 0.0,
            omega: 0.0,
        });
        // fl and rr turn backwards, rl and fr forwards.
        assert!(
            close(q[0], -6.0) && close(q[1], 6.0) && close(q[2], -6.0) && close(q[3], 6.0),
            "{q:?}"
        );
        let t = twist_from_wheels(q);
        assert!(close(t.vx, 0.3) && close(t.vy, 0.0) && close(t.omega, 0.0));
    }

    #[test]
    fn pure_rotation_counter_clockwise() {
        let q = wheels_from_twist(BodyTwist {
            vx: 0.0,
            vy: 0.0,
            omega: 0.5,
        });
        let r = 0.5 * A_PLUS_B / WHEEL_RADIUS;
        assert!(
            close(q[0], r) && close(q[1], r) && close(q[2], -r) && close(q[3], -r),
            "{q:?}"
        );
        let t = twist_from_wheels(q);
        assert!(close(t.omega, 0.5) && close(t.vx, 0.0) && close(t.vy, 0.0));
    }

    #[test]
    fn youbot_drive_mapping_gives_r_times_f() {
        // youbot_drive sends fl = -f - l + r, …; forward kinematics must give v_y = R f, v_x = R l, ω = R r/(a+b).
        let (f, l, r) = (3.0, -2.0, 1.5);
        let q = [-f - l + r, -f + l + r, -f - l - r, -f + l - r];
        let t = twist_from_wheels(q);
        assert!(close(t.vy, WHEEL_RADIUS * f) && close(t.vx, WHEEL_RADIUS * l));
        assert!(close(t.omega, WHEEL_RADIUS * r / A_PLUS_B));
    }

    #[test]
    fn approach_limits_change_and_speed() {
        let out = approach([0.0; 4], [100.0, -1.0, 0.5, 0.0], 2.0);
        assert_eq!(out, [2.0, -1.0, 0.5, 0.0]);
        let out = approach([24.0; 4], [100.0; 4], 5.0);
        assert_eq!(out, [MAX_WHEEL_SPEED; 4]);
    }
}
