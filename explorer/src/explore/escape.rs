//! The escape guard and stage (not in the thesis): a turn on the spot that
//! does not turn, or a drive that does not drive, for [`BLOCKED_AFTER`]
//! means the footprint touches something, often in the laser's 120° blind
//! sector behind the robot. The robot backs away first: straight away from
//! the nearest known obstacle, else ahead, then ahead and to either side,
//! then sideways, until one of these moves it [`ESCAPE_DISTANCE`]; then the
//! turn is tried again, or the drive planned anew.

use std::f64::consts::FRAC_1_SQRT_2;

use simx_client::trs::{transform, youbot_hokuyo};
use simx_client::OpMode;
use simx_geometry::{angdiff, dist, sub, Rotation, Vec2};
use simx_scenes::RobotModel;

use crate::error::Result;
use crate::mapping::OccupancyGrid;

use super::plan_map::occupied_near;
use super::stage::Stage;
use super::{Explorer, Pose};

/// A commanded turn or drive that has not moved the robot for this long
/// (seconds of simulated time) is blocked by a contact.
const BLOCKED_AFTER: f64 = 1.0;
/// Escapes tried (see [`Explorer::target_escapes`]) before the stall guard
/// is left to give the move up.
const MAX_ESCAPES: u32 = 3;
/// Speed of backing away, metres per second (`youbot_drive` units: m/s of
/// the body, before its ramp).
const ESCAPE_SPEED: f64 = 0.1;
/// Backing away is done once the robot is this far from where it began, metres.
pub(super) const ESCAPE_DISTANCE: f64 = 0.12;
/// A direction that has not moved the robot 1 cm in this long (seconds) is
/// blocked too: the next one is tried.
const PROBE_TIME: f64 = 0.5;
/// Distance from the robot's centre to the nearest occupied cell centre
/// at which it can turn on the spot, metres: the footprint's circumradius
/// (0.353 m), half a cell (the wall's face may lie that much nearer) and a margin.
const TURN_CLEARANCE: f64 = 0.44;

/// Body-frame directions an [`Escape`] tries after the known way out:
/// ahead (body −y, the laser's view axis), ahead and to each side, to each side.
const ESCAPE_PROBES: [Vec2; 5] = [
    [0.0, -1.0],
    [FRAC_1_SQRT_2, -FRAC_1_SQRT_2],
    [-FRAC_1_SQRT_2, -FRAC_1_SQRT_2],
    [1.0, 0.0],
    [-1.0, 0.0],
];

/// Backing away from a contact that blocks a turn or a drive.
///
/// The laser sees 240°, so the contact may be out of sight, behind the
/// robot. Directions are tried in turn until one moves the robot
/// [`ESCAPE_DISTANCE`]: straight away from the nearest obstacle known
/// within reach of the turn (if any), then [`ESCAPE_PROBES`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Escape {
    /// Where the robot began, world metres.
    start: Vec2,
    /// How far to back away, metres.
    distance: f64,
    /// World direction away from the nearest known obstacle.
    away: Option<Vec2>,
    /// The direction being tried (0: `away`, k: `ESCAPE_PROBES[k − 1]`),
    /// and when and where its try began.
    probe: usize,
    probe_since: f64,
    probe_from: Vec2,
}

impl Escape {
    pub(super) fn new(now: f64, pos: Vec2, away: Option<Vec2>, distance: f64) -> Escape {
        Escape {
            start: pos,
            distance,
            away,
            probe: if away.is_some() { 0 } else { 1 },
            probe_since: now,
            probe_from: pos,
        }
    }

    /// The world direction to move in now, or `None` when done (far enough
    /// away, or every direction tried).
    fn next_direction(&mut self, now: f64, pos: Vec2, yaw: f64) -> Option<Vec2> {
        if dist(pos, self.start) >= self.distance {
            return None;
        }
        if now - self.probe_since >= PROBE_TIME {
            if dist(pos, self.probe_from) < 0.01 {
                self.probe += 1;
            }
            self.probe_since = now;
            self.probe_from = pos;
        }
        if self.probe == 0 {
            return self.away;
        }
        let body = ESCAPE_PROBES.get(self.probe - 1)?;
        Some(Rotation::from_angle(yaw).apply(*body))
    }
}

/// Whether a commanded turn or drive has moved the robot lately.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct MotionWatch {
    /// (sim time, pose) since which the robot has not moved noticeably.
    since: Option<(f64, Pose)>,
}

impl MotionWatch {
    /// True once the robot, commanded to move, has moved less than 0.5° and
    /// 5 mm for [`BLOCKED_AFTER`].
    fn blocked(&mut self, now: f64, pose: Pose) -> bool {
        let (t0, p0) = *self.since.get_or_insert((now, pose));
        if angdiff(pose.yaw, p0.yaw).abs() > 0.5f64.to_radians() || dist(pose.pos, p0.pos) > 0.005 {
            self.since = Some((now, pose));
            return false;
        }
        now - t0 >= BLOCKED_AFTER
    }
}

impl Explorer<'_> {
    /// The escape stage: back away, then resume.
    pub(super) fn escape(
        &mut self,
        mut escape: Escape,
        resume: Box<Stage>,
        now: f64,
    ) -> Result<Stage> {
        self.read_pose()?;
        Ok(
            match escape.next_direction(now, self.pose.pos, self.pose.yaw) {
                Some(direction) => {
                    // World direction to the body frame: forwBackVel is +y, leftRightVel +x.
                    let body = Rotation::from_angle(self.pose.yaw).apply_inverse(direction);
                    self.command.left_right_vel = ESCAPE_SPEED * body[0];
                    self.command.forw_back_vel = ESCAPE_SPEED * body[1];
                    self.command.rot_vel = 0.0;
                    Stage::Escape { escape, resume }
                }
                None => {
                    self.command.forw_back_vel = 0.0;
                    self.command.left_right_vel = 0.0;
                    *resume
                }
            },
        )
    }

    /// The escape guard, after the stages of a step: a turn or drive that a
    /// contact blocks starts an escape (at most [`MAX_ESCAPES`] in a row;
    /// past them the stall guard gives the move up instead).
    pub(super) fn escape_guard(&mut self, now: f64) -> Result<()> {
        let turning = self.stage.turns_in_place() && self.command.rot_vel.abs() >= 0.05;
        let driving =
            matches!(self.stage, Stage::Forward { .. }) && self.command.forw_back_vel.abs() >= 0.02;
        // Counted since the loop last ended a step in target (a failed
        // plan, or waiting for teammates).
        if matches!(self.stage, Stage::Target(_)) {
            self.target_escapes = 0;
        }
        if !(turning || driving) || self.target_escapes >= MAX_ESCAPES {
            self.motion = MotionWatch::default();
            return Ok(());
        }
        if !self.motion.blocked(now, self.pose) {
            return Ok(());
        }
        let away = self.way_out()?;
        let (pos, stage) = (self.pose.pos, self.stage.name());
        tracing::debug!(robot = %self.cfg.robot, ?stage, x = pos[0], y = pos[1], ?away, "move blocked: backing away");
        self.motion = MotionWatch::default();
        self.record.escapes += 1;
        self.target_escapes += 1;
        // A blocked turn is tried again; a blocked drive plans anew from where it backed to.
        let resume = match std::mem::replace(&mut self.stage, Stage::Target(None)) {
            Stage::Forward { route, .. } => Stage::Pathfind {
                target: route.target,
                chosen_on: None,
            },
            turn => turn,
        };
        self.stage = Stage::Escape {
            escape: Escape::new(now, pos, away, ESCAPE_DISTANCE),
            resume: Box::new(resume),
        };
        self.command.rot_vel = 0.0;
        Ok(())
    }

    /// Straight away from the nearest laser hit, teammate or known obstacle
    /// that can keep the robot from turning, if any.
    fn way_out(&mut self) -> Result<Option<Vec2>> {
        let mut near = self.live_hits()?;
        near.extend(self.team.positions(self.simx));
        Ok(away_from_nearest(self.map.grid(), &near, self.pose.pos))
    }

    /// This step's laser hits, world metres.
    pub(super) fn live_hits(&mut self) -> Result<Vec<Vec2>> {
        let (p, e) = self.pose_reading()?;
        let trf = transform(p, e);
        let (pts, contacts) = youbot_hokuyo(self.simx, &self.handles, OpMode::Buffer, Some(&trf));
        Ok(pts
            .iter()
            .zip(&contacts)
            .filter(|(_, hit)| **hit)
            .map(|(q, _)| [q[0], q[1]])
            .collect())
    }
}

/// The unit world direction straight away from the nearest of the occupied
/// cells of `map` and the points `near` (laser hits, teammates' centres)
/// that can keep the robot at `pos` from turning on the spot, if any.
fn away_from_nearest(map: &OccupancyGrid, near: &[Vec2], pos: Vec2) -> Option<Vec2> {
    // A teammate's centre counts from two circumradii: two footprints turning.
    let teammate_reach = 2.0 * RobotModel::YouBot.footprint_radius() + 0.03;
    let points = near
        .iter()
        .copied()
        .filter(|q| dist(pos, *q) < TURN_CLEARANCE.max(teammate_reach));
    away_from_closest(pos, occupied_near(map, pos, TURN_CLEARANCE).chain(points))
        .map(|(direction, _)| direction)
}

/// The unit world direction from the point of `points` closest to `pos`
/// (points within 1 μm of it, which give no direction, left out) to `pos`,
/// and that point's distance, metres.
pub(super) fn away_from_closest(
    pos: Vec2,
    points: impl Iterator<Item = Vec2>,
) -> Option<(Vec2, f64)> {
    let (d, q) = points
        .map(|q| (dist(pos, q), q))
        .filter(|(d, _)| *d > 1e-6)
        .min_by(|a, b| a.0.total_cmp(&b.0))?;
    let v = sub(pos, q);
    Some(([v[0] / d, v[1] / d], d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::test_maps::half_known;

    #[test]
    fn an_escape_tries_the_known_way_out_then_each_direction_until_one_moves() {
        let yaw = 0.0; // body −y (ahead) is world −y
        let mut e = Escape::new(10.0, [0.0, 0.0], Some([1.0, 0.0]), ESCAPE_DISTANCE);
        assert_eq!(e.next_direction(10.0, [0.0, 0.0], yaw), Some([1.0, 0.0]));
        // Not moved within PROBE_TIME: the next direction, ahead.
        let ahead = e
            .next_direction(10.0 + PROBE_TIME, [0.0, 0.0], yaw)
            .unwrap();
        assert!(dist(ahead, [0.0, -1.0]) < 1e-12, "{ahead:?}");
        // Moving, though not yet far enough: the same direction.
        let t = 10.0 + 2.0 * PROBE_TIME;
        assert_eq!(e.next_direction(t, [0.0, -0.05], yaw), Some(ahead));
        // Far enough: done.
        assert_eq!(
            e.next_direction(t + 0.05, [0.0, -ESCAPE_DISTANCE], yaw),
            None
        );

        // Nothing known nearby: starts ahead; every direction blocked: gives up.
        let mut e = Escape::new(0.0, [0.0, 0.0], None, ESCAPE_DISTANCE);
        let mut tries = 0;
        let mut t = 0.0;
        while e.next_direction(t, [0.0, 0.0], yaw).is_some() {
            tries += 1;
            t += PROBE_TIME;
            assert!(tries <= ESCAPE_PROBES.len(), "never gives up");
        }
        assert_eq!(tries, ESCAPE_PROBES.len());
    }

    #[test]
    fn the_way_out_is_away_from_the_nearest_obstacle() {
        let map = half_known();
        // Wall cell centres at y = 1.95: nearest straight above a robot at y = 1.6.
        let away = away_from_nearest(&map, &[], [-1.05, 1.6]).unwrap();
        assert!(dist(away, [0.0, -1.0]) < 1e-9, "{away:?}");
        // Nothing within reach of a turn in the open; a teammate 0.7 m away is.
        assert_eq!(away_from_nearest(&map, &[], [-1.05, 0.0]), None);
        let away = away_from_nearest(&map, &[[-1.75, 0.0]], [-1.05, 0.0]).unwrap();
        assert!(dist(away, [1.0, 0.0]) < 1e-9, "{away:?}");
    }

    #[test]
    fn a_robot_that_does_not_move_is_blocked_after_a_second() {
        let mut watch = MotionWatch::default();
        let still = Pose {
            pos: [1.0, 1.0],
            yaw: 0.3,
        };
        assert!(!watch.blocked(0.0, still));
        assert!(!watch.blocked(BLOCKED_AFTER - 0.05, still));
        assert!(watch.blocked(BLOCKED_AFTER, still));
        // A move of 1 cm starts the second again.
        let moved = Pose {
            pos: [1.01, 1.0],
            ..still
        };
        assert!(!watch.blocked(BLOCKED_AFTER + 0.05, moved));
        assert!(!watch.blocked(2.0 * BLOCKED_AFTER, moved));
    }
}
