//! The grid every planner works on: occupied cells and a world mapping.
//!
//! Cells are `(col, row)`, row 0 at the bottom (world y grows with the row),
//! stored row-major: the layout of the explorer's `OccupancyGrid` and of the
//! toolbox's Python occupancy arrays (`grid[y, x]`). The world mapping is
//! MATLAB's `OccupancyGrid` convention (and the explorer's `GridSpec`): the
//! origin is the world position of the grid's lower-left corner, cells are
//! left-open and right-closed on each axis (`world2grid`), and a cell's world
//! point is its centre (`grid2world`).

use simx_geometry::cells::axis_cell;
use simx_geometry::Vec2;

use crate::PlanError;

/// A cell, `(col, row)`.
pub type Cell = (usize, usize);

/// The most cells a grid may have: every planner can number its cells
/// with a `u32` (D*'s open list packs one into each entry).
pub const MAX_CELLS: usize = u32::MAX as usize;

/// An occupancy grid: `true` = occupied (or unknown, if the caller plans
/// only through known free space), `false` = free.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    cols: usize,
    rows: usize,
    occupied: Vec<bool>,
    origin: Vec2,
    resolution: f64,
}

impl Grid {
    /// A grid of `cols × rows` cells from a row-major occupancy slice (row 0
    /// at the bottom), its lower-left corner at world `origin` (metres) and
    /// `resolution` cells per metre.
    ///
    /// ```
    /// use simx_planners::Grid;
    /// let occupied = vec![false; 160 * 160];
    /// let grid = Grid::new(160, 160, occupied, [-8.0, -8.0], 10.0).unwrap();
    /// assert_eq!(grid.cell_of([0.05, 0.05]), Some((80, 80)));
    /// assert_eq!(grid.cell_of([0.0, 0.0]), Some((79, 79)));
    /// let [x, y] = grid.cell_center((80, 80));
    /// assert!((x - 0.05).abs() < 1e-12 && (y - 0.05).abs() < 1e-12);
    /// ```
    pub fn new(
        cols: usize,
        rows: usize,
        occupied: Vec<bool>,
        origin: Vec2,
        resolution: f64,
    ) -> Result<Grid, PlanError> {
        if cols == 0 || rows == 0 {
            return Err(PlanError::BadGrid("a grid needs at least one cell"));
        }
        let expected = cols
            .checked_mul(rows)
            .filter(|n| *n <= MAX_CELLS)
            .ok_or(PlanError::BadGrid("more than 2³² cells"))?;
        if occupied.len() != expected {
            return Err(PlanError::SizeMismatch {
                cols,
                rows,
                expected,
                got: occupied.len(),
            });
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(PlanError::BadGrid("resolution must be finite and positive"));
        }
        if !(origin[0].is_finite() && origin[1].is_finite()) {
            return Err(PlanError::BadGrid("origin must be finite"));
        }
        Ok(Grid {
            cols,
            rows,
            occupied,
            origin,
            resolution,
        })
    }

    /// A grid in cell units: origin (0, 0), one cell per metre, so a cell's
    /// world centre is `(col + 0.5, row + 0.5)`.
    pub fn from_cells(cols: usize, rows: usize, occupied: Vec<bool>) -> Result<Grid, PlanError> {
        Grid::new(cols, rows, occupied, [0.0, 0.0], 1.0)
    }

    /// Columns (along x).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Rows (along y).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.occupied.len()
    }

    /// Never true: a grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        self.occupied.is_empty()
    }

    /// World position of the lower-left corner, metres.
    pub fn origin(&self) -> Vec2 {
        self.origin
    }

    /// Cells per metre.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The row-major occupancy values.
    pub fn occupied(&self) -> &[bool] {
        &self.occupied
    }

    /// Row-major index of a cell (which must be inside the grid).
    pub fn index(&self, cell: Cell) -> usize {
        cell.1 * self.cols + cell.0
    }

    /// The cell at a row-major index.
    pub fn cell(&self, index: usize) -> Cell {
        (index % self.cols, index / self.cols)
    }

    /// True if `(col, row)` (signed) lies inside the grid.
    pub fn contains(&self, col: i64, row: i64) -> bool {
        col >= 0 && row >= 0 && (col as u64) < self.cols as u64 && (row as u64) < self.rows as u64
    }

    /// True if the cell is occupied; cells outside the grid count as
    /// occupied (the toolbox's `isoccupied`).
    pub fn is_occupied(&self, col: i64, row: i64) -> bool {
        !self.contains(col, row) || self.occupied[row as usize * self.cols + col as usize]
    }

    /// Set one cell's occupancy.
    pub fn set(&mut self, cell: Cell, occupied: bool) -> Result<(), PlanError> {
        if cell.0 >= self.cols || cell.1 >= self.rows {
            return Err(PlanError::CellOutside(cell.0, cell.1));
        }
        let i = self.index(cell);
        self.occupied[i] = occupied;
        Ok(())
    }

    /// The cell containing world point `p` (MATLAB's `world2grid`: cells are
    /// left-open and right-closed, a point on the grid's left or bottom edge
    /// belongs to the first column or row); `None` outside the grid.
    pub fn cell_of(&self, p: Vec2) -> Option<Cell> {
        let col = axis_cell(p[0] - self.origin[0], self.resolution, self.cols)?;
        let row = axis_cell(p[1] - self.origin[1], self.resolution, self.rows)?;
        Some((col, row))
    }

    /// [`Grid::cell_of`], or [`PlanError::OutsideGrid`].
    pub fn cell_of_checked(&self, p: Vec2) -> Result<Cell, PlanError> {
        self.cell_of(p).ok_or(PlanError::OutsideGrid(p))
    }

    /// World centre of a cell, metres (MATLAB's `grid2world`).
    pub fn cell_center(&self, cell: Cell) -> Vec2 {
        [
            self.origin[0] + (cell.0 as f64 + 0.5) / self.resolution,
            self.origin[1] + (cell.1 as f64 + 0.5) / self.resolution,
        ]
    }

    /// World centres of a cell path, metres: what a drive controller follows.
    pub fn to_world(&self, cells: &[Cell]) -> Vec<Vec2> {
        cells.iter().map(|c| self.cell_center(*c)).collect()
    }

    /// A free cell of the grid, or the error naming `what` (start, goal).
    pub(crate) fn free_cell(&self, cell: Cell, what: &'static str) -> Result<Cell, PlanError> {
        if cell.0 >= self.cols || cell.1 >= self.rows {
            return Err(PlanError::CellOutside(cell.0, cell.1));
        }
        if self.occupied[self.index(cell)] {
            return Err(PlanError::Occupied(what, cell.0, cell.1));
        }
        Ok(cell)
    }
}

/// Length of a cell path in cells: 1 per side step, √2 per diagonal step,
/// the Euclidean distance otherwise (summed in path order).
pub fn path_length(cells: &[Cell]) -> f64 {
    cells
        .windows(2)
        .map(|w| {
            let dx = w[1].0 as f64 - w[0].0 as f64;
            let dy = w[1].1 as f64 - w[0].1 as f64;
            (dx * dx + dy * dy).sqrt()
        })
        .sum()
}

/// Small grids written as text, for the planners' tests.
#[cfg(test)]
pub(crate) mod test_grids {
    use super::Grid;

    /// A 10 × 6 maze with one way through.
    pub(crate) const MAZE: [&str; 6] = [
        ".#.......#",
        ".#.#####.#",
        ".#.#...#..",
        "...#.#.##.",
        "####.#....",
        "......###.",
    ];

    /// A grid from text rows, top row first; `#` is an obstacle.
    pub(crate) fn grid_from(rows: &[&str]) -> Grid {
        let mut occupied = Vec::new();
        for line in rows.iter().rev() {
            occupied.extend(line.bytes().map(|b| b == b'#'));
        }
        Grid::from_cells(rows[0].len(), rows.len(), occupied).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis() -> Grid {
        Grid::new(160, 160, vec![false; 160 * 160], [-8.0, -8.0], 10.0).unwrap()
    }

    #[test]
    fn world_to_cell_follows_matlab() {
        let g = thesis();
        // MATLAB rows count down; ours count up: MATLAB (row, col) = (rows - row, col + 1).
        assert_eq!(g.cell_of([-8.0, -8.0]), Some((0, 0)));
        assert_eq!(g.cell_of([-7.95, -7.95]), Some((0, 0)));
        assert_eq!(g.cell_of([0.0, 0.0]), Some((79, 79)));
        assert_eq!(g.cell_of([0.05, 0.05]), Some((80, 80)));
        assert_eq!(g.cell_of([8.0, 8.0]), Some((159, 159)));
        assert_eq!(g.cell_of([8.01, 0.0]), None);
        assert_eq!(g.cell_of([f64::NAN, 0.0]), None);
    }

    #[test]
    fn centres_round_trip() {
        let g = thesis();
        for cell in [(0, 0), (13, 150), (159, 159)] {
            assert_eq!(g.cell_of(g.cell_center(cell)), Some(cell));
        }
    }

    #[test]
    fn bad_grids_are_refused() {
        assert!(matches!(
            Grid::from_cells(3, 3, vec![false; 8]),
            Err(PlanError::SizeMismatch { got: 8, .. })
        ));
        assert!(Grid::from_cells(0, 3, vec![]).is_err());
        assert!(Grid::new(1, 1, vec![false], [0.0, 0.0], 0.0).is_err());
        assert!(Grid::new(1, 1, vec![false], [f64::INFINITY, 0.0], 1.0).is_err());
        // Refused before the cells are looked at: no 4 GiB slice needed.
        assert!(matches!(
            Grid::from_cells(MAX_CELLS / 2 + 1, 2, vec![]),
            Err(PlanError::BadGrid(_))
        ));
    }

    #[test]
    fn outside_counts_as_occupied() {
        let g = Grid::from_cells(2, 2, vec![false, true, false, false]).unwrap();
        assert!(g.is_occupied(1, 0));
        assert!(!g.is_occupied(0, 0));
        assert!(g.is_occupied(-1, 0));
        assert!(g.is_occupied(0, 2));
    }
}
