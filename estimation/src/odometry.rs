//! Dead reckoning with a covariance.
//!
//! Corke's odometry noise model (`Bicycle.m`, RVC §6.1): the reported
//! odometry is the true increment plus zero-mean Gaussian noise of
//! covariance V, and the pose covariance grows as
//! `P⁺ = Fx·P·Fxᵀ + Fv·V·Fvᵀ`. Corke's odometry is `(δd, δθ)`, which cannot
//! represent a holonomic base moving sideways or backwards; here it is the
//! body-frame increment `(dx, dy, dθ)` of [`crate::kinematics`], and V
//! scales with the motion (slip grows with distance travelled), over a
//! constant floor as in Corke's model.

use crate::error::{check_finite, EstimationError};
use crate::kinematics::{Mecanum, WheelEncoders, Wheels};
use crate::pose::{compose, compose_jacobians, Increment, Pose};
use nalgebra::{Matrix3, Vector3};

/// Odometry noise: standard deviations of one step's increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryNoise {
    /// Translation σ per metre travelled, on each of dx and dy (slip), m/m.
    pub per_metre: f64,
    /// Heading σ per radian turned, rad/rad.
    pub per_radian: f64,
    /// Heading σ per metre travelled, rad/m.
    pub heading_per_metre: f64,
    /// Constant σ per step: `[σx (m), σy (m), σθ (rad)]` (Corke's √diag V).
    pub floor: [f64; 3],
}

impl Default for OdometryNoise {
    /// 3 % of the distance, 2 % of the turn, 1°/m of drift, and a small
    /// floor: a mecanum base on a smooth floor with some roller slip.
    fn default() -> OdometryNoise {
        OdometryNoise {
            per_metre: 0.03,
            per_radian: 0.02,
            heading_per_metre: 1.0f64.to_radians(),
            floor: [1e-4, 1e-4, 1e-4],
        }
    }
}

impl OdometryNoise {
    /// The covariance V of an increment `inc` (diagonal).
    pub fn covariance(&self, inc: Increment) -> Matrix3<f64> {
        let d = libm::sqrt(inc[0] * inc[0] + inc[1] * inc[1]);
        let t = self.per_metre * d;
        let r = self.per_radian * inc[2].abs() + self.heading_per_metre * d;
        let [fx, fy, fr] = self.floor;
        Matrix3::from_diagonal(&Vector3::new(
            fx * fx + t * t,
            fy * fy + t * t,
            fr * fr + r * r,
        ))
    }
}

/// `P⁺ = Fx·P·Fxᵀ + Fv·V·Fvᵀ` for the pose block of a covariance.
pub fn propagate(pose: Pose, inc: Increment, p: &Matrix3<f64>, v: &Matrix3<f64>) -> Matrix3<f64> {
    let (fx, fv) = compose_jacobians(pose, inc);
    let fx = Matrix3::from_fn(|i, j| fx[i][j]);
    let fv = Matrix3::from_fn(|i, j| fv[i][j]);
    fx * p * fx.transpose() + fv * v * fv.transpose()
}

/// Dead reckoning: a pose and its covariance, moved by each step's wheel
/// readings.
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    /// The base's geometry.
    pub kinematics: Mecanum,
    /// The noise model.
    pub noise: OdometryNoise,
    encoders: WheelEncoders,
    pose: Pose,
    covariance: Matrix3<f64>,
}

impl DeadReckoning {
    /// Starts at `pose` with covariance `p0`.
    pub fn new(pose: Pose, p0: Matrix3<f64>, noise: OdometryNoise) -> DeadReckoning {
        DeadReckoning {
            kinematics: Mecanum::default(),
            noise,
            encoders: WheelEncoders::new(),
            pose,
            covariance: p0,
        }
    }

    /// Takes this step's wheel joint angles (fl, rl, rr, fr; radians, as
    /// `simxGetJointPosition` streams them) and returns the body increment
    /// they imply (zero on the first call, which only records the angles).
    pub fn step_wheels(&mut self, angles: Wheels) -> Result<Increment, EstimationError> {
        let dq = self.encoders.increments(angles)?;
        let inc = self.kinematics.body_motion(dq);
        self.step(inc)?;
        Ok(inc)
    }

    /// Moves by a body-frame increment `[dx, dy, dθ]`.
    pub fn step(&mut self, inc: Increment) -> Result<(), EstimationError> {
        check_finite("odometry increment", &inc)?;
        let v = self.noise.covariance(inc);
        self.covariance = propagate(self.pose, inc, &self.covariance, &v);
        self.pose = compose(self.pose, inc);
        Ok(())
    }

    /// The current pose estimate.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The current pose covariance (x, y, yaw).
    pub fn covariance(&self) -> Matrix3<f64> {
        self.covariance
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::WHEEL_RADIUS;
    use std::f64::consts::PI;

    fn run(rec: &mut DeadReckoning, speeds: [f64; 4], steps: usize, angles: &mut [f64; 4]) {
        for _ in 0..steps {
            for (a, s) in angles.iter_mut().zip(speeds) {
                *a = simx_geometry::wrap_to_pi(*a + s * 0.05);
            }
            rec.step_wheels(*angles).unwrap();
        }
    }

    #[test]
    fn straight_sideways_and_turning_motions_are_exact() {
        let mut rec = DeadReckoning::new([1.0, 2.0, 0.5], Matrix3::zeros(), Default::default());
        let mut q = [0.3, -1.0, 2.0, 3.0];
        rec.step_wheels(q).unwrap();
        // 100 steps of all wheels at 4 rad/s: 0.2 m/s along −y for 5 s.
        run(&mut rec, [4.0; 4], 100, &mut q);
        let (s, c) = libm::sincos(0.5);
        let d = 4.0 * WHEEL_RADIUS * 5.0;
        let p = rec.pose();
        assert!((p[0] - (1.0 + s * d)).abs() < 1e-9 && (p[1] - (2.0 - c * d)).abs() < 1e-9);
        // Sideways +x (l = 4): fl = −l, rl = +l, rr = −l, fr = +l.
        run(&mut rec, [-4.0, 4.0, -4.0, 4.0], 100, &mut q);
        let p2 = rec.pose();
        assert!((p2[0] - (p[0] + c * d)).abs() < 1e-9 && (p2[1] - (p[1] + s * d)).abs() < 1e-9);
        // A turn on the spot by π (r chosen so 200 steps make exactly π).
        let r = PI / (10.0 * WHEEL_RADIUS / 0.3865);
        run(&mut rec, [r, r, -r, -r], 200, &mut q);
        let p3 = rec.pose();
        assert!((p3[0] - p2[0]).abs() < 1e-9 && (p3[1] - p2[1]).abs() < 1e-9);
        assert!(simx_geometry::angdiff(p3[2], 0.5 + PI).abs() < 1e-9);
    }

    #[test]
    fn an_arc_with_a_constant_twist_closes_a_circle() {
        // Driving sideways while turning: a full circle returns to its start
        // up to the midpoint rule's error.
        let mut rec = DeadReckoning::new([0.0; 3], Matrix3::zeros(), Default::default());
        let n = 400;
        let inc = [2.0 * PI * 1.0 / n as f64, 0.0, 2.0 * PI / n as f64];
        for _ in 0..n {
            rec.step(inc).unwrap();
        }
        let p = rec.pose();
        assert!(
            p[0].abs() < 1e-9 && p[1].abs() < 1e-9 && p[2].abs() < 1e-9,
            "{p:?}"
        );
    }

    #[test]
    fn covariance_grows_with_distance_and_stays_symmetric() {
        let mut rec = DeadReckoning::new([0.0; 3], Matrix3::zeros(), Default::default());
        let mut last = 0.0;
        for _ in 0..100 {
            rec.step([0.02, 0.0, 0.0]).unwrap();
            let p = rec.covariance();
            assert!(p[(1, 1)] > last);
            last = p[(1, 1)];
            assert!((p - p.transpose()).norm() < 1e-15);
        }
        // Heading drift makes the lateral error grow faster than the along-track one.
        assert!(rec.covariance()[(1, 1)] > rec.covariance()[(0, 0)]);
        assert!(rec.step([f64::NAN, 0.0, 0.0]).is_err());
    }
}
