//! The scan stage: two half turns on the spot, every step's laser scan
//! mapped (free inside the scan polygon, occupied at the hits).

use std::f64::consts::PI;

use simx_client::trs::{transform, youbot_hokuyo};
use simx_client::OpMode;
use simx_geometry::angdiff;

use crate::error::Result;

use super::live_map::PendingScan;
use super::stage::{Stage, Sweep};
use super::teammates::on_footprint;
use super::Explorer;

impl Explorer<'_> {
    /// Map this step's scan, then turn: by π from where the scan began,
    /// then by π again; then choose a target.
    pub(super) fn scan(&mut self, sweep: Sweep) -> Result<Stage> {
        let (p, e) = self.read_pose()?;
        self.map_scan(p, e);
        let yaw = self.pose.yaw;
        let mut sweep = match sweep {
            Sweep::Start => Sweep::First { goal: yaw + PI },
            turning => turning,
        };
        if let Sweep::First { goal } = sweep {
            if self.turn_to(goal, yaw) {
                sweep = Sweep::Second { goal: yaw + PI };
            }
        }
        if let Sweep::Second { goal } = sweep {
            if self.turn_to(goal, yaw) {
                self.record.scans += 1;
                self.show_scan(true);
                return Ok(Stage::Target(None));
            }
        }
        self.show_scan(false);
        Ok(Stage::Scan(sweep))
    }

    /// `rotVel = angdiff(goal, yaw)`, until the heading error and the last
    /// step's turn are both within the thesis's tolerances: then stop
    /// turning and return true.
    pub(super) fn turn_to(&mut self, goal: f64, yaw: f64) -> bool {
        self.command.rot_vel = angdiff(goal, yaw);
        let done = angdiff(goal, yaw).abs() < self.cfg.heading_tolerance
            && angdiff(self.previous_yaw, yaw).abs() < self.cfg.settle_tolerance;
        if done {
            self.command.rot_vel = 0.0;
        }
        self.previous_yaw = yaw;
        done
    }

    /// The thesis's map update: every cell inside the polygon of the
    /// robot's position and the scan's points is free, every hit occupied
    /// (except hits on a teammate, which is not a wall); and the hits of
    /// earlier scans stay occupied unless `keep_hits` is off (see
    /// [`super::walls`]).
    ///
    /// The reads happen now; the mapping waits for the step's trigger
    /// ([`super::live_map`]).
    fn map_scan(&mut self, p: [f64; 3], e: [f64; 3]) {
        let pos = self.pose.pos;
        let trf = transform(p, e);
        let (pts, contacts) = youbot_hokuyo(self.simx, &self.handles, OpMode::Buffer, Some(&trf));
        let mut polygon = Vec::with_capacity(pts.len() + 2);
        polygon.push(pos);
        polygon.extend(pts.iter().map(|q| [q[0], q[1]]));
        polygon.push(pos);
        let teammates = self.team.frames(self.simx);
        let hits = pts
            .iter()
            .zip(&contacts)
            .filter(|(_, hit)| **hit)
            .map(|(q, _)| [q[0], q[1]])
            .filter(|&q| !teammates.iter().any(|f| on_footprint(f, q)))
            .collect();
        self.map.defer(PendingScan { polygon, hits });
    }
}
