//! D* (Stentz 1994) as the toolbox has it (`DstarPlanner` in
//! roboticstoolbox-python 1.5.0, `Dstar.m` in the MATLAB toolbox): a cost
//! map (free cells 1, obstacles ∞), arc costs `‖X − Y‖ · (cost X + cost Y)/2`
//! between 8-neighbours, `PROCESS_STATE` with the Python port's tolerance of
//! 10⁻⁶, and `modify_cost`, which re-inserts a changed closed cell with its
//! parent's cost plus the new arc (the Python port's fix of `Dstar.m`).
//!
//! The open list ([`open_list`]) is ordered by `(k, cell index)` with stale
//! entries skipped, where the toolbox scans a list (MATLAB) or keeps a heap
//! whose ties fall in no defined order (Python): costs are the toolbox's,
//! and among equally cheap paths the one chosen may differ.

mod open_list;

use open_list::OpenList;

use crate::dxform::ROOT2;
use crate::grid::{Cell, Grid, MAX_CELLS};
use crate::PlanError;

/// The toolbox's comparison tolerance.
const TOL: f64 = 1e-6;
/// No parent (the goal, or a cell never reached).
const NONE: usize = usize::MAX;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tag {
    New,
    Open,
    Closed,
}

/// `math.isclose(a, b, rel_tol=0, abs_tol=TOL)`: equal infinities are close.
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= TOL
}

/// A D* planner on one grid.
///
/// ```
/// use simx_planners::{Dstar, Grid};
/// let grid = Grid::from_cells(10, 10, vec![false; 100]).unwrap();
/// let mut dstar = Dstar::new(&grid);
/// dstar.plan((9, 9)).unwrap();
/// let diagonal = 9.0 * std::f64::consts::SQRT_2;
/// assert!((dstar.cost_to_goal((0, 0)) - diagonal).abs() < 1e-9);
/// // A wall appears across the diagonal: replan incrementally.
/// let wall: Vec<_> = (0..9).map(|i| ((i, 8 - i), f64::INFINITY)).collect();
/// dstar.modify_costs(&wall).unwrap();
/// dstar.replan();
/// let path = dstar.path_from((0, 0)).unwrap();
/// assert_eq!(path.last(), Some(&(9, 9)));
/// assert!(dstar.cost_to_goal((0, 0)) > diagonal + 0.5);
/// ```
#[derive(Debug, Clone)]
pub struct Dstar {
    cols: usize,
    rows: usize,
    cost: Vec<f64>,
    h: Vec<f64>,
    k: Vec<f64>,
    tag: Vec<Tag>,
    parent: Vec<usize>,
    version: Vec<u32>,
    open: OpenList,
    goal: Option<usize>,
    expanded: usize,
}

impl Dstar {
    /// A planner whose cost map is 1 on free cells and ∞ on occupied ones
    /// (the toolbox's default cost map), in cells.
    pub fn new(grid: &Grid) -> Dstar {
        let cost = grid
            .occupied()
            .iter()
            .map(|o| if *o { f64::INFINITY } else { 1.0 })
            .collect();
        Dstar::with_costs(grid.cols(), grid.rows(), cost)
    }

    /// A planner on a cost map (row-major, row 0 at the bottom): every cost
    /// must be positive (∞ for an obstacle).
    pub fn from_costs(cols: usize, rows: usize, cost: Vec<f64>) -> Result<Dstar, PlanError> {
        if cols == 0
            || rows == 0
            || cols.checked_mul(rows) != Some(cost.len())
            || cost.len() > MAX_CELLS
        {
            return Err(PlanError::BadGrid(
                "cost map size does not match cols × rows",
            ));
        }
        if cost.iter().any(|c| c.is_nan() || *c <= 0.0) {
            return Err(PlanError::BadParameter(
                "costs must be positive (∞ for obstacles)",
            ));
        }
        Ok(Dstar::with_costs(cols, rows, cost))
    }

    fn with_costs(cols: usize, rows: usize, cost: Vec<f64>) -> Dstar {
        let n = cost.len();
        Dstar {
            cols,
            rows,
            cost,
            h: vec![0.0; n],
            k: vec![0.0; n],
            tag: vec![Tag::New; n],
            parent: vec![NONE; n],
            version: vec![0; n],
            open: OpenList::new(n),
            goal: None,
            expanded: 0,
        }
    }

    /// Plan from scratch to `goal` (`plan(goal)`): every state is reset,
    /// the goal inserted with h = 0 and states processed until the open
    /// list is empty. Returns the number of states expanded.
    pub fn plan(&mut self, goal: Cell) -> Result<usize, PlanError> {
        let g = self.checked_index(goal)?;
        if self.cost[g].is_infinite() {
            return Err(PlanError::Occupied("goal", goal.0, goal.1));
        }
        self.h.fill(0.0);
        self.k.fill(0.0);
        self.tag.fill(Tag::New);
        self.parent.fill(NONE);
        self.open.clear();
        self.goal = Some(g);
        self.insert(g, 0.0);
        Ok(self.replan())
    }

    /// Incremental replan after cost changes, as `Dstar.m`'s `plan()`:
    /// process states until the open list is empty. Returns the number of
    /// states expanded.
    pub fn replan(&mut self) -> usize {
        self.expanded = 0;
        while self.process_state().is_some() {}
        self.expanded
    }

    /// Incremental replan for one start, as the Python port's `query` does
    /// after a sensor reports changes: process states only while the
    /// smallest key is below the start's cost (Stentz's stopping rule).
    /// Returns the number of states expanded.
    pub fn replan_for(&mut self, start: Cell) -> Result<usize, PlanError> {
        let s = self.checked_index(start)?;
        self.expanded = 0;
        let mut k_min = self.min_key();
        while let Some(k) = k_min {
            if k >= self.h[s] {
                break;
            }
            k_min = self.process_state();
        }
        Ok(self.expanded)
    }

    /// `modify_cost` for each `(cell, new cost)`: set the cost and, if the
    /// cell is closed, re-insert it with its parent's cost plus the new arc.
    /// Call [`Dstar::replan`] (or [`Dstar::replan_for`]) afterwards.
    pub fn modify_costs(&mut self, changes: &[(Cell, f64)]) -> Result<(), PlanError> {
        for &(cell, c) in changes {
            let x = self.checked_index(cell)?;
            if c.is_nan() || c <= 0.0 {
                return Err(PlanError::BadParameter(
                    "costs must be positive (∞ for obstacles)",
                ));
            }
            self.cost[x] = c;
            if self.tag[x] == Tag::Closed {
                let p = self.parent[x];
                let h = if p == NONE {
                    self.h[x]
                } else {
                    self.h[p] + self.arc(x, p)
                };
                self.insert(x, h);
            }
        }
        Ok(())
    }

    /// Bring the cost map in line with `grid` through [`Dstar::modify_costs`]:
    /// cells that became occupied cost ∞, cells that became free cost 1.
    /// Returns how many cells changed.
    pub fn update_from_grid(&mut self, grid: &Grid) -> Result<usize, PlanError> {
        if grid.cols() != self.cols || grid.rows() != self.rows {
            return Err(PlanError::BadGrid("grid size differs from the planner's"));
        }
        let changes: Vec<(Cell, f64)> = grid
            .occupied()
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                let c = if *o { f64::INFINITY } else { 1.0 };
                (self.cost[i].is_infinite() != *o).then(|| (grid.cell(i), c))
            })
            .collect();
        self.modify_costs(&changes)?;
        Ok(changes.len())
    }

    /// Bring the cost map in line with `cost` (row-major, as
    /// [`Dstar::from_costs`] takes it) through [`Dstar::modify_costs`],
    /// changing only the cells whose cost differs. Returns how many changed.
    pub fn update_costs(&mut self, cost: &[f64]) -> Result<usize, PlanError> {
        if cost.len() != self.cost.len() {
            return Err(PlanError::BadGrid(
                "cost map size does not match cols × rows",
            ));
        }
        let cols = self.cols;
        let changes: Vec<(Cell, f64)> = cost
            .iter()
            .zip(&self.cost)
            .enumerate()
            .filter(|(_, (new, old))| new != old)
            .map(|(i, (new, _))| ((i % cols, i / cols), *new))
            .collect();
        self.modify_costs(&changes)?;
        Ok(changes.len())
    }

    /// The goal of the last [`Dstar::plan`], if any.
    pub fn goal(&self) -> Option<Cell> {
        self.goal.map(|g| (g % self.cols, g / self.cols))
    }

    /// The cost map's size, (cols, rows).
    pub fn size(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    /// Cost from a cell to the goal (h), in cells; ∞ if it cannot reach it.
    pub fn cost_to_goal(&self, cell: Cell) -> f64 {
        self.checked_index(cell).map_or(f64::NAN, |i| self.h[i])
    }

    /// The cost of a cell in the cost map.
    pub fn cell_cost(&self, cell: Cell) -> f64 {
        self.checked_index(cell).map_or(f64::NAN, |i| self.cost[i])
    }

    /// States expanded by the last plan or replan.
    pub fn expanded(&self) -> usize {
        self.expanded
    }

    /// The path from `start` along the back pointers to the goal, start and
    /// goal included once each.
    pub fn path_from(&self, start: Cell) -> Result<Vec<Cell>, PlanError> {
        let goal = self
            .goal
            .ok_or(PlanError::BadParameter("no goal planned"))?;
        let mut i = self.checked_index(start)?;
        if self.cost[i].is_infinite() {
            return Err(PlanError::Occupied("start", start.0, start.1));
        }
        if !self.h[i].is_finite() || self.tag[i] == Tag::New {
            return Err(PlanError::NoPath);
        }
        let mut path = vec![start];
        while i != goal {
            i = self.parent[i];
            // A broken chain or a loop (never after a complete replan).
            if i == NONE || path.len() > self.cost.len() {
                return Err(PlanError::NoPath);
            }
            path.push((i % self.cols, i / self.cols));
        }
        Ok(path)
    }

    fn checked_index(&self, cell: Cell) -> Result<usize, PlanError> {
        if cell.0 >= self.cols || cell.1 >= self.rows {
            return Err(PlanError::CellOutside(cell.0, cell.1));
        }
        Ok(cell.1 * self.cols + cell.0)
    }

    /// Arc cost between two 8-neighbours.
    fn arc(&self, a: usize, b: usize) -> f64 {
        let c = (self.cost[a] + self.cost[b]) / 2.0;
        if a % self.cols == b % self.cols || a / self.cols == b / self.cols {
            c
        } else {
            c * ROOT2
        }
    }

    /// The 8-neighbours, in the toolbox's order (x offset outer, y inner),
    /// each with whether it is a diagonal one.
    fn neighbours(&self, x: usize) -> impl Iterator<Item = (usize, bool)> {
        const AROUND: [(i64, i64); 8] = [
            (-1, -1),
            (-1, 0),
            (-1, 1),
            (0, -1),
            (0, 1),
            (1, -1),
            (1, 0),
            (1, 1),
        ];
        let (cols, rows) = (self.cols as i64, self.rows as i64);
        let (c, r) = ((x % self.cols) as i64, (x / self.cols) as i64);
        AROUND.into_iter().filter_map(move |(dc, dr)| {
            let (nc, nr) = (c + dc, r + dr);
            (nc >= 0 && nr >= 0 && nc < cols && nr < rows)
                .then(|| ((nr * cols + nc) as usize, dc != 0 && dr != 0))
        })
    }

    /// The arc cost between `x` and its neighbour `(y, diagonal)`, as
    /// [`Dstar::arc`] gives it, without working out which neighbour it is.
    fn arc_to(&self, x: usize, (y, diagonal): (usize, bool)) -> f64 {
        let c = (self.cost[x] + self.cost[y]) / 2.0;
        if diagonal {
            c * ROOT2
        } else {
            c
        }
    }

    /// INSERT(X, h_new).
    fn insert(&mut self, x: usize, h_new: f64) {
        match self.tag[x] {
            Tag::New => self.k[x] = h_new,
            Tag::Open => {
                if self.k[x] <= h_new {
                    self.h[x] = h_new;
                    return;
                }
                self.k[x] = h_new;
            }
            Tag::Closed => self.k[x] = self.h[x].min(h_new),
        }
        self.h[x] = h_new;
        self.tag[x] = Tag::Open;
        self.version[x] = self.version[x].wrapping_add(1);
        self.open.push(self.k[x], x, self.version[x]);
    }

    /// Drop stale heap entries; the smallest key, if any.
    fn min_key(&mut self) -> Option<f64> {
        while let Some((k, x, v)) = self.open.peek() {
            if self.tag[x] == Tag::Open && self.version[x] == v {
                return Some(k);
            }
            self.open.pop();
        }
        None
    }

    /// PROCESS_STATE; the smallest key left, `None` when the list is empty.
    fn process_state(&mut self) -> Option<f64> {
        self.min_key()?;
        let (k_old, x, _) = self.open.pop()?;
        self.tag[x] = Tag::Closed;
        self.expanded += 1;
        let mut around = [(0, false); 8];
        let mut n = 0;
        for y in self.neighbours(x) {
            around[n] = y;
            n += 1;
        }
        let around = &around[..n];
        if self.h[x] > k_old + TOL {
            self.raise(x, k_old, around);
        }
        if close(self.h[x], k_old) {
            self.lower(x, around);
        } else {
            self.raise_lower(x, k_old, around);
        }
        self.min_key()
    }

    /// L4–L7: a RAISE state looks for a cheaper neighbour to hang from.
    fn raise(&mut self, x: usize, k_old: f64, around: &[(usize, bool)]) {
        for &(y, diagonal) in around {
            let c = self.arc_to(x, (y, diagonal));
            if self.tag[y] != Tag::New
                && self.h[y] <= k_old - TOL
                && self.h[x] > self.h[y] + c + TOL
            {
                self.parent[x] = y;
                self.h[x] = self.h[y] + c;
            }
        }
    }

    /// L8–L13: a LOWER state passes its cost on.
    fn lower(&mut self, x: usize, around: &[(usize, bool)]) {
        for &(y, diagonal) in around {
            let via = self.h[x] + self.arc_to(x, (y, diagonal));
            let child = self.parent[y] == x;
            if self.tag[y] == Tag::New
                || (child && !close(self.h[y], via))
                || (!child && self.h[y] > via + TOL)
            {
                self.parent[y] = x;
                self.insert(y, via);
            }
        }
    }

    /// L14–L25: a RAISE state that could not be lowered.
    fn raise_lower(&mut self, x: usize, k_old: f64, around: &[(usize, bool)]) {
        for &(y, diagonal) in around {
            // Costs add the same either way round: arc(y, x) is arc(x, y).
            let arc = self.arc_to(x, (y, diagonal));
            let via = self.h[x] + arc;
            let child = self.parent[y] == x;
            if self.tag[y] == Tag::New || (child && !close(self.h[y], via)) {
                self.parent[y] = x;
                self.insert(y, via);
            } else if !child && self.h[y] > via + TOL && self.tag[x] == Tag::Closed {
                let hx = self.h[x];
                self.insert(x, hx);
            } else if !child
                && self.h[x] > self.h[y] + arc + TOL
                && self.tag[y] == Tag::Closed
                && self.h[y] > k_old + TOL
            {
                let hy = self.h[y];
                self.insert(y, hy);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DistanceMap, Metric};

    use crate::grid::test_grids::{grid_from, MAZE};

    fn maze() -> Grid {
        grid_from(&MAZE)
    }

    fn assert_matches_dxform(d: &Dstar, grid: &Grid, goal: Cell) {
        let m = DistanceMap::new(grid, goal, Metric::Euclidean).unwrap();
        for i in 0..grid.len() {
            let cell = grid.cell(i);
            let want = m.distance(cell);
            if want.is_nan() {
                continue;
            }
            let got = d.cost_to_goal(cell);
            assert!(
                got == want || (got - want).abs() < 1e-9,
                "{cell:?}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn unit_costs_give_the_distance_transform() {
        let g = maze();
        let mut d = Dstar::new(&g);
        d.plan((0, 5)).unwrap();
        assert_matches_dxform(&d, &g, (0, 5));
        let p = d.path_from((9, 0)).unwrap();
        assert_eq!((p[0], *p.last().unwrap()), ((9, 0), (0, 5)));
    }

    #[test]
    fn replanning_equals_planning_from_scratch() {
        let mut g = maze();
        let mut d = Dstar::new(&g);
        d.plan((0, 5)).unwrap();
        // Close a corridor, open a wall.
        g.set((4, 2), true).unwrap();
        g.set((3, 2), false).unwrap();
        assert_eq!(d.update_from_grid(&g).unwrap(), 2);
        d.replan();
        assert_matches_dxform(&d, &g, (0, 5));
        let mut fresh = Dstar::new(&g);
        fresh.plan((0, 5)).unwrap();
        let p = d.path_from((9, 0)).unwrap();
        assert!((crate::path_length(&p) - fresh.cost_to_goal((9, 0))).abs() < 1e-9);
        assert!((d.cost_to_goal((9, 0)) - fresh.cost_to_goal((9, 0))).abs() < 1e-9);
    }

    /// The cost of `path` on `d`'s cost map, arc by arc.
    fn path_cost(d: &Dstar, path: &[Cell]) -> f64 {
        path.windows(2)
            .map(|w| d.arc(w[0].1 * d.cols + w[0].0, w[1].1 * d.cols + w[1].0))
            .sum()
    }

    #[test]
    fn replanning_on_changed_costs_gives_paths_as_cheap_as_from_scratch() {
        // A 30 × 20 cost map with cheap and dear bands; the goal top right.
        let (cols, rows) = (30, 20);
        let base: Vec<f64> = (0..cols * rows)
            .map(|i| {
                if (i / cols) % 5 == 2 && i % cols < 25 {
                    4.0
                } else {
                    1.0
                }
            })
            .collect();
        let goal = (28, 18);
        let mut d = Dstar::from_costs(cols, rows, base.clone()).unwrap();
        d.plan(goal).unwrap();
        let mut cost = base;
        for round in 0..6_usize {
            // A wall of a few cells appears, another gets cheaper; the start moves.
            for k in 0..6 {
                let i = (round * 97 + k * 31) % (cols * rows);
                if i != goal.1 * cols + goal.0 {
                    cost[i] = if k % 2 == 0 { f64::INFINITY } else { 0.5 };
                }
            }
            let start = (round * 3, round % rows);
            cost[start.1 * cols + start.0] = 1.0;
            assert!(d.update_costs(&cost).unwrap() > 0);
            let mut fresh = Dstar::from_costs(cols, rows, cost.clone()).unwrap();
            fresh.plan(goal).unwrap();
            let mut full = d.clone();
            full.replan();
            d.replan_for(start).unwrap();
            let want = fresh.cost_to_goal(start);
            for kept in [&d, &full] {
                let p = kept.path_from(start).unwrap();
                assert_eq!(p.last(), Some(&goal));
                assert!((path_cost(kept, &p) - want).abs() < 1e-6, "round {round}");
                assert!((kept.cost_to_goal(start) - want).abs() < 1e-6);
            }
        }
        assert_eq!((d.goal(), d.size()), (Some(goal), (cols, rows)));
        assert!(d.update_costs(&[1.0; 3]).is_err());
    }

    #[test]
    fn bad_input_is_an_error() {
        let g = maze();
        let mut d = Dstar::new(&g);
        assert!(d.path_from((0, 0)).is_err());
        assert!(matches!(d.plan((1, 5)), Err(PlanError::Occupied(..))));
        assert!(matches!(d.plan((10, 0)), Err(PlanError::CellOutside(..))));
        d.plan((0, 5)).unwrap();
        assert!(d.modify_costs(&[((0, 0), f64::NAN)]).is_err());
        assert!(Dstar::from_costs(2, 2, vec![1.0; 3]).is_err());
    }
}
