//! One call for every planner, in world coordinates: what the explorer's
//! `--planner` option needs.

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use simx_geometry::Vec2;

use crate::{bug2, rrt, DistanceMap, Dstar, Grid, Metric, PlanError, RrtConfig, VoronoiRoadmap};

/// Which planner [`plan_world`] runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Planner {
    /// DXform with a metric.
    DXform(Metric),
    /// D* planned from scratch.
    Dstar,
    /// Bug2, giving up after this many steps.
    Bug2 {
        /// Most steps before [`PlanError::Trapped`].
        max_steps: usize,
    },
    /// The Voronoi roadmap.
    Voronoi,
    /// RRT with its parameters and a seed for ChaCha8.
    Rrt {
        /// Tree parameters.
        config: RrtConfig,
        /// Seed of the generator.
        seed: u64,
    },
}

/// Plan from `start` to `goal` (world points, metres) on `grid`: the world
/// points to drive through, `start`'s cell centre first and `goal`'s last
/// for the grid planners, `start` and `goal` themselves for RRT.
///
/// ```
/// use simx_planners::{plan_world, Grid, Metric, Planner};
/// let grid = Grid::new(40, 40, vec![false; 1600], [-2.0, -2.0], 10.0).unwrap();
/// for planner in [Planner::DXform(Metric::Euclidean), Planner::Dstar, Planner::Voronoi] {
///     let path = plan_world(&grid, [-1.5, -1.5], [1.52, 1.23], planner).unwrap();
///     let end = path.last().unwrap();
///     assert!((end[0] - 1.55).abs() < 1e-9 && (end[1] - 1.25).abs() < 1e-9);
/// }
/// ```
pub fn plan_world(
    grid: &Grid,
    start: Vec2,
    goal: Vec2,
    planner: Planner,
) -> Result<Vec<Vec2>, PlanError> {
    let s = grid.cell_of_checked(start)?;
    let g = grid.cell_of_checked(goal)?;
    let cells = match planner {
        Planner::DXform(metric) => DistanceMap::new(grid, g, metric)?.path_from(s)?,
        Planner::Dstar => {
            let mut d = Dstar::new(grid);
            d.plan(g)?;
            d.path_from(s)?
        }
        Planner::Bug2 { max_steps } => bug2(grid, s, g, max_steps)?,
        Planner::Voronoi => VoronoiRoadmap::new(grid).path(s, g)?,
        Planner::Rrt { config, seed } => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            return rrt(grid, start, goal, &config, &mut rng);
        }
    };
    Ok(grid.to_world(&cells))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_planner_avoids_a_wall() {
        // 6 m × 4 m at 10 cells/m, a wall at x = 0 from y = -2 to 1.2 m.
        let occupied: Vec<bool> = (0..60 * 40).map(|i| i % 60 == 30 && i / 60 < 32).collect();
        let grid = Grid::new(60, 40, occupied, [-3.0, -2.0], 10.0).unwrap();
        let planners = [
            Planner::DXform(Metric::Euclidean),
            Planner::DXform(Metric::Cityblock),
            Planner::Dstar,
            Planner::Bug2 { max_steps: 10_000 },
            Planner::Voronoi,
            Planner::Rrt {
                config: RrtConfig::default(),
                seed: 1,
            },
        ];
        for planner in planners {
            let path = plan_world(&grid, [-2.0, -1.5], [2.0, -1.5], planner).unwrap();
            assert!(
                path.iter().any(|p| p[1] > 1.2),
                "{planner:?} must pass above the wall"
            );
            for p in &path {
                let c = grid.cell_of(*p).unwrap();
                assert!(!grid.occupied()[grid.index(c)], "{planner:?} at {p:?}");
            }
        }
        assert!(matches!(
            plan_world(&grid, [-9.0, 0.0], [2.0, -1.5], Planner::Dstar),
            Err(PlanError::OutsideGrid(_))
        ));
    }
}
