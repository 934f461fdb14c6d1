//! RRT for a holonomic robot (the youBot drives in any direction): a tree
//! grown in the plane, in world coordinates, from the start towards
//! uniform samples of the grid's extent, each edge a straight segment that
//! crosses only free cells.
//!
//! Corke's MATLAB `RRT` grows a bicycle model's tree and checks no
//! collisions; the Python port's `RRTPlanner` is a Dubins-curve RRT on
//! polygons. Neither fits a holonomic base on a grid, so this is the
//! classical RRT (LaValle 1998) with goal bias: sample (the goal with
//! probability `goal_bias`), take the nearest vertex, step at most `step`
//! metres towards the sample, keep the new vertex if the segment is free,
//! and stop once the goal is within `step` of a vertex and visible from it.
//! The path is then shortened greedily (each vertex joined to the farthest
//! later one it sees). Randomness comes only from the generator passed in.
//!
//! A goal in another part of the free space than the start is reported at
//! once (a breadth-first search over 8-connected free cells, which every
//! segment the tree can grow stays within), and the samples are bounded
//! too, so no query grows the tree for ever.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use simx_geometry::cells::GridSize;
use simx_geometry::Vec2;

use pathfinding::directed::bfs::bfs;

use crate::grid::{Cell, Grid};
use crate::PlanError;

/// RRT parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtConfig {
    /// Most vertices the tree may hold before giving up.
    pub max_nodes: usize,
    /// Most samples drawn before giving up (a sample whose step is blocked
    /// adds no vertex).
    pub max_samples: usize,
    /// Longest edge, metres.
    pub step: f64,
    /// Probability of sampling the goal instead of a uniform point.
    pub goal_bias: f64,
    /// Shorten the path by joining vertices that see each other.
    pub shortcut: bool,
}

impl Default for RrtConfig {
    /// 5 000 vertices, 100 000 samples, 0.3 m steps, 5 % goal bias, shortcut on.
    fn default() -> Self {
        RrtConfig {
            max_nodes: 5000,
            max_samples: 100_000,
            step: 0.3,
            goal_bias: 0.05,
            shortcut: true,
        }
    }
}

/// True if the segment `a`–`b` crosses only free cells of `grid`, sampled
/// every quarter cell and at both ends.
pub fn segment_free(grid: &Grid, a: Vec2, b: Vec2) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    let n = (len * grid.resolution() * 4.0).ceil() as usize + 1;
    (0..=n).all(|k| {
        let t = k as f64 / n as f64;
        match grid.cell_of([a[0] + t * dx, a[1] + t * dy]) {
            Some(c) => !grid.occupied()[grid.index(c)],
            None => false,
        }
    })
}

fn dist2(a: Vec2, b: Vec2) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

/// Plan from `start` to `goal` (world points, metres): the path's vertices,
/// `start` first and `goal` last.
///
/// ```
/// use rand_chacha::rand_core::SeedableRng;
/// use simx_planners::{rrt, Grid, RrtConfig};
/// // 4 m × 3 m at 10 cells/m with a wall at x = 2 m, open above y = 2.5 m.
/// let occupied: Vec<bool> = (0..40 * 30).map(|i| i % 40 == 20 && i / 40 < 25).collect();
/// let grid = Grid::new(40, 30, occupied, [0.0, 0.0], 10.0).unwrap();
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
/// let path = rrt(&grid, [0.5, 0.5], [3.5, 0.5], &RrtConfig::default(), &mut rng).unwrap();
/// assert_eq!((path[0], *path.last().unwrap()), ([0.5, 0.5], [3.5, 0.5]));
/// assert!(path.windows(2).all(|w| simx_planners::rrt::segment_free(&grid, w[0], w[1])));
/// ```
pub fn rrt(
    grid: &Grid,
    start: Vec2,
    goal: Vec2,
    config: &RrtConfig,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Vec2>, PlanError> {
    let step_ok = config.step.is_finite() && config.step > 0.0;
    if !(step_ok && (0.0..=1.0).contains(&config.goal_bias)) {
        return Err(PlanError::BadParameter(
            "step must be positive and goal_bias in [0, 1]",
        ));
    }
    let from = grid.cell_of_checked(start)?;
    grid.free_cell(from, "start")?;
    let to = grid.cell_of_checked(goal)?;
    grid.free_cell(to, "goal")?;
    if !connected(grid, from, to) {
        return Err(PlanError::NoPath);
    }
    let o = grid.origin();
    let size = [
        grid.cols() as f64 / grid.resolution(),
        grid.rows() as f64 / grid.resolution(),
    ];
    let mut nodes = vec![start];
    let mut parent = vec![usize::MAX];
    let step2 = config.step * config.step;
    for _ in 0..config.max_samples {
        if nodes.len() >= config.max_nodes {
            break;
        }
        let last = nodes.len() - 1;
        if dist2(nodes[last], goal) <= step2 && segment_free(grid, nodes[last], goal) {
            nodes.push(goal);
            parent.push(last);
            let path = trace(&nodes, &parent);
            return Ok(if config.shortcut {
                shortcut(grid, &path)
            } else {
                path
            });
        }
        let sample = if rng.random::<f64>() < config.goal_bias {
            goal
        } else {
            [
                o[0] + rng.random::<f64>() * size[0],
                o[1] + rng.random::<f64>() * size[1],
            ]
        };
        let near = nearest(&nodes, sample);
        let new = steer(nodes[near], sample, config.step);
        if segment_free(grid, nodes[near], new) {
            nodes.push(new);
            parent.push(near);
        }
    }
    Err(PlanError::NoPath)
}

/// Whether `to` can be reached from `from` through 8-connected free cells.
fn connected(grid: &Grid, from: Cell, to: Cell) -> bool {
    let size = GridSize::new(grid.cols(), grid.rows());
    let free = |c: &Cell| !grid.occupied()[size.index(*c)];
    bfs(&from, |&c| size.neighbours8(c).filter(free), |&c| c == to).is_some()
}

/// The first vertex nearest to `p`.
fn nearest(nodes: &[Vec2], p: Vec2) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (i, n) in nodes.iter().enumerate() {
        let d = dist2(*n, p);
        if d < best.0 {
            best = (d, i);
        }
    }
    best.1
}

/// At most `step` from `from` towards `to`.
fn steer(from: Vec2, to: Vec2, step: f64) -> Vec2 {
    let d = dist2(from, to).sqrt();
    if d <= step {
        return to;
    }
    let t = step / d;
    [
        from[0] + t * (to[0] - from[0]),
        from[1] + t * (to[1] - from[1]),
    ]
}

fn trace(nodes: &[Vec2], parent: &[usize]) -> Vec<Vec2> {
    let mut i = nodes.len() - 1;
    let mut path = vec![nodes[i]];
    while parent[i] != usize::MAX {
        i = parent[i];
        path.push(nodes[i]);
    }
    path.reverse();
    path
}

/// Join each vertex to the farthest later vertex it sees.
fn shortcut(grid: &Grid, path: &[Vec2]) -> Vec<Vec2> {
    let mut out = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let j = (i + 1..path.len())
            .rev()
            .find(|&j| segment_free(grid, path[i], path[j]))
            .unwrap_or(i + 1);
        out.push(path[j]);
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;

    fn walled() -> Grid {
        let occupied: Vec<bool> = (0..60 * 40).map(|i| i % 60 == 30 && i / 60 < 32).collect();
        Grid::new(60, 40, occupied, [-3.0, -2.0], 10.0).unwrap()
    }

    #[test]
    fn same_seed_same_path() {
        let g = walled();
        let run = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rrt(
                &g,
                [-2.5, -1.5],
                [2.5, -1.5],
                &RrtConfig::default(),
                &mut rng,
            )
            .unwrap()
        };
        assert_eq!(run(3), run(3));
        let p = run(4);
        assert!(p.windows(2).all(|w| segment_free(&g, w[0], w[1])));
        assert!(p.iter().any(|q| q[1] > 1.2), "it must pass above the wall");
    }

    #[test]
    fn blocked_goal_and_bad_parameters_are_errors() {
        let g = walled();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert!(matches!(
            rrt(
                &g,
                [-2.5, -1.5],
                [0.05, -1.5],
                &RrtConfig::default(),
                &mut rng
            ),
            Err(PlanError::Occupied(..))
        ));
        let bad = RrtConfig {
            step: 0.0,
            ..RrtConfig::default()
        };
        assert!(rrt(&g, [-2.5, -1.5], [2.5, -1.5], &bad, &mut rng).is_err());
        let few = RrtConfig {
            max_nodes: 3,
            ..RrtConfig::default()
        };
        assert_eq!(
            rrt(&g, [-2.5, -1.5], [2.5, -1.5], &few, &mut rng),
            Err(PlanError::NoPath)
        );
    }

    #[test]
    fn a_goal_walled_off_or_out_of_sample_budget_is_no_path() {
        // The wall closed all the way up: the goal is in the other half.
        let occupied: Vec<bool> = (0..60 * 40).map(|i| i % 60 == 30).collect();
        let closed = Grid::new(60, 40, occupied, [-3.0, -2.0], 10.0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let big = RrtConfig {
            max_nodes: usize::MAX,
            max_samples: usize::MAX,
            ..RrtConfig::default()
        };
        assert_eq!(
            rrt(&closed, [-2.5, -1.5], [2.5, -1.5], &big, &mut rng),
            Err(PlanError::NoPath)
        );
        // Reachable, but a handful of samples cannot get round the wall.
        let scarce = RrtConfig {
            max_samples: 20,
            ..RrtConfig::default()
        };
        assert_eq!(
            rrt(&walled(), [-2.5, -1.5], [2.5, -1.5], &scarce, &mut rng),
            Err(PlanError::NoPath)
        );
        // A wall of cells that touch only at their corners (the anti-diagonal):
        // a sampled segment may slip between two of them, so the search must
        // not call the far side cut off.
        let corner: Vec<bool> = (0..100).map(|i| i % 10 + i / 10 == 9).collect();
        let g = Grid::from_cells(10, 10, corner).unwrap();
        assert!(connected(&g, (0, 0), (9, 9)));
    }
}
