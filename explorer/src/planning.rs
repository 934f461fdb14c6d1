//! Frontiers and the probabilistic roadmap.
//!
//! - [`thesis_candidates`]: the thesis's rule on the flattened list of a
//!   MATLAB `meshgrid` (`[X(:) Y(:)]`, column-major): a free sample whose
//!   previous or next list neighbour is unknown. It looks along y only and
//!   wraps between columns, as the thesis did.
//! - [`grid_frontiers`]: free cells with an unknown 8-neighbour, grouped in
//!   8-connected clusters (frontiers as in Yamauchi, "A frontier-based
//!   approach for autonomous exploration", CIRA 1997).
//! - [`Prm`]: the semantics of MATLAB's `robotics.PRM` and its `findpath`
//!   (Robotics System Toolbox R2018): seeded samples in free cells, edges
//!   within the connection distance whose segment crosses only free cells
//!   (an exact grid traversal, Amanatides and Woo, "A fast voxel traversal
//!   algorithm for ray tracing", Eurographics 1987), unknown treated as
//!   blocked, start and goal linked to the nearest visible node, A* via
//!   `pathfinding`.

use pathfinding::undirected::connected_components::connected_components;
use rand_chacha::rand_core::RngCore;
use rand_chacha::ChaCha8Rng;
use simx_geometry::{dist, Vec2};

use crate::mapping::{Cell, GridSpec, OccupancyGrid};

/// A uniform number in [0, 1) from one RNG word: its top 53 bits over 2⁵³.
///
/// These are the bits `rand`'s `StandardUniform` gives for an `f64`, kept
/// written out with [`randi`] because the exploration digests pin every
/// draw: `rand`'s `random_range` maps words to integers differently.
pub fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// MATLAB `randi([1 n])` as a 0-based index.
pub fn randi(rng: &mut ChaCha8Rng, n: usize) -> usize {
    ((unit(rng) * n as f64) as usize).min(n - 1)
}

/// The thesis's sample points: `meshgrid(x0:step:x1, y0:step:y1)` flattened
/// column-major (y varies fastest), over the map limits.
pub fn thesis_mesh(spec: &GridSpec, step: f64) -> Vec<Vec2> {
    let w = spec.cols as f64 / spec.resolution;
    let h = spec.rows as f64 / spec.resolution;
    let nx = (w / step + 1e-9).floor() as usize + 1;
    let ny = (h / step + 1e-9).floor() as usize + 1;
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..nx {
        for i in 0..ny {
            out.push([
                spec.origin[0] + j as f64 * step,
                spec.origin[1] + i as f64 * step,
            ]);
        }
    }
    out
}

/// The thesis's candidates: in list order, every sample that is free in
/// `map` and whose list predecessor or successor is unknown.
pub fn thesis_candidates(map: &OccupancyGrid, mesh: &[Vec2]) -> Vec<Vec2> {
    let occ: Vec<i8> = mesh
        .iter()
        .map(|p| map.check(*p).map_or(1, Cell::ternary))
        .collect();
    let mut out = Vec::new();
    // MATLAB: for i = 2:length(iOccval); the successor of the last sample does not exist.
    for i in 1..occ.len() {
        let next_unknown = occ.get(i + 1).is_some_and(|v| *v < 0);
        if occ[i] == 0 && (next_unknown || occ[i - 1] < 0) {
            out.push(mesh[i]);
        }
    }
    out
}

/// Free cells with at least one unknown 8-neighbour, in 8-connected clusters
/// of at least `min_cluster` cells, each cluster sorted by cell index, the
/// clusters by their first cell.
pub fn grid_frontiers(map: &OccupancyGrid, min_cluster: usize) -> Vec<Vec<(usize, usize)>> {
    let size = map.spec.size();
    let is_frontier: Vec<bool> = (0..size.len())
        .map(|i| {
            let (c, r) = size.cell(i);
            map.get(c, r) == Cell::Free
                && size
                    .neighbours8((c, r))
                    .any(|(x, y)| map.get(x, y) == Cell::Unknown)
        })
        .collect();
    let frontier: Vec<(usize, usize)> = (0..size.len())
        .filter(|&i| is_frontier[i])
        .map(|i| size.cell(i))
        .collect();
    let components = connected_components(&frontier, |&cell| {
        size.neighbours8(cell)
            .filter(|&n| is_frontier[size.index(n)])
            .collect::<Vec<_>>()
    });
    let mut clusters: Vec<Vec<(usize, usize)>> = components
        .into_iter()
        .filter(|set| set.len() >= min_cluster)
        .map(|set| {
            let mut cluster: Vec<_> = set.into_iter().collect();
            cluster.sort_by_key(|&(c, r)| (r, c));
            cluster
        })
        .collect();
    clusters.sort_by_key(|cluster| (cluster[0].1, cluster[0].0));
    clusters
}

/// True if every cell the segment `a`–`b` touches is free (exact grid
/// traversal; passing through a corner checks both neighbours).
pub fn segment_free(map: &OccupancyGrid, a: Vec2, b: Vec2) -> bool {
    let spec = map.spec;
    let size = spec.size();
    let (Some((mut c, mut r)), Some((c1, r1))) = (spec.cell_of(a), spec.cell_of(b)) else {
        return false;
    };
    let free = |c: usize, r: usize| map.get(c, r) == Cell::Free;
    if !free(c, r) {
        return false;
    }
    let cell = 1.0 / spec.resolution;
    let d = [b[0] - a[0], b[1] - a[1]];
    let step_c: i64 = if d[0] > 0.0 { 1 } else { -1 };
    let step_r: i64 = if d[1] > 0.0 { 1 } else { -1 };
    // Distance (in segment parameter t) to the next vertical / horizontal cell boundary.
    let boundary = |idx: usize, origin: f64, step: i64| {
        origin + (idx as f64 + if step > 0 { 1.0 } else { 0.0 }) * cell
    };
    let mut t_max_x = if d[0] != 0.0 {
        (boundary(c, spec.origin[0], step_c) - a[0]) / d[0]
    } else {
        f64::INFINITY
    };
    let mut t_max_y = if d[1] != 0.0 {
        (boundary(r, spec.origin[1], step_r) - a[1]) / d[1]
    } else {
        f64::INFINITY
    };
    let t_dx = if d[0] != 0.0 {
        cell / d[0].abs()
    } else {
        f64::INFINITY
    };
    let t_dy = if d[1] != 0.0 {
        cell / d[1].abs()
    } else {
        f64::INFINITY
    };
    let max_steps = spec.cols + spec.rows + 4;
    for _ in 0..max_steps {
        if (c, r) == (c1, r1) {
            return true;
        }
        let (nc, nr) = (c as i64, r as i64);
        if (t_max_x - t_max_y).abs() < 1e-12 {
            // Through a corner: both side cells count.
            let (xc, yr) = (nc + step_c, nr + step_r);
            if !size.contains(xc, nr)
                || !free(xc as usize, r)
                || !size.contains(nc, yr)
                || !free(c, yr as usize)
            {
                return false;
            }
            c = xc as usize;
            r = yr as usize;
            t_max_x += t_dx;
            t_max_y += t_dy;
        } else if t_max_x < t_max_y {
            let xc = nc + step_c;
            if !size.contains(xc, nr) {
                return false;
            }
            c = xc as usize;
            t_max_x += t_dx;
        } else {
            let yr = nr + step_r;
            if !size.contains(nc, yr) {
                return false;
            }
            r = yr as usize;
            t_max_y += t_dy;
        }
        if !free(c, r) {
            return false;
        }
    }
    (c, r) == (c1, r1)
}

/// Why `findpath` could not run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanError {
    /// The start is outside the map, occupied or unknown.
    InvalidStart,
    /// The goal is outside the map, occupied or unknown.
    InvalidGoal,
}

/// A probabilistic roadmap on an (inflated) occupancy grid.
#[derive(Debug, Clone)]
pub struct Prm {
    /// Node positions, metres.
    pub nodes: Vec<Vec2>,
    /// Undirected edges as node index pairs.
    pub edges: Vec<(usize, usize)>,
    adjacency: Vec<Vec<(usize, u64)>>,
}

/// Edge costs for A*: Euclidean length in micrometres.
fn cost(a: Vec2, b: Vec2) -> u64 {
    (dist(a, b) * 1e6).round() as u64
}

impl Prm {
    /// Sample up to `num_nodes` nodes uniformly over the map limits, keeping
    /// those in free cells (at most 50 tries per node), and connect pairs
    /// closer than `connection_distance` metres whose segment is free.
    pub fn build(
        map: &OccupancyGrid,
        num_nodes: usize,
        connection_distance: f64,
        rng: &mut ChaCha8Rng,
    ) -> Prm {
        let spec = map.spec;
        let w = spec.cols as f64 / spec.resolution;
        let h = spec.rows as f64 / spec.resolution;
        let mut nodes = Vec::with_capacity(num_nodes);
        let mut tries = 0;
        while nodes.len() < num_nodes && tries < num_nodes * 50 {
            tries += 1;
            let p = [
                spec.origin[0] + unit(rng) * w,
                spec.origin[1] + unit(rng) * h,
            ];
            if map.check(p) == Some(Cell::Free) {
                nodes.push(p);
            }
        }
        let mut edges = Vec::new();
        let mut adjacency = vec![Vec::new(); nodes.len()];
        for i in 0..nodes.len() {
            for j in i + 1..nodes.len() {
                let d = dist(nodes[i], nodes[j]);
                if d <= connection_distance && segment_free(map, nodes[i], nodes[j]) {
                    edges.push((i, j));
                    let c = cost(nodes[i], nodes[j]);
                    adjacency[i].push((j, c));
                    adjacency[j].push((i, c));
                }
            }
        }
        Prm {
            nodes,
            edges,
            adjacency,
        }
    }

    /// A roadmap with no nodes (what the pictures show for the other planners).
    pub fn empty() -> Prm {
        Prm {
            nodes: Vec::new(),
            edges: Vec::new(),
            adjacency: Vec::new(),
        }
    }

    /// `findpath(prm, start, goal)`: `[start, nodes…, goal]`, `Ok(None)` when
    /// the roadmap does not connect them, an error for an invalid endpoint.
    pub fn find_path(
        &self,
        map: &OccupancyGrid,
        start: Vec2,
        goal: Vec2,
    ) -> Result<Option<Vec<Vec2>>, PlanError> {
        if map.check(start) != Some(Cell::Free) {
            return Err(PlanError::InvalidStart);
        }
        if map.check(goal) != Some(Cell::Free) {
            return Err(PlanError::InvalidGoal);
        }
        if start == goal {
            return Ok(Some(vec![start]));
        }
        let nearest_visible = |p: Vec2| {
            let mut order: Vec<usize> = (0..self.nodes.len()).collect();
            order.sort_by(|a, b| {
                dist(self.nodes[*a], p)
                    .total_cmp(&dist(self.nodes[*b], p))
                    .then(a.cmp(b))
            });
            order
                .into_iter()
                .find(|i| segment_free(map, self.nodes[*i], p))
        };
        let Some(goal_node) = nearest_visible(goal) else {
            return Ok(None);
        };
        let Some(start_node) = nearest_visible(start) else {
            return Ok(None);
        };
        let target = self.nodes[goal_node];
        let found = pathfinding::directed::astar::astar(
            &start_node,
            |n| self.adjacency[*n].iter().copied(),
            |n| cost(self.nodes[*n], target),
            |n| *n == goal_node,
        );
        let Some((path, _)) = found else {
            return Ok(None);
        };
        let mut out = vec![start];
        for n in path {
            let p = self.nodes[n];
            if dist(p, *out.last().unwrap()) > f64::EPSILON {
                out.push(p);
            }
        }
        if dist(goal, *out.last().unwrap()) > f64::EPSILON {
            out.push(goal);
        }
        Ok(Some(out))
    }
}

#[cfg(test)]
mod tests {
    use rand_chacha::rand_core::SeedableRng;

    use super::*;

    /// A 4 m × 4 m map, free, with a wall at x in [1.9, 2.1] from y = 0 to 3 (gap above).
    fn walled() -> OccupancyGrid {
        let spec = GridSpec::new([0.0, 0.0], 4.0, 4.0, 10.0);
        let mut g = OccupancyGrid::new(spec);
        for r in 0..spec.rows {
            for c in 0..spec.cols {
                let wall = (19..21).contains(&c) && r < 30;
                g.set_cell(c, r, if wall { Cell::Occupied } else { Cell::Free });
            }
        }
        g
    }

    #[test]
    fn thesis_candidates_look_along_y_and_wrap() {
        let spec = GridSpec::new([0.0, 0.0], 1.0, 1.0, 10.0);
        let mut g = OccupancyGrid::new(spec);
        // Left half free, right half unknown: the boundary runs along y, so
        // the list rule sees it only through the column wrap.
        for r in 0..10 {
            for c in 0..5 {
                g.set_cell(c, r, Cell::Free);
            }
        }
        let mesh = thesis_mesh(&spec, 0.1);
        assert_eq!(mesh.len(), 121);
        assert_eq!(mesh[1], [0.0, 0.1], "y varies fastest");
        let cands = thesis_candidates(&g, &mesh);
        assert!(!cands.is_empty());
        // Every candidate sits at the top or bottom of a column (a wrap), none at mid-height.
        for c in &cands {
            assert!(c[1] < 0.05 || c[1] > 0.95, "{c:?}");
        }
        // The grid rule finds the vertical boundary directly.
        let fr = grid_frontiers(&g, 1);
        assert_eq!(fr.len(), 1);
        assert!(fr[0].iter().all(|(c, _)| *c == 4));
        assert_eq!(fr[0].len(), 10);
    }

    #[test]
    fn segments_through_walls_and_corners_are_blocked() {
        let g = walled();
        assert!(segment_free(&g, [0.5, 0.5], [1.5, 2.5]));
        assert!(!segment_free(&g, [0.5, 0.5], [3.5, 0.5]));
        assert!(segment_free(&g, [0.5, 3.5], [3.5, 3.5]));
        // Diagonal passing exactly through the wall's top-left corner at (1.9, 3.0).
        assert!(!segment_free(&g, [1.4, 2.5], [2.4, 3.5]));
    }

    #[test]
    fn prm_finds_a_path_around_the_wall_and_is_seeded() {
        let g = walled();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let prm = Prm::build(&g, 200, 1.5, &mut rng);
        assert_eq!(prm.nodes.len(), 200);
        let path = prm
            .find_path(&g, [0.5, 0.5], [3.5, 0.5])
            .unwrap()
            .expect("a path");
        assert_eq!(path[0], [0.5, 0.5]);
        assert_eq!(*path.last().unwrap(), [3.5, 0.5]);
        for w in path.windows(2) {
            assert!(segment_free(&g, w[0], w[1]), "{w:?}");
        }
        // It has to go over the wall's end at y = 3.
        assert!(path.iter().any(|p| p[1] > 3.0));
        let mut rng2 = ChaCha8Rng::seed_from_u64(3);
        let again = Prm::build(&g, 200, 1.5, &mut rng2);
        assert_eq!(prm.nodes, again.nodes);
        assert_eq!(
            prm.find_path(&g, [2.0, 1.0], [0.5, 0.5]),
            Err(PlanError::InvalidStart)
        );
        assert_eq!(
            prm.find_path(&g, [0.5, 0.5], [2.0, 1.0]),
            Err(PlanError::InvalidGoal)
        );
    }

    #[test]
    fn disconnected_roadmap_gives_no_path() {
        let spec = GridSpec::new([0.0, 0.0], 4.0, 4.0, 10.0);
        let mut g = OccupancyGrid::new(spec);
        for r in 0..spec.rows {
            for c in 0..spec.cols {
                g.set_cell(
                    c,
                    r,
                    if (19..21).contains(&c) {
                        Cell::Occupied
                    } else {
                        Cell::Free
                    },
                );
            }
        }
        let prm = Prm::build(&g, 100, 1.5, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(prm.find_path(&g, [0.5, 0.5], [3.5, 0.5]), Ok(None));
    }
}
