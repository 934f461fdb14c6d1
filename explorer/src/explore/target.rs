//! The target stage: the next goal, by the thesis's rule (the nearest of
//! ten random frontier samples) or grid mode's (the path-nearest safe cell
//! near a frontier cluster); grid mode waits for teammates that cut off
//! every frontier left.

use pathfinding::directed::bfs::bfs_reach;
use simx_geometry::cells::disc_offsets;
use simx_geometry::{dist, Vec2};

use crate::mapping::{Cell, OccupancyGrid};
use crate::planning::{grid_frontiers, randi, thesis_candidates};

use super::clearance::Clearance;
use super::plan_map::{block_peers, grid_plan_map};
use super::report::FinishReason;
use super::stage::{Stage, TeamWait};
use super::{Explorer, FrontierRule};

/// While teammates cut off every frontier left, look again this often,
/// seconds of simulated time.
const TEAM_RETRY_PERIOD: f64 = 1.0;

/// A target chosen, the map it was chosen on (grid mode), and whether
/// teammates alone cut off every frontier.
struct Choice {
    target: Option<Vec2>,
    chosen_on: Option<OccupancyGrid>,
    blocked_by_team: bool,
}

impl Explorer<'_> {
    /// Choose a target and plan to it; wait for teammates (grid mode, at
    /// most `stall_timeout`); or end: no candidate left.
    pub(super) fn target(&mut self, wait: Option<TeamWait>, now: f64) -> Stage {
        if wait.is_some_and(|w| now < w.retry_at) {
            return Stage::Target(wait);
        }
        let inflated = self.map.grid().inflated(self.cfg.target_inflation);
        let choice = match self.cfg.frontier {
            FrontierRule::Thesis => Choice {
                target: self.thesis_target(&inflated),
                chosen_on: None,
                blocked_by_team: false,
            },
            FrontierRule::Grid => self.grid_choice(&inflated),
        };
        let since = wait.map_or(now, |w| w.since);
        match choice.target {
            Some(target) => Stage::Pathfind {
                target,
                chosen_on: choice.chosen_on,
            },
            None if choice.blocked_by_team && now - since < self.cfg.stall_timeout => {
                self.command.forw_back_vel = 0.0;
                self.command.rot_vel = 0.0;
                Stage::Target(Some(TeamWait {
                    since,
                    retry_at: now + TEAM_RETRY_PERIOD,
                }))
            }
            None => {
                if wait.is_some() || choice.blocked_by_team {
                    self.record.stalls += 1; // waited for teammates in vain
                }
                Stage::End(FinishReason::NoCandidates)
            }
        }
    }

    /// The thesis's rule: the candidates of the flattened meshgrid list;
    /// while fewer than `random_after_failures` plans failed in a row, the
    /// nearest of `random_candidates` random draws (the first candidate if
    /// none is nearer), else one random candidate.
    fn thesis_target(&mut self, inflated: &OccupancyGrid) -> Option<Vec2> {
        let candidate = thesis_candidates(inflated, &self.mesh);
        if candidate.is_empty() {
            return None;
        }
        if self.failures >= self.cfg.random_after_failures {
            return Some(candidate[randi(&mut self.rng, candidate.len())]);
        }
        let pos = self.pose.pos;
        let mut best = candidate[0];
        let mut best_d = dist(pos, best);
        for _ in 0..self.cfg.random_candidates {
            let c = candidate[randi(&mut self.rng, candidate.len())];
            let d = dist(pos, c);
            if best_d > d {
                best = c;
                best_d = d;
            }
        }
        Some(best)
    }

    /// Grid mode: [`grid_target`] on the planning map with the teammates
    /// blocked; and, when that finds none, whether it would find one
    /// without them.
    fn grid_choice(&mut self, inflated: &OccupancyGrid) -> Choice {
        let pos = self.pose.pos;
        let clearance = self.map.clearance();
        let mut plan = grid_plan_map(self.map.grid(), &clearance, pos);
        let teammates = self.team.positions(self.simx);
        let unblocked = (!teammates.is_empty()).then(|| plan.clone());
        block_peers(&mut plan, &teammates, pos, self.cfg);
        let find =
            |plan: &OccupancyGrid| grid_target(inflated, plan, &clearance, pos, &self.visited);
        let target = find(&plan);
        let blocked_by_team =
            target.is_none() && unblocked.is_some_and(|free| find(&free).is_some());
        Choice {
            target,
            chosen_on: Some(plan),
            blocked_by_team,
        }
    }
}

/// Grid mode: breadth-first over cells free in `plan` (the planning map of
/// [`grid_plan_map`]), from the robot, to the first cell within 0.8 m of a
/// frontier cluster of `target_map` where the robot may turn on the spot
/// to scan, and that is not near an earlier failed or visited target.
fn grid_target(
    target_map: &OccupancyGrid,
    plan: &OccupancyGrid,
    clearance: &Clearance,
    pos: Vec2,
    visited: &[Vec2],
) -> Option<Vec2> {
    let spec = plan.spec;
    let size = spec.size();
    // Frontiers of the target-inflated copy, as the thesis takes its
    // candidates: the unknown inside and behind obstacles is walled off by
    // the inflated faces, so it never counts as a frontier.
    let clusters = grid_frontiers(target_map, 3);
    if clusters.is_empty() {
        return None;
    }
    // Targets sit in safe space (clear of obstacles and unknown space by
    // the footprint radius) within this distance of a frontier cell.
    let reach = (0.8 * spec.resolution).round() as i64;
    let disc = disc_offsets(reach, (reach * reach) as f64);
    let mut near = vec![false; spec.len()];
    for &cell in clusters.iter().flatten() {
        for n in size.around(cell, &disc) {
            near[size.index(n)] = true;
        }
    }
    let start = spec.cell_of(pos)?;
    let free = |&(c, r): &(usize, usize)| plan.get(c, r) == Cell::Free;
    bfs_reach(start, |&cell| size.neighbours4(cell).filter(free))
        .filter(|&(c, r)| near[size.index((c, r))] && clearance.turnable(c, r))
        .map(|(c, r)| spec.cell_center(c, r))
        .find(|&p| dist(p, pos) > 0.3 && !visited.iter().any(|b| dist(*b, p) < 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::test_maps::half_known;
    use crate::explore::ExploreConfig;

    #[test]
    fn grid_target_is_safe_near_the_frontier_and_skips_visited_targets() {
        let map = half_known();
        let cfg = ExploreConfig::thesis("youBot", 1);
        let robot = [-2.0, 0.0];
        let inflated = map.inflated(cfg.target_inflation);
        let clearance = Clearance::of(&map);
        let plan = grid_plan_map(&map, &clearance, robot);
        let t = grid_target(&inflated, &plan, &clearance, robot, &[]).expect("a frontier target");
        assert_eq!(plan.check(t), Some(Cell::Free), "target {t:?} is plannable");
        let (c, r) = map.spec.cell_of(t).unwrap();
        assert!(clearance.turnable(c, r), "the robot can turn at {t:?}");
        assert!(
            t[0] > -0.9 && t[0] < 0.0,
            "within 0.8 m of the frontier: {t:?}"
        );
        let other = grid_target(&inflated, &plan, &clearance, robot, &[t]).expect("another target");
        assert!(
            dist(other, t) >= 0.5,
            "{other:?} is not near the visited {t:?}"
        );
        // A fully known room has no frontier.
        let mut known = map.clone();
        for r in 0..known.spec.rows {
            for c in 0..known.spec.cols {
                if known.get(c, r) == Cell::Unknown {
                    known.set_cell(c, r, Cell::Occupied);
                }
            }
        }
        let inflated = known.inflated(cfg.target_inflation);
        let clearance = Clearance::of(&known);
        let plan = grid_plan_map(&known, &clearance, robot);
        assert_eq!(grid_target(&inflated, &plan, &clearance, robot, &[]), None);
    }
}
