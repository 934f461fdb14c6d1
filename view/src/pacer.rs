//! [`FramePacer`]: at most one frame per interval of wall-clock time.
//!
//! It lives on the publisher's side (the task that steps the world, after a
//! step), never inside the world step: the world never reads a clock.

use std::time::{Duration, Instant};

/// The default frame rate of the view, frames per second.
pub const DEFAULT_FPS: f64 = 30.0;

/// Says when the next frame is due, so that a world stepping at any rate is
/// sampled at most `fps` times a second.
#[derive(Debug, Clone)]
pub struct FramePacer {
    interval: Duration,
    last: Option<Instant>,
}

impl FramePacer {
    /// A pacer allowing `fps` frames per second (clamped to 0.1–1000).
    pub fn new(fps: f64) -> Self {
        let fps = if fps.is_finite() {
            fps.clamp(0.1, 1000.0)
        } else {
            DEFAULT_FPS
        };
        FramePacer {
            interval: Duration::from_secs_f64(1.0 / fps),
            last: None,
        }
    }

    /// Whether a frame is due at `now`; when it is, `now` starts the next interval.
    pub fn due(&mut self, now: Instant) -> bool {
        match self.last {
            Some(last) if now.saturating_duration_since(last) < self.interval => false,
            _ => {
                self.last = Some(now);
                true
            }
        }
    }

    /// When the next frame will be due; `None` before the first.
    pub fn next_due(&self) -> Option<Instant> {
        self.last.map(|last| last + self.interval)
    }

    /// The interval between two frames.
    pub fn interval(&self) -> Duration {
        self.interval
    }
}

impl Default for FramePacer {
    fn default() -> Self {
        FramePacer::new(DEFAULT_FPS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thirty_hz_over_a_simulated_second_of_fast_steps() {
        let mut pacer = FramePacer::new(30.0);
        let start = Instant::now();
        // A world stepping every 10 µs for one second of wall clock.
        let due = (0..100_000)
            .filter(|i| pacer.due(start + Duration::from_micros(10 * i)))
            .count();
        assert!((29..=31).contains(&due), "{due} frames");
    }

    #[test]
    fn a_slow_world_gets_every_step() {
        let mut pacer = FramePacer::new(30.0);
        let start = Instant::now();
        let due = (0..10)
            .filter(|i| pacer.due(start + Duration::from_millis(50 * i)))
            .count();
        assert_eq!(due, 10);
    }

    #[test]
    fn bad_rates_are_clamped() {
        assert_eq!(
            FramePacer::new(f64::NAN).interval(),
            FramePacer::default().interval()
        );
        assert_eq!(FramePacer::new(1e9).interval(), Duration::from_millis(1));
    }
}
