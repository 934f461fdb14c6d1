//! The pathfind stage: a probabilistic roadmap on the planning map, and a
//! path to the target (MATLAB's `robotics.PRM` and `findpath`), or the
//! path of another planner (`--planner`, `grid_planner.rs`).

use std::time::Instant;

use rand_chacha::rand_core::RngCore;
use simx_geometry::Vec2;

use crate::error::Result;
use crate::mapping::OccupancyGrid;
use crate::output::plot_plan;
use crate::planning::Prm;

use super::clearance::Clearance;
use super::grid_planner::{kept_grid_path, PlannerChoice};
use super::plan_map::{block_peers, grid_plan_map};
use super::report::FinishReason;
use super::stage::{Route, Stage};
use super::{Explorer, FrontierRule};

impl Explorer<'_> {
    /// Plan to `target` on `chosen_on` (grid mode's first plan to a target)
    /// or on a fresh planning map; follow the path, or count a failure
    /// (more than `max_failures` in a row end the run).
    pub(super) fn pathfind(
        &mut self,
        target: Vec2,
        chosen_on: Option<OccupancyGrid>,
    ) -> Result<Stage> {
        self.record.plans += 1;
        let pos = self.pose.pos;
        // A new plan for the same target, after a teammate or a contact
        // stopped the robot, builds its own map.
        // Grid mode's clearance field, made once for the planning map and the planner.
        let clearance = (self.cfg.frontier == FrontierRule::Grid).then(|| self.map.clearance());
        let plan_map = match chosen_on {
            Some(map) => map,
            None => self.fresh_plan_map(clearance.as_deref()),
        };
        // Wall time around the planner call only: reported, never acted on.
        let planning = Instant::now();
        let (prm, found) = match (self.cfg.planner, clearance.as_deref()) {
            (PlannerChoice::Prm, _) => {
                let prm = Prm::build(
                    &plan_map,
                    self.cfg.prm_nodes,
                    self.cfg.prm_connection_distance,
                    &mut self.rng,
                );
                let found = prm.find_path(&plan_map, pos, target);
                (prm, found)
            }
            (other, clearance) => {
                let seed = self.rng.next_u64();
                let kept = &mut self.dstar;
                let ends = (pos, target);
                let found = kept_grid_path(&plan_map, clearance, ends, other, seed, kept);
                (Prm::empty(), found)
            }
        };
        self.record.plan_time.add(planning.elapsed().as_secs_f64());
        if let Some(dir) = &self.cfg.plot_dir {
            let path = found.as_ref().ok().and_then(|p| p.as_deref());
            plot_plan(
                dir,
                self.record.plans,
                self.map.grid(),
                &prm,
                path,
                pos,
                target,
            )?;
        }
        let shown = found.as_ref().ok().and_then(|p| p.as_deref());
        self.show_plan(target, &prm, shown);
        let grid = self.cfg.frontier == FrontierRule::Grid;
        if grid {
            // Once visited or failed, a target is not chosen again.
            self.visited.push(target);
        }
        if let Ok(Some(path)) = found {
            self.failures = 0;
            return Ok(Stage::PathCheck(Route {
                target,
                path,
                next: 1,
            }));
        }
        self.failures += 1;
        self.record.plan_failures += 1;
        Ok(if self.failures > self.cfg.max_failures {
            Stage::End(FinishReason::Failures)
        } else {
            Stage::Target(None)
        })
    }

    /// The planning map from the current map and position: the thesis's
    /// inflated copy, or grid mode's; teammates blocked where they stand.
    fn fresh_plan_map(&mut self, clearance: Option<&Clearance>) -> OccupancyGrid {
        let pos = self.pose.pos;
        let mut fresh = match clearance {
            None => self.map.grid().inflated(self.cfg.plan_inflation),
            Some(clearance) => grid_plan_map(self.map.grid(), clearance, pos),
        };
        let teammates = self.team.positions(self.simx);
        block_peers(&mut fresh, &teammates, pos, self.cfg);
        fresh
    }
}
