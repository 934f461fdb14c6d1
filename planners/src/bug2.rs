//! Bug2 as the toolbox has it (`Bug2` in roboticstoolbox-python 1.5.0,
//! `Bug2.m` in the MATLAB toolbox): a reactive planner that needs no plan,
//! only to know whether the next cell is occupied, so it can be driven by a
//! live laser (give it the grid the scans have built so far).
//!
//! - The M-line is the line through the start and goal cells, scaled so that
//!   `|L · [x y 1]|` is the distance to it in cells.
//! - Step 1: move one cell along x (or y, whichever is farther from the goal)
//!   and take the other coordinate from the M-line, rounded half to even (as
//!   Python's `round`). If that cell is occupied (off-grid counts as
//!   occupied), the robot's cell is a hit point: the boundary of the free
//!   region around it is traced (`edgelist`) and followed.
//! - Step 2: advance one boundary cell per step; leave when the robot is
//!   within √2/2 of the M-line, strictly closer to the goal than the last hit
//!   point, and the next M-line cell is free. The leaving step still moves
//!   to the next boundary cell (the toolbox's quirk).
//! - Trapped: a hit at an earlier hit point, or the boundary runs out.

use crate::grid::{Cell, Grid};
use crate::PlanError;

/// The toolbox's M-line tolerance, `√2/2 + 10⁻⁹` cells.
const M_LINE_TOLERANCE: f64 = std::f64::consts::FRAC_1_SQRT_2 + 1e-9;

/// `edgelist`'s neighbour directions `(dx, dy)`, clockwise from −x.
const DIRS: [(i64, i64); 8] = [
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
];

type Point = (i64, i64);

/// Run Bug2 from `start` to `goal` on `grid`: the cell route, start and
/// goal included. Gives up with [`PlanError::Trapped`] after `max_steps`
/// steps, or as the toolbox does.
///
/// ```
/// use simx_planners::{bug2, Grid};
/// // 9 × 5 cells, a wall across the middle column except at the top.
/// let occupied: Vec<bool> = (0..45).map(|i| i % 9 == 4 && i / 9 < 4).collect();
/// let grid = Grid::from_cells(9, 5, occupied).unwrap();
/// let route = bug2(&grid, (0, 1), (8, 1), 10_000).unwrap();
/// assert_eq!(route.first(), Some(&(0, 1)));
/// assert_eq!(route.last(), Some(&(8, 1)));
/// assert!(route.contains(&(4, 4))); // over the wall
/// ```
pub fn bug2(
    grid: &Grid,
    start: Cell,
    goal: Cell,
    max_steps: usize,
) -> Result<Vec<Cell>, PlanError> {
    grid.free_cell(start, "start")?;
    grid.free_cell(goal, "goal")?;
    if start == goal {
        return Ok(vec![start]);
    }
    let mut bug = Bug {
        grid,
        goal: (goal.0 as i64, goal.1 as i64),
        line: m_line(start, goal),
        hits: Vec::new(),
        following: None,
    };
    let mut here = (start.0 as i64, start.1 as i64);
    let mut route = vec![start];
    while let Some(next) = bug.next(here)? {
        if route.len() > max_steps {
            return Err(PlanError::Trapped);
        }
        here = next;
        route.push((here.0 as usize, here.1 as usize));
    }
    Ok(route)
}

/// `hom_line(start, goal)`: the cross product of the homogeneous points,
/// divided by the norm of its first two terms.
fn m_line(a: Cell, b: Cell) -> [f64; 3] {
    let (x1, y1, x2, y2) = (a.0 as f64, a.1 as f64, b.0 as f64, b.1 as f64);
    let l = [y1 - y2, x2 - x1, x1 * y2 - y1 * x2];
    let n = (l[0] * l[0] + l[1] * l[1]).sqrt();
    [l[0] / n, l[1] / n, l[2] / n]
}

struct Bug<'a> {
    grid: &'a Grid,
    goal: Point,
    line: [f64; 3],
    hits: Vec<Point>,
    /// The boundary being followed and the index of its next cell.
    following: Option<(Vec<Point>, usize)>,
}

impl Bug<'_> {
    fn occupied(&self, p: Point) -> bool {
        self.grid.is_occupied(p.0, p.1)
    }

    /// The toolbox's `_m_line_move`.
    fn m_line_move(&self, p: Point) -> Point {
        let [a, b, c] = self.line;
        let (dx_goal, dy_goal) = (self.goal.0 - p.0, self.goal.1 - p.1);
        if dx_goal.abs() > dy_goal.abs() {
            let dx = if dx_goal >= 0 { 1 } else { -1 };
            let y = -(((p.0 + dx) as f64) * a + c) / b;
            (dx, (y - p.1 as f64).round_ties_even() as i64)
        } else {
            let dy = if dy_goal >= 0 { 1 } else { -1 };
            let x = -(((p.1 + dy) as f64) * b + c) / a;
            ((x - p.0 as f64).round_ties_even() as i64, dy)
        }
    }

    fn distance2_to_goal(&self, p: Point) -> i64 {
        let (dx, dy) = (p.0 - self.goal.0, p.1 - self.goal.1);
        dx * dx + dy * dy
    }

    /// The toolbox's `next`: `None` at the goal.
    fn next(&mut self, p: Point) -> Result<Option<Point>, PlanError> {
        if p == self.goal {
            return Ok(None);
        }
        if self.following.is_none() {
            let (dx, dy) = self.m_line_move(p);
            let n = (p.0 + dx, p.1 + dy);
            if !self.occupied(n) {
                return Ok(Some(n));
            }
            if self.hits.contains(&p) {
                return Err(PlanError::Trapped);
            }
            self.hits.push(p);
            self.following = Some((edgelist(self.grid, p), 1));
        }
        self.follow(p).map(Some)
    }

    /// Step 2: the next boundary cell, leaving the boundary when allowed.
    fn follow(&mut self, p: Point) -> Result<Point, PlanError> {
        let Some((edge, k)) = &self.following else {
            return Err(PlanError::Trapped);
        };
        let k = *k;
        let n = *edge.get(k).ok_or(PlanError::Trapped)?;
        let [a, b, c] = self.line;
        let on_line = (p.0 as f64 * a + p.1 as f64 * b + c).abs() <= M_LINE_TOLERANCE;
        if on_line {
            let (dx, dy) = self.m_line_move(p);
            let hit = *self.hits.last().ok_or(PlanError::Trapped)?;
            if self.distance2_to_goal(p) < self.distance2_to_goal(hit)
                && !self.occupied((p.0 + dx, p.1 + dy))
            {
                self.following = None;
                return Ok(n);
            }
        }
        if let Some((_, k)) = &mut self.following {
            *k += 1;
        }
        Ok(n)
    }
}

/// The toolbox's `edgelist` on the free-space mask: the boundary of the
/// free region containing `start`, traced clockwise from `start` (listed
/// first) until the walk returns to its second cell.
fn edgelist(grid: &Grid, start: Point) -> Vec<Point> {
    let free = |p: Point| !grid.is_occupied(p.0, p.1);
    let Some(mut q) = DIRS
        .iter()
        .map(|d| (start.0 + d.0, start.1 + d.1))
        .find(|p| !free(*p))
    else {
        return vec![start]; // no boundary: the toolbox raises here
    };
    let mut pos = start;
    let mut edge = vec![start];
    let mut first: Option<Point> = None;
    // Each cell of the boundary is entered at most from 8 sides.
    for _ in 0..8 * grid.len() + 8 {
        let dq = (q.0 - pos.0, q.1 - pos.1);
        let kq = DIRS.iter().position(|d| *d == dq).unwrap_or(7);
        for j in 0..8 {
            let d = DIRS[(j + kq) % 8];
            let nk = (pos.0 + d.0, pos.1 + d.1);
            if free(nk) {
                pos = nk;
                break;
            }
            q = nk;
        }
        match first {
            None => first = Some(pos),
            Some(f) if f == pos => break,
            Some(_) => {}
        }
        edge.push(pos);
    }
    edge
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::grid::test_grids::grid_from;

    #[test]
    fn straight_line_when_free() {
        let g = grid_from(&["......", "......", "......"]);
        let r = bug2(&g, (0, 0), (5, 2), 100).unwrap();
        assert_eq!(r.len(), 6);
        assert_eq!(r[5], (5, 2));
        assert_eq!(bug2(&g, (1, 1), (1, 1), 100).unwrap(), vec![(1, 1)]);
    }

    #[test]
    fn an_enclosed_goal_traps_the_robot() {
        let g = grid_from(&[".....", "..###", "..#.#", "..###"]);
        assert_eq!(bug2(&g, (0, 1), (3, 1), 1000), Err(PlanError::Trapped));
        assert!(bug2(&g, (2, 1), (0, 0), 1000).is_err());
    }

    #[test]
    fn boundary_of_a_single_obstacle_is_closed() {
        let g = grid_from(&["...", ".#.", "..."]);
        let e = edgelist(&g, (1, 0));
        // The toolbox's edgelist gives the same 8-connected loop.
        assert_eq!(e, vec![(1, 0), (2, 1), (1, 2), (0, 1), (1, 0)]);
        assert!(e
            .iter()
            .all(|p| g.contains(p.0, p.1) && !g.is_occupied(p.0, p.1)));
    }
}
