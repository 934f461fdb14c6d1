//! Following a path: path_check, rotate and forward.
//!
//! The youBot drives along its body −y axis (a negative `forwBackVel` is
//! ahead, the laser's view axis), so it faces a waypoint when its yaw is
//! the waypoint's bearing plus π/2.

use std::f64::consts::FRAC_PI_2;

use simx_geometry::{angdiff, bearing, dist, Rotation, Vec2};

use crate::error::Result;

use super::grid_planner::PlannerChoice;
use super::stage::{Route, Stage, Sweep};
use super::Explorer;

impl Explorer<'_> {
    /// Waypoints left before the end of a path: the thesis stops two short
    /// of it (MATLAB: `path_stage <= path_stages - 2`, 1-based), at the last
    /// roadmap node before the goal. The other planners' paths have no
    /// roadmap nodes (and a straight one has no waypoint but its ends), so
    /// they are followed to the goal.
    fn skip_last(&self) -> usize {
        if self.cfg.follow_to_goal || self.cfg.planner != PlannerChoice::Prm {
            0
        } else {
            2
        }
    }

    /// Whether a teammate stands in the way of the creep while turning: the
    /// thesis's creep is not in its single-robot loop's way, but two robots
    /// turning towards each other would meet.
    fn creep_blocked(&mut self) -> bool {
        if self.command.forw_back_vel == 0.0 {
            return false;
        }
        let pos = self.pose.pos;
        let ahead = Rotation::from_angle(self.pose.yaw).apply([0.0, -1.0]);
        let towards = [pos[0] + ahead[0], pos[1] + ahead[1]];
        self.team
            .in_the_way(self.simx, pos, towards, self.cfg.peer_distance)
    }

    /// The yaw that faces `waypoint` from the robot's position.
    fn heading_to(&self, waypoint: Vec2) -> f64 {
        bearing(self.pose.pos, waypoint) + FRAC_PI_2
    }

    /// path_check: turn to the next waypoint, or scan at the end of the
    /// path; either is a turn on the spot, which the turn guard checks.
    pub(super) fn path_check(&mut self, route: Route, now: f64) -> Result<Stage> {
        let turn = if route.next + self.skip_last() < route.path.len() {
            let heading = self.heading_to(route.path[route.next]);
            Stage::Rotate { route, heading }
        } else {
            Stage::Scan(Sweep::Start)
        };
        self.turn_guard(turn, now)
    }

    /// rotate: turn on the spot (the thesis keeps the last `forwBackVel`,
    /// so the robot creeps, unless `stop_while_turning` or a teammate stands
    /// in the way of the creep), then forward.
    pub(super) fn rotate(&mut self, route: Route, heading: f64) -> Result<Stage> {
        self.read_pose()?;
        if self.cfg.stop_while_turning || self.creep_blocked() {
            self.command.forw_back_vel = 0.0;
        }
        Ok(if self.turn_to(heading, self.pose.yaw) {
            Stage::Forward {
                route,
                blocked_since: None,
            }
        } else {
            Stage::Rotate { route, heading }
        })
    }

    /// forward: steer at the waypoint and drive, `forwBackVel = −gain ·
    /// distance` while the heading error is small; stop for a teammate in
    /// the way, and plan again around it after waiting. At a waypoint, or
    /// once the last leg's speed has died away, back to path_check.
    pub(super) fn forward(
        &mut self,
        mut route: Route,
        blocked_since: Option<f64>,
        now: f64,
    ) -> Result<Stage> {
        self.read_pose()?;
        let (pos, yaw) = (self.pose.pos, self.pose.yaw);
        let waypoint = route.path[route.next];
        self.command.rot_vel = angdiff(self.heading_to(waypoint), yaw);
        let d = dist(pos, waypoint);
        let turn = if self.cfg.heading_check_abs {
            self.command.rot_vel.abs()
        } else {
            self.command.rot_vel
        };
        let gain = self.cfg.forward_gain;
        self.command.forw_back_vel = if 100.0 * turn < gain * d {
            -gain * d
        } else {
            0.0
        };
        let blocked = self
            .team
            .in_the_way(self.simx, pos, waypoint, self.cfg.peer_distance);
        if blocked {
            self.command.forw_back_vel = 0.0;
        }
        if route.next + self.skip_last() + 1 == route.path.len() {
            if self.command.forw_back_vel.abs() < 0.001 {
                self.command.forw_back_vel = 0.0;
                self.command.rot_vel = 0.0;
                route.next += 1;
                return Ok(Stage::PathCheck(route));
            }
        } else if d < self.cfg.waypoint_tolerance {
            route.next += 1;
            return Ok(Stage::PathCheck(route));
        }
        if !blocked {
            return Ok(Stage::Forward {
                route,
                blocked_since: None,
            });
        }
        let since = blocked_since.unwrap_or(now);
        if now - since > self.cfg.peer_wait * (1 + self.team.rank()) as f64 {
            // Same target, a new plan around the teammate where it stands.
            return Ok(Stage::Pathfind {
                target: route.target,
                chosen_on: None,
            });
        }
        Ok(Stage::Forward {
            route,
            blocked_since: Some(since),
        })
    }
}
