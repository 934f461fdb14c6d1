//! The pathfind stage with the other planners of the thesis's chapter 4
//! (`simx-explore --planner`): the planning map as a planner grid, a path
//! from DXform, D*, the Voronoi roadmap, RRT or Bug2, then only the
//! waypoints the drive needs.

use simx_geometry::{dist, Vec2};
use simx_planners::rrt::segment_free;
use simx_planners::{plan_world, Dstar, Grid, Metric, PlanError, Planner, RrtConfig};

use crate::mapping::{Cell, OccupancyGrid};
use crate::planning::PlanError as PrmError;

use super::clearance::Clearance;

/// Which planner the pathfind stage runs (`simx-explore --planner`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlannerChoice {
    /// The thesis's probabilistic roadmap (MATLAB's `robotics.PRM`).
    Prm,
    /// The distance transform, 8-connected (Corke's `DXform`).
    Dxform,
    /// D*, planned on each planning map (Corke's `Dstar`).
    Dstar,
    /// A roadmap on the thinned free space, searched as a graph (the toolbox's Voronoi planner).
    Voronoi,
    /// A rapidly exploring random tree for the holonomic youBot, shortcut.
    Rrt,
    /// Bug2 on the planning map (Corke's `Bug2`).
    Bug2,
}

impl PlannerChoice {
    /// The planner's name, as `--planner` takes it and summaries give it.
    pub fn as_str(self) -> &'static str {
        match self {
            PlannerChoice::Prm => "prm",
            PlannerChoice::Dxform => "dxform",
            PlannerChoice::Dstar => "dstar",
            PlannerChoice::Voronoi => "voronoi",
            PlannerChoice::Rrt => "rrt",
            PlannerChoice::Bug2 => "bug2",
        }
    }
}

/// `map` as a planner grid: free cells are free; occupied and unknown ones
/// are obstacles, as the PRM treats them.
pub fn planner_grid(map: &OccupancyGrid) -> Grid {
    grid_free_where(map, |_, _| true)
}

/// `map` as a planner grid whose free cells are those free in `map` for
/// which `keep(col, row)` holds.
fn grid_free_where(map: &OccupancyGrid, keep: impl Fn(usize, usize) -> bool) -> Grid {
    let spec = map.spec;
    let occupied = (0..spec.rows)
        .flat_map(|r| (0..spec.cols).map(move |c| (c, r)))
        .map(|(c, r)| map.get(c, r) != Cell::Free || !keep(c, r))
        .collect();
    Grid::new(spec.cols, spec.rows, occupied, spec.origin, spec.resolution)
        .expect("an occupancy grid has cols × rows cells and a positive resolution")
}

/// A path from `start` to `goal` with `choice` (any planner but the PRM,
/// which has its own roadmap), pruned to the waypoints the drive needs;
/// `Ok(None)` when the planner finds none, an error (as the PRM's) for an
/// endpoint that is not on a free cell. `seed` seeds RRT.
pub fn grid_path(
    map: &OccupancyGrid,
    start: Vec2,
    goal: Vec2,
    choice: PlannerChoice,
    seed: u64,
) -> Result<Option<Vec<Vec2>>, PrmError> {
    let mut kept = KeptDstar::default();
    kept_grid_path(map, None, (start, goal), choice, seed, &mut kept)
}

/// [`grid_path`], D* replanning on `kept` when it can; with grid mode's
/// `clearance` field, [`clearance_planned`] and [`prune_for_turns`]
/// instead. `map` is the planning map (teammates blocked).
pub(super) fn kept_grid_path(
    map: &OccupancyGrid,
    clearance: Option<&Clearance>,
    (start, goal): (Vec2, Vec2),
    choice: PlannerChoice,
    seed: u64,
    kept: &mut KeptDstar,
) -> Result<Option<Vec<Vec2>>, PrmError> {
    check_ends(map, start, goal)?;
    let grid = planner_grid(map);
    let Some(clearance) = clearance else {
        let found = match choice {
            PlannerChoice::Dstar => kept.path(&grid, unit_costs(&grid), start, goal),
            other => plan_world(&grid, start, goal, library_planner(other, &grid, seed)),
        };
        return finish(found, start, goal, |path| prune(&grid, path));
    };
    let found = clearance_planned(map, clearance, &grid, (start, goal), choice, seed, kept);
    finish(found, start, goal, |path| {
        prune_for_turns(&grid, clearance, path)
    })
}

/// Grid mode's planner answer on `grid` (the planning map `map` as a
/// planner grid): D* on the cost map of `clearance` (so that paths keep to
/// the middle of corridors and cross doors square), or any other planner
/// on the cells where the robot could turn, then on all of `grid`.
fn clearance_planned(
    map: &OccupancyGrid,
    clearance: &Clearance,
    grid: &Grid,
    (start, goal): (Vec2, Vec2),
    choice: PlannerChoice,
    seed: u64,
    kept: &mut KeptDstar,
) -> Result<Vec<Vec2>, PlanError> {
    match choice {
        PlannerChoice::Dstar => kept.path(grid, clearance_costs(map, clearance), start, goal),
        // RRT's tree grows as far as it is let, failed or not: once.
        PlannerChoice::Rrt => plan_world(grid, start, goal, library_planner(choice, grid, seed)),
        // Planners that know no costs hug whatever is nearest: first on the
        // cells where the robot could turn, then on those a leg may cross.
        other => {
            let roomy = roomy_grid(map, clearance, start);
            plan_world(&roomy, start, goal, library_planner(other, &roomy, seed))
                .or_else(|_| plan_world(grid, start, goal, library_planner(other, grid, seed)))
        }
    }
}

/// The D* an explorer keeps from plan to plan, so that a new plan to the
/// same goal on the same grid only propagates the cells whose cost changed
/// (`modify_costs`, then Stentz's replan for the start) instead of planning
/// from scratch.
#[derive(Debug, Clone, Default)]
pub(super) struct KeptDstar {
    dstar: Option<Dstar>,
    /// Plans that reused the kept D*.
    pub reuses: u64,
}

impl KeptDstar {
    /// The path from `start` to `goal` on `cost` (row-major on `grid`):
    /// replanned on the kept D* if it has that goal and size, else planned
    /// from scratch (and kept).
    fn path(
        &mut self,
        grid: &Grid,
        cost: Vec<f64>,
        start: Vec2,
        goal: Vec2,
    ) -> Result<Vec<Vec2>, PlanError> {
        let (start, goal) = (grid.cell_of_checked(start)?, grid.cell_of_checked(goal)?);
        let size = (grid.cols(), grid.rows());
        let kept = self
            .dstar
            .take()
            .filter(|d| d.goal() == Some(goal) && d.size() == size);
        let dstar = match kept {
            Some(mut dstar) if !cost[goal.1 * size.0 + goal.0].is_infinite() => {
                self.reuses += 1;
                dstar.update_costs(&cost)?;
                dstar.replan_for(start)?;
                dstar
            }
            _ => {
                let mut dstar = Dstar::from_costs(size.0, size.1, cost)?;
                dstar.plan(goal)?;
                dstar
            }
        };
        let path = dstar.path_from(start);
        self.dstar = Some(dstar);
        Ok(grid.to_world(&path?))
    }
}

/// D* on the clearance cost map: [`Clearance::cost`] on the cells free in
/// `map` (those cleared round the robot cost the most a passable cell
/// does), ∞ elsewhere.
fn clearance_costs(map: &OccupancyGrid, clearance: &Clearance) -> Vec<f64> {
    let spec = map.spec;
    (0..spec.rows)
        .flat_map(|r| (0..spec.cols).map(move |c| (c, r)))
        .map(|(c, r)| match map.get(c, r) {
            Cell::Free => clearance.cost(c, r).min(Clearance::NARROW_COST),
            _ => f64::INFINITY,
        })
        .collect()
}

/// The toolbox's default cost map of `grid`: 1 on free cells, ∞ on occupied ones.
fn unit_costs(grid: &Grid) -> Vec<f64> {
    let cost = |o: &bool| if *o { f64::INFINITY } else { 1.0 };
    grid.occupied().iter().map(cost).collect()
}

/// `map` as a planner grid with only the cells where the robot has room to
/// turn ([`Clearance::TURN`]) free, and those within a leg's clearance of
/// `start` (so that a robot beside a wall can leave it).
fn roomy_grid(map: &OccupancyGrid, clearance: &Clearance, start: Vec2) -> Grid {
    let spec = map.spec;
    grid_free_where(map, |c, r| {
        clearance.turnable(c, r) || dist(spec.cell_center(c, r), start) <= Clearance::PASS
    })
}

/// The endpoints must lie on free cells of `map`.
fn check_ends(map: &OccupancyGrid, start: Vec2, goal: Vec2) -> Result<(), PrmError> {
    if map.check(start) != Some(Cell::Free) {
        return Err(PrmError::InvalidStart);
    }
    if map.check(goal) != Some(Cell::Free) {
        return Err(PrmError::InvalidGoal);
    }
    Ok(())
}

/// The library's planner for `choice` on `grid`.
fn library_planner(choice: PlannerChoice, grid: &Grid, seed: u64) -> Planner {
    match choice {
        PlannerChoice::Prm | PlannerChoice::Dxform => Planner::DXform(Metric::Euclidean),
        PlannerChoice::Dstar => Planner::Dstar,
        PlannerChoice::Voronoi => Planner::Voronoi,
        PlannerChoice::Rrt => Planner::Rrt {
            config: RrtConfig {
                max_nodes: 20_000,
                ..RrtConfig::default()
            },
            seed,
        },
        PlannerChoice::Bug2 => Planner::Bug2 {
            max_steps: 4 * grid.len(),
        },
    }
}

/// A planner's answer as the pathfind stage takes it: the ends set to the
/// robot and the target themselves (the grid planners give cell centres),
/// then pruned.
fn finish(
    found: Result<Vec<Vec2>, PlanError>,
    start: Vec2,
    goal: Vec2,
    prune: impl FnOnce(&[Vec2]) -> Vec<Vec2>,
) -> Result<Option<Vec<Vec2>>, PrmError> {
    match found {
        Ok(mut path) => {
            path[0] = start;
            *path.last_mut().expect("a path has its two ends") = goal;
            Ok(Some(prune(&path)))
        }
        Err(PlanError::NoPath | PlanError::Trapped) => Ok(None),
        Err(PlanError::Occupied("start", ..)) => Err(PrmError::InvalidStart),
        Err(_) => Err(PrmError::InvalidGoal),
    }
}

/// How far ahead [`prune`] looks from a kept waypoint, in waypoints: it
/// bounds the line tests on a long path (a Bug2 walk round a whole map) to
/// this many per waypoint.
const PRUNE_REACH: usize = 1000;

/// The waypoints of `path` the drive needs: from each kept one, the
/// farthest later one (at most [`PRUNE_REACH`] on) it sees along a free
/// segment of `grid` (sampled every quarter cell, the planners' own test),
/// so that a cell path becomes a few straight legs. The ends are kept.
pub fn prune(grid: &Grid, path: &[Vec2]) -> Vec<Vec2> {
    let mut kept = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let far = (i + 1..path.len().min(i + 1 + PRUNE_REACH))
            .rev()
            .find(|&j| j == i + 1 || segment_free(grid, path[i], path[j]))
            .expect("the next waypoint is always a candidate");
        kept.push(path[far]);
        i = far;
    }
    kept
}

/// Grid mode's [`prune`]: from each kept waypoint, the farthest later one
/// (at most [`PRUNE_REACH`] on) that a straight leg reaches
/// ([`Clearance::leg_clear`], on cells free in `grid`) and where the robot
/// has room to turn; failing that, the farthest it reaches; failing that,
/// the next. The ends are kept.
pub(super) fn prune_for_turns(grid: &Grid, clearance: &Clearance, path: &[Vec2]) -> Vec<Vec2> {
    let last = path.len() - 1;
    let reaches = |a: Vec2, b: Vec2| clearance.leg_clear(a, b) && segment_free(grid, a, b);
    let mut kept = vec![path[0]];
    let mut i = 0;
    while i < last {
        let ahead = i + 1..=last.min(i + PRUNE_REACH);
        let mut seen = ahead.rev().filter(|&j| reaches(path[i], path[j]));
        let first_seen = seen.next();
        let turnable = first_seen
            .into_iter()
            .chain(seen)
            .find(|&j| j == last || clearance.at_point(path[j]) >= Clearance::TURN);
        let next = turnable.or(first_seen).unwrap_or(i + 1);
        kept.push(path[next]);
        i = next;
    }
    kept
}

#[cfg(test)]
mod tests {
    use simx_scenes::GridSpec;

    use super::*;

    /// A 4 m × 3 m free room at 10 cells/m with a wall at x = 0 up to y = 0.5 m.
    fn room() -> OccupancyGrid {
        let spec = GridSpec {
            origin: [-2.0, -1.5],
            resolution: 10.0,
            cols: 40,
            rows: 30,
        };
        let mut map = OccupancyGrid::new(spec);
        for r in 0..30 {
            for c in 0..40 {
                let wall = c == 20 && r < 20;
                map.set_cell(c, r, if wall { Cell::Occupied } else { Cell::Free });
            }
        }
        map
    }

    #[test]
    fn every_planner_goes_round_the_wall_in_few_straight_legs() {
        let map = room();
        let (start, goal) = ([-1.5, -1.0], [1.5, -1.0]);
        for choice in [
            PlannerChoice::Dxform,
            PlannerChoice::Dstar,
            PlannerChoice::Voronoi,
            PlannerChoice::Rrt,
            PlannerChoice::Bug2,
        ] {
            let path = grid_path(&map, start, goal, choice, 7).unwrap().unwrap();
            assert_eq!(
                (path[0], *path.last().unwrap()),
                (start, goal),
                "{choice:?}"
            );
            assert!(path.len() <= 12, "{choice:?}: {} waypoints", path.len());
            let grid = planner_grid(&map);
            for leg in path.windows(2) {
                assert!(segment_free(&grid, leg[0], leg[1]), "{choice:?}: {leg:?}");
            }
            let over_the_wall = path.iter().any(|p| p[1] > 0.5);
            assert!(
                over_the_wall,
                "{choice:?} must pass above the wall: {path:?}"
            );
        }
    }

    #[test]
    fn endpoints_off_free_cells_are_errors_and_a_closed_goal_is_no_path() {
        let mut map = room();
        assert_eq!(
            grid_path(&map, [0.05, -1.0], [1.5, -1.0], PlannerChoice::Dxform, 1),
            Err(PrmError::InvalidStart)
        );
        for r in 0..30 {
            map.set_cell(20, r, Cell::Occupied);
        }
        assert_eq!(
            grid_path(&map, [-1.5, -1.0], [1.5, -1.0], PlannerChoice::Dstar, 1),
            Ok(None)
        );
    }

    /// Two 2 m × 3 m rooms at 10 cells/m side by side, walled round, joined
    /// by a door of 0.9 m in the wall of cells at x = 0.05 m.
    fn two_rooms() -> OccupancyGrid {
        let mut map = room();
        for r in 0..30 {
            for c in 0..40 {
                let p = map.spec.cell_center(c, r);
                let outer = c == 0 || c == 39 || r == 0 || r == 29;
                let wall = c == 20 && p[1].abs() > 0.45;
                map.set_cell(
                    c,
                    r,
                    if outer || wall {
                        Cell::Occupied
                    } else {
                        Cell::Free
                    },
                );
            }
        }
        map
    }

    /// Grid mode's path on `map` with `choice`, planned from scratch (seed 1).
    fn grid_mode_path(
        map: &OccupancyGrid,
        clearance: &Clearance,
        ends: (Vec2, Vec2),
        choice: PlannerChoice,
    ) -> Option<Vec<Vec2>> {
        let mut kept = KeptDstar::default();
        kept_grid_path(map, Some(clearance), ends, choice, 1, &mut kept).unwrap()
    }

    #[test]
    fn grid_mode_crosses_a_door_straight_and_turns_only_where_there_is_room() {
        let map = two_rooms();
        let clearance = Clearance::of(&map);
        let (start, goal) = ([-1.0, -1.0], [1.0, 1.0]);
        // Every planner finds the door; the shortest-path ones hug its jambs.
        for choice in [
            PlannerChoice::Dxform,
            PlannerChoice::Voronoi,
            PlannerChoice::Rrt,
        ] {
            let path = grid_mode_path(&map, &clearance, (start, goal), choice);
            assert!(path.is_some(), "{choice:?} finds the door");
        }
        // D* on the clearance costs keeps its legs clear and turns in the open.
        let choice = PlannerChoice::Dstar;
        let path = grid_mode_path(&map, &clearance, (start, goal), choice)
            .unwrap_or_else(|| panic!("{choice:?} finds the door"));
        assert_eq!((path[0], *path.last().unwrap()), (start, goal));
        for leg in path.windows(2) {
            assert!(clearance.leg_clear(leg[0], leg[1]), "{choice:?}: {leg:?}");
        }
        for p in &path[1..path.len() - 1] {
            assert!(
                clearance.at_point(*p) >= Clearance::TURN,
                "{choice:?} turns at {p:?}, too near a wall: {path:?}"
            );
        }
        // D* keeps to the middle of the door: its leg through it crosses x = 0
        // within a cell of the door's centre line.
        let crossing = path
            .windows(2)
            .find(|l| l[0][0] < 0.0 && l[1][0] > 0.0)
            .unwrap();
        let t = -crossing[0][0] / (crossing[1][0] - crossing[0][0]);
        let y = crossing[0][1] + t * (crossing[1][1] - crossing[0][1]);
        assert!(y.abs() <= 0.1, "crosses the door at y = {y}: {path:?}");
    }

    /// The cost of a cell path (as world points) on `cost`, arc by arc.
    fn path_cost(grid: &Grid, cost: &[f64], path: &[Vec2]) -> f64 {
        let at = |p: Vec2| {
            let (c, r) = grid.cell_of_checked(p).unwrap();
            ((c as f64, r as f64), cost[r * grid.cols() + c])
        };
        path.windows(2)
            .map(|w| {
                let ((a, ca), (b, cb)) = (at(w[0]), at(w[1]));
                simx_geometry::dist([a.0, a.1], [b.0, b.1]) * (ca + cb) / 2.0
            })
            .sum()
    }

    #[test]
    fn a_kept_dstar_replans_to_the_same_goal_as_cheaply_as_from_scratch() {
        let mut map = two_rooms();
        let clearance = Clearance::of(&map);
        let goal = [1.0, 1.0];
        let mut kept = KeptDstar::default();
        let grid = planner_grid(&map);
        let first = kept.path(&grid, clearance_costs(&map, &clearance), [-1.0, -1.0], goal);
        assert!(first.is_ok() && kept.reuses == 0);
        // A teammate now stands in the door's way on the left; the robot moved on.
        for (c, r) in super::super::plan_map::cells_in_disc(&map.spec, [-0.4, 0.3], 0.3) {
            map.set_cell(c, r, Cell::Occupied);
        }
        for start in [[-1.2, -0.5], [-0.6, -1.1]] {
            let grid = planner_grid(&map);
            let cost = clearance_costs(&map, &clearance);
            let replanned = kept.path(&grid, cost.clone(), start, goal).unwrap();
            let fresh = KeptDstar::default()
                .path(&grid, cost.clone(), start, goal)
                .unwrap();
            let (a, b) = (
                path_cost(&grid, &cost, &replanned),
                path_cost(&grid, &cost, &fresh),
            );
            assert!((a - b).abs() < 1e-6, "{a} vs {b} from {start:?}");
        }
        assert_eq!(kept.reuses, 2);
        // Another goal plans from scratch.
        let grid = planner_grid(&map);
        let cost = clearance_costs(&map, &clearance);
        kept.path(&grid, cost, [-1.0, -1.0], [1.0, -1.0]).unwrap();
        assert_eq!(kept.reuses, 2);
    }
}
