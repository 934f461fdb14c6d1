//! Odometry self-calibration: the systematic part of wheel slip as states
//! of the filter.
//!
//! Borenstein and Feng ("Measurement and correction of systematic odometry
//! errors in mobile robots", IEEE Trans. Robotics and Automation 12(6),
//! 1996) separate odometry error into a systematic part (wheel scale,
//! turn scale, a drift of the heading with travel) and a random part. The
//! random part is white noise per step ([`crate::odometry::OdometryNoise`]);
//! the systematic part is not: a 2 % turn-scale error makes a 2π turn on
//! the spot 7° wrong whatever the number of steps it takes, where white
//! noise of 2 % per step grows only with the square root of that number.
//! No white process noise both covers it and stays consistent on motions
//! without it, so the filter estimates it instead, as constant states
//! (Martinelli, Tomatis and Siegwart, "Simultaneous localization and
//! odometry self calibration for mobile robot", Autonomous Robots 22(1),
//! 2007): the body increment the filter moves by is
//!
//! - `dx' = (1 + s)·dx`, `dy' = (1 + s)·dy` (travel scale `s`)
//! - `dθ' = (1 + k)·dθ + δ·d` (turn scale `k`, drift `δ` rad/m over the
//!   step's travel `d = √(dx² + dy²)`)
//!
//! the model of the server's wheel slip (`simx_scenes::slip`).

use crate::error::{check_finite, EstimationError};
use crate::pose::Increment;
use nalgebra::Matrix3;

/// How many states the calibration adds: `[s, k, δ]`.
pub const STATES: usize = 3;

/// The prior of the systematic odometry errors: zero-mean, with these
/// standard deviations (the start knows nothing better).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationPrior {
    /// σ of the travel scale error `s` (fraction of the travel).
    pub scale: f64,
    /// σ of the turn scale error `k` (fraction of the turn).
    pub turn_scale: f64,
    /// σ of the heading drift `δ`, rad/m.
    pub drift: f64,
}

impl Default for CalibrationPrior {
    /// 3 % of travel, 3 % of turn, 0.5°/m: one and a half times the 2 %
    /// and 0.2°/m of `simx_scenes::SlipConfig::realistic`, which itself has
    /// the size UMBmark finds on uncalibrated robots (errors of one to a
    /// few per cent of the distance driven).
    fn default() -> CalibrationPrior {
        CalibrationPrior {
            scale: 0.03,
            turn_scale: 0.03,
            drift: 0.5f64.to_radians(),
        }
    }
}

impl CalibrationPrior {
    /// The prior covariance of `[s, k, δ]` (diagonal), checked finite and
    /// non-negative.
    pub fn covariance(&self) -> Result<Matrix3<f64>, EstimationError> {
        let sigmas = [self.scale, self.turn_scale, self.drift];
        check_finite("calibration prior", &sigmas)?;
        if sigmas.iter().any(|s| *s < 0.0) {
            return Err(EstimationError::BadParameter {
                what: "calibration prior",
                rule: "non-negative",
            });
        }
        Ok(Matrix3::from_diagonal(
            &nalgebra::Vector3::from(sigmas).map(|s| s * s),
        ))
    }
}

/// The increment `inc` the wheels report, corrected by the systematic
/// errors `bias = [s, k, δ]`, and its Jacobian with respect to `bias`.
pub fn correct(inc: Increment, bias: [f64; 3]) -> (Increment, Matrix3<f64>) {
    let [s, k, drift] = bias;
    let d = libm::hypot(inc[0], inc[1]);
    let corrected = [
        (1.0 + s) * inc[0],
        (1.0 + s) * inc[1],
        (1.0 + k) * inc[2] + drift * d,
    ];
    let jacobian = Matrix3::new(inc[0], 0.0, 0.0, inc[1], 0.0, 0.0, 0.0, inc[2], d);
    (corrected, jacobian)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_correction_is_the_slip_model_and_its_jacobian_is_exact() {
        let inc = [0.03, -0.04, 0.1];
        let bias = [-0.02, 0.05, 0.01];
        let (c, j) = correct(inc, bias);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(c[0], 0.98 * 0.03) && close(c[1], -0.98 * 0.04));
        assert!(close(c[2], 1.05 * 0.1 + 0.01 * 0.05), "{c:?}");
        // The correction is linear in the bias: the Jacobian is its slope.
        let h = 1e-3;
        for col in 0..3 {
            let mut b = bias;
            b[col] += h;
            let (c2, _) = correct(inc, b);
            for row in 0..3 {
                assert!(close((c2[row] - c[row]) / h, j[(row, col)]), "{row} {col}");
            }
        }
        assert_eq!(correct(inc, [0.0; 3]).0, inc);
    }

    #[test]
    fn a_bad_prior_is_an_error() {
        assert!(CalibrationPrior::default().covariance().is_ok());
        let negative = CalibrationPrior {
            scale: -0.1,
            ..Default::default()
        };
        assert!(negative.covariance().is_err());
        let nan = CalibrationPrior {
            drift: f64::NAN,
            ..Default::default()
        };
        assert!(nan.covariance().is_err());
    }
}
