//! The stall guard (not in the thesis, where the loop would wait forever):
//! a move that makes no progress for [`ExploreConfig::stall_timeout`] of
//! simulated time is given up. It fires only for a robot stuck against
//! something, or waiting that long for a teammate to clear its way.
//!
//! [`ExploreConfig::stall_timeout`]: super::ExploreConfig::stall_timeout

use simx_geometry::{angdiff, dist};

use super::stage::{Stage, Sweep};
use super::{Explorer, FrontierRule, Pose};

/// The pose at which the robot last made progress.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct ProgressWatch {
    /// (sim time, pose) of the last progress: 1 cm or 1°.
    since: (f64, Pose),
}

impl ProgressWatch {
    /// True if the robot, commanded to move (`moving`), has made no
    /// progress for more than `timeout` seconds; then the watch starts again.
    fn stalled(&mut self, now: f64, moving: bool, pose: Pose, timeout: f64) -> bool {
        let (t0, p0) = self.since;
        let progressed =
            dist(pose.pos, p0.pos) > 0.01 || angdiff(pose.yaw, p0.yaw).abs() > 1f64.to_radians();
        if !moving || progressed {
            self.since = (now, pose);
            return false;
        }
        if now - t0 > timeout {
            self.since = (now, pose);
            return true;
        }
        false
    }
}

impl Explorer<'_> {
    /// Give a stalled move up: a scan counts as done and a target is
    /// chosen; a turn or drive counts as a failed path and the robot scans
    /// again (an escape is given up with the move it was for).
    pub(super) fn stall_guard(&mut self, now: f64) {
        let moving = self.stage.moves();
        if !self
            .progress
            .stalled(now, moving, self.pose, self.cfg.stall_timeout)
        {
            return;
        }
        let (pos, stage) = (self.pose.pos, self.stage.name());
        tracing::warn!(robot = %self.cfg.robot, ?stage, x = pos[0], y = pos[1], "no progress: giving the move up");
        self.record.stalls += 1;
        self.command.forw_back_vel = 0.0;
        self.command.rot_vel = 0.0;
        let mut stage = std::mem::replace(&mut self.stage, Stage::Target(None));
        if let Stage::Escape { resume, .. } = stage {
            stage = *resume;
            self.command.left_right_vel = 0.0;
        }
        self.stage = match stage {
            Stage::Scan(_) => {
                self.record.scans += 1;
                Stage::Target(None)
            }
            given_up => {
                self.failures += 1;
                if self.cfg.frontier == FrontierRule::Grid {
                    self.visited.extend(given_up.target());
                }
                Stage::Scan(Sweep::Start)
            }
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_commanded_move_without_progress_stalls() {
        let mut watch = ProgressWatch::default();
        let pose = Pose {
            pos: [0.0, 0.0],
            yaw: 0.0,
        };
        assert!(!watch.stalled(0.0, true, pose, 20.0));
        assert!(
            !watch.stalled(20.0, true, pose, 20.0),
            "not more than 20 s yet"
        );
        assert!(watch.stalled(20.05, true, pose, 20.0));
        // The watch starts again, and standing still is not stalling.
        assert!(!watch.stalled(40.0, true, pose, 20.0));
        assert!(!watch.stalled(100.0, false, pose, 20.0));
        // Turning by 2° is progress.
        let turned = Pose { yaw: 0.035, ..pose };
        assert!(!watch.stalled(120.5, true, turned, 20.0));
    }
}
