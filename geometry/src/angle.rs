//! Angle wrapping, radians.
//!
//! Two conventions meet in the project: [`wrap_to_pi`] (and so Corke's
//! [`angdiff`], which the thesis's control loop uses) gives [−π, π);
//! [`wrap_yaw`] gives (−π, π], the interval V-REP reports Euler angles in.

use std::f64::consts::PI;

/// `a` wrapped to [−π, π): `(a + π) mod 2π − π`, with a Euclidean remainder.
#[inline]
pub fn wrap_to_pi(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// `a` wrapped to (−π, π]: [`wrap_to_pi`], with −π turned into π.
#[inline]
pub fn wrap_yaw(a: f64) -> f64 {
    let w = wrap_to_pi(a);
    if w == -PI {
        PI
    } else {
        w
    }
}

/// Corke's `angdiff(a, b)` (Robotics Toolbox for MATLAB, `angdiff.m`):
/// `a − b` wrapped to [−π, π).
#[inline]
pub fn angdiff(a: f64, b: f64) -> f64 {
    wrap_to_pi(a - b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn angdiff_is_corkes() {
        assert!((angdiff(1.0, 0.5) - 0.5).abs() < 1e-12);
        assert!((angdiff(PI, 0.0) + PI).abs() < 1e-12, "+π wraps to −π");
        assert!((angdiff(-3.0, 3.0) - (2.0 * PI - 6.0)).abs() < 1e-12);
        assert_eq!(wrap_yaw(PI), PI);
        assert_eq!(wrap_yaw(-PI), PI);
    }

    proptest! {
        #[test]
        fn wrapped_angles_stay_in_their_interval_and_on_their_circle(a in -1e4..1e4f64) {
            let w = wrap_to_pi(a);
            prop_assert!((-PI..PI).contains(&w));
            let y = wrap_yaw(a);
            prop_assert!(y > -PI && y <= PI);
            // The same direction: a whole number of turns apart.
            let turns = (a - w) / (2.0 * PI);
            prop_assert!((turns - turns.round()).abs() < 1e-6);
        }
    }
}
