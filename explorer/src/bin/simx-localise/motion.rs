//! The robot's motion while it localises: a turn on the spot (as the
//! explorer's scan stage turns), then a short drive into the most open
//! direction the laser shows, then turning again. A turn alone sees
//! everything there is to see from one spot; where two spots of a
//! building look alike (a corner and its mirror image) only a move tells
//! them apart, since the second spot's view differs where the first's
//! did not.
//!
//! Everything here is in the `youBot_center` frame and uses only the laser
//! and the wheel odometry, never the true pose.

use simx_estimation::kinematics::Mecanum;

/// `youbot_drive`'s `rotVel` while turning: the wheels' clamp (4 rad/s),
/// about 0.52 rad/s of body turn, as the explorer's scan stage turns.
pub const TURN_COMMAND: f64 = 0.4;
/// `youbot_drive`'s `forwBackVel` while driving (0.25 m/s; negative is
/// ahead, as the explorer drives).
pub const DRIVE_COMMAND: f64 = -0.25;

/// The schedule's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// Turn only, for this long, seconds (one revolution is about 12 s).
    pub first_turn_s: f64,
    /// Drive at most this far, metres of odometry.
    pub drive_m: f64,
    /// A direction is open when every ray within this angle of it (rad)
    /// reaches at least [`Schedule::open_range_m`].
    pub open_half_angle: f64,
    /// See [`Schedule::open_half_angle`], metres.
    pub open_range_m: f64,
    /// Stop the drive when a laser point is this close ahead of the
    /// footprint, within its width plus the same margin, metres.
    pub margin_m: f64,
    /// Footprint half extents in the `youBot_center` frame, metres.
    pub half_extents: [f64; 2],
}

/// Where the schedule is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// The first turn.
    Turning,
    /// Turning until the way ahead is open.
    Seeking,
    /// Driving ahead; odometry travel so far, metres.
    Driving(f64),
    /// Turning to the end.
    Done,
}

/// The body-frame unit vector the robot moves along for a negative
/// `forwBackVel` (what `youbot_drive` sends the wheels, through the
/// mecanum kinematics), so that "ahead" is the drive's, whatever the frame.
pub fn ahead(base: &Mecanum) -> [f64; 2] {
    let f = 20.0 * DRIVE_COMMAND;
    let inc = base.body_motion([-f, -f, -f, -f]);
    let n = libm::hypot(inc[0], inc[1]);
    [inc[0] / n, inc[1] / n]
}

impl Schedule {
    /// The next phase and the command `(forwBackVel, rotVel)` for it, at
    /// simulated time `t_s`, with this step's scan (robot frame) and the
    /// odometry travel of the last step, metres.
    pub fn step(
        &self,
        phase: Phase,
        t_s: f64,
        scan: (&[[f64; 2]], &[bool]),
        travel_m: f64,
        ahead: [f64; 2],
    ) -> (Phase, f64, f64) {
        let turn = (phase, 0.0, TURN_COMMAND);
        match phase {
            Phase::Turning if t_s >= self.first_turn_s => (Phase::Seeking, 0.0, TURN_COMMAND),
            Phase::Seeking if self.open(scan, ahead) && self.clear(scan, ahead) => {
                (Phase::Driving(0.0), DRIVE_COMMAND, 0.0)
            }
            Phase::Driving(d) => {
                let d = d + travel_m;
                if d >= self.drive_m || !self.clear(scan, ahead) {
                    (Phase::Done, 0.0, TURN_COMMAND)
                } else {
                    (Phase::Driving(d), DRIVE_COMMAND, 0.0)
                }
            }
            _ => turn,
        }
    }

    /// Every ray within [`Schedule::open_half_angle`] of `ahead` is long
    /// (or hit nothing), and there are such rays.
    fn open(&self, (points, hits): (&[[f64; 2]], &[bool]), ahead: [f64; 2]) -> bool {
        let cos_limit = libm::cos(self.open_half_angle);
        let mut seen = false;
        for (p, hit) in points.iter().zip(hits) {
            let r = libm::hypot(p[0], p[1]);
            if r <= 0.0 || (p[0] * ahead[0] + p[1] * ahead[1]) / r < cos_limit {
                continue;
            }
            seen = true;
            if *hit && r < self.open_range_m {
                return false;
            }
        }
        seen
    }

    /// No hit in the corridor the footprint sweeps ahead, up to the margin.
    fn clear(&self, (points, hits): (&[[f64; 2]], &[bool]), ahead: [f64; 2]) -> bool {
        let [hx, hy] = self.half_extents;
        let front = ahead[0].abs() * hx + ahead[1].abs() * hy;
        let side = ahead[1].abs() * hx + ahead[0].abs() * hy;
        !points.iter().zip(hits).any(|(p, hit)| {
            let along = p[0] * ahead[0] + p[1] * ahead[1];
            let across = (p[0] * ahead[1] - p[1] * ahead[0]).abs();
            *hit && along > 0.0 && along < front + self.margin_m && across < side + self.margin_m
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule() -> Schedule {
        Schedule {
            first_turn_s: 12.0,
            drive_m: 1.0,
            open_half_angle: 0.2,
            open_range_m: 2.0,
            margin_m: 0.4,
            half_extents: [0.208, 0.285],
        }
    }

    /// A fan of rays around `ahead`, all hitting at `range`.
    fn fan(ahead: [f64; 2], range: f64) -> (Vec<[f64; 2]>, Vec<bool>) {
        let base = libm::atan2(ahead[1], ahead[0]);
        let pts = (-20..=20)
            .map(|k| {
                let a = base + k as f64 * 0.05;
                [range * libm::cos(a), range * libm::sin(a)]
            })
            .collect();
        (pts, vec![true; 41])
    }

    #[test]
    fn ahead_is_a_unit_vector_of_the_drive() {
        let a = ahead(&Mecanum::default());
        assert!((libm::hypot(a[0], a[1]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn it_turns_then_drives_where_open_and_stops_before_a_wall() {
        let s = schedule();
        let a = ahead(&Mecanum::default());
        let (far, far_hits) = fan(a, 4.0);
        let (near, near_hits) = fan(a, 0.5);
        let open = (far.as_slice(), far_hits.as_slice());
        let blocked = (near.as_slice(), near_hits.as_slice());
        assert_eq!(
            s.step(Phase::Turning, 1.0, open, 0.0, a),
            (Phase::Turning, 0.0, TURN_COMMAND)
        );
        assert_eq!(s.step(Phase::Turning, 12.0, open, 0.0, a).0, Phase::Seeking);
        assert_eq!(
            s.step(Phase::Seeking, 12.5, blocked, 0.0, a).0,
            Phase::Seeking
        );
        let (p, f, r) = s.step(Phase::Seeking, 12.5, open, 0.0, a);
        assert_eq!((p, f, r), (Phase::Driving(0.0), DRIVE_COMMAND, 0.0));
        let (p, _, _) = s.step(Phase::Driving(0.5), 13.0, open, 0.01, a);
        assert!(
            matches!(p, Phase::Driving(d) if (d - 0.51).abs() < 1e-12),
            "{p:?}"
        );
        assert_eq!(
            s.step(Phase::Driving(0.5), 13.0, blocked, 0.01, a).0,
            Phase::Done
        );
        assert_eq!(
            s.step(Phase::Driving(0.995), 13.0, open, 0.01, a).0,
            Phase::Done
        );
        assert_eq!(
            s.step(Phase::Done, 20.0, open, 0.0, a),
            (Phase::Done, 0.0, TURN_COMMAND)
        );
        // A wall beside the way, not in it, does not stop the drive.
        let side = [[-a[1] * 1.0 + a[0] * 0.3, a[0] * 1.0 + a[1] * 0.3]];
        assert!(s.clear((&side, &[true]), a));
    }
}
