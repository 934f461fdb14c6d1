//! When a global localisation has converged: issue 14's rule, position
//! error below 0.1 m and heading error below 5°, held from some simulated
//! time to the end of the run.

/// Largest position error of a converged estimate, metres.
pub const MAX_POSITION_ERROR_M: f64 = 0.1;
/// Largest heading error of a converged estimate, degrees.
pub const MAX_HEADING_ERROR_DEG: f64 = 5.0;

/// Whether an error of `position_m` metres and `heading_deg` degrees
/// (either sign) counts as converged.
pub fn is_converged(position_m: f64, heading_deg: f64) -> bool {
    position_m < MAX_POSITION_ERROR_M && heading_deg.abs() < MAX_HEADING_ERROR_DEG
}

/// Follows the estimate step by step and keeps the first time of the
/// stretch of converged steps that reaches the present.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ConvergenceClock {
    since: Option<f64>,
}

impl ConvergenceClock {
    /// The estimate at simulated time `t_s` (non-decreasing from call to
    /// call) converged or not.
    pub fn observe(&mut self, t_s: f64, converged: bool) {
        self.since = match (converged, self.since) {
            (false, _) => None,
            (true, Some(t0)) => Some(t0),
            (true, None) => Some(t_s),
        };
    }

    /// The first simulated time from which every estimate so far has been
    /// converged; `None` if the latest was not (or none was seen).
    pub fn converged_since(&self) -> Option<f64> {
        self.since
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clock(samples: &[(f64, bool)]) -> Option<f64> {
        let mut c = ConvergenceClock::default();
        for &(t, ok) in samples {
            c.observe(t, ok);
        }
        c.converged_since()
    }

    #[test]
    fn the_time_is_that_of_the_last_unbroken_converged_stretch() {
        assert_eq!(clock(&[]), None);
        assert_eq!(clock(&[(0.0, true), (0.1, true)]), Some(0.0));
        assert_eq!(clock(&[(0.0, false), (0.1, true), (0.2, true)]), Some(0.1));
        // Converged, lost, converged again: the second time counts.
        assert_eq!(
            clock(&[(0.0, true), (0.1, false), (0.2, true), (0.3, true)]),
            Some(0.2)
        );
        // Lost at the end: not converged.
        assert_eq!(clock(&[(0.0, true), (0.1, true), (0.2, false)]), None);
    }

    #[test]
    fn the_thresholds_are_strict_and_take_either_sign_of_heading() {
        assert!(is_converged(0.099, -4.9));
        assert!(!is_converged(0.1, 0.0));
        assert!(!is_converged(0.0, 5.0));
        assert!(!is_converged(0.0, -5.0));
        assert!(!is_converged(f64::NAN, 0.0));
        assert!(!is_converged(0.0, f64::NAN));
    }
}
