//! Commands from the page to a replay driver: [`ReplayControl`].
//!
//! `POST /control` with a JSON body `{"command": "pause"}`, `"resume"`,
//! `"step"` or `{"command": "speed", "value": 4.0}` (simulation seconds per
//! wall-clock second). The hub hands them to whoever took
//! [`crate::ViewHub::take_controls`] (the replay driver) through a bounded
//! channel; with no taker, the page gets 404, and when the driver falls
//! [`CONTROL_QUEUE`] commands behind, 503.

use serde::{Deserialize, Serialize};

/// Commands a replay driver may be sent; it is free to ignore them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", content = "value", rename_all = "lowercase")]
pub enum ReplayControl {
    /// Stop stepping.
    Pause,
    /// Go on stepping at the current speed.
    Resume,
    /// Run exactly one step (while paused).
    Step,
    /// Set the speed, simulation seconds per wall-clock second (finite, > 0).
    Speed(f64),
}

/// The slowest replay speed accepted, times real time.
pub const MIN_SPEED: f64 = 1e-3;
/// The fastest replay speed accepted, times real time.
pub const MAX_SPEED: f64 = 1e6;

/// How many commands may wait for the driver.
pub const CONTROL_QUEUE: usize = 64;

impl ReplayControl {
    /// Whether the command's values are usable: a speed from
    /// [`MIN_SPEED`] to [`MAX_SPEED`] times real time.
    pub fn is_valid(&self) -> bool {
        match *self {
            ReplayControl::Speed(s) => (MIN_SPEED..=MAX_SPEED).contains(&s),
            _ => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_forms() {
        let pause: ReplayControl = serde_json::from_str(r#"{"command":"pause"}"#).unwrap();
        assert_eq!(pause, ReplayControl::Pause);
        let speed: ReplayControl =
            serde_json::from_str(r#"{"command":"speed","value":4}"#).unwrap();
        assert_eq!(speed, ReplayControl::Speed(4.0));
        assert!(!ReplayControl::Speed(0.0).is_valid());
        assert!(
            !ReplayControl::Speed(1e-300).is_valid() && !ReplayControl::Speed(1e300).is_valid()
        );
        assert!(
            ReplayControl::Speed(MIN_SPEED).is_valid()
                && ReplayControl::Speed(MAX_SPEED).is_valid()
        );
        assert!(serde_json::from_str::<ReplayControl>(r#"{"command":"jump"}"#).is_err());
    }
}
