//! The thesis map: a ternary occupancy grid with MATLAB's indexing,
//! `inflate`, and a scanline polygon fill that replaces `inpolygon` on a mesh.
//!
//! The thesis only ever writes 0 (free) and 1 (occupied) with `setOccupancy`
//! and reads the ternary `checkOccupancy` (MATLAB's `robotics.OccupancyGrid`,
//! Robotics System Toolbox R2018), so cells are stored as [`Cell::Unknown`],
//! [`Cell::Free`] or [`Cell::Occupied`]. Under `inflate`'s rule (a grey-level
//! dilation that spreads the maximum and skips unknown sources; MATLAB's
//! `inflate` documentation for `occupancyMap`) this means: occupied cells
//! dilate over everything, unknown never grows, free changes nothing.

use simx_geometry::cells::disc_offsets;
use simx_geometry::rounding::{ceil, floor};
use simx_geometry::Vec2;
pub use simx_scenes::GridSpec;

/// What `checkOccupancy` says of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cell {
    /// Never written (−1).
    Unknown,
    /// Free (0).
    Free,
    /// Occupied (1).
    Occupied,
}

impl Cell {
    /// The MATLAB ternary value: −1, 0 or 1.
    pub fn ternary(self) -> i8 {
        match self {
            Cell::Unknown => -1,
            Cell::Free => 0,
            Cell::Occupied => 1,
        }
    }
}

/// An occupancy grid (row 0 at the bottom; MATLAB's row 1 is our last row).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Geometry.
    pub spec: GridSpec,
    cells: Vec<Cell>,
}

impl OccupancyGrid {
    /// An all-unknown grid.
    pub fn new(spec: GridSpec) -> OccupancyGrid {
        OccupancyGrid {
            spec,
            cells: vec![Cell::Unknown; spec.len()],
        }
    }

    /// The cell at `(col, row)`.
    pub fn get(&self, col: usize, row: usize) -> Cell {
        self.cells[self.spec.index(col, row)]
    }

    /// All cells, row-major from the bottom row.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// `checkOccupancy` at a world point; `None` outside the map.
    pub fn check(&self, p: Vec2) -> Option<Cell> {
        self.spec.cell_of(p).map(|(c, r)| self.get(c, r))
    }

    /// `setOccupancy(map, p, v)` for one point. Points outside the map are
    /// ignored (R2018 threw an error there).
    pub fn set(&mut self, p: Vec2, v: Cell) {
        if let Some((c, r)) = self.spec.cell_of(p) {
            let i = self.spec.index(c, r);
            self.cells[i] = v;
        }
    }

    /// Set cell `(col, row)`.
    pub fn set_cell(&mut self, col: usize, row: usize, v: Cell) {
        let i = self.spec.index(col, row);
        self.cells[i] = v;
    }

    /// Mark free every cell whose centre lies inside or on the polygon
    /// `poly` (closed automatically), by a scanline fill over cell-centre rows.
    /// Same rule as MATLAB's `inpolygon` (edges count as inside) applied at cell centres.
    pub fn fill_polygon_free(&mut self, poly: &[Vec2]) {
        let spec = self.spec;
        polygon_spans(&spec, poly, |row, cols| {
            let start = spec.index(0, row);
            self.cells[start + cols.start..start + cols.end].fill(Cell::Free);
        });
    }

    /// [`OccupancyGrid::fill_polygon_free`], except that every cell inside
    /// takes its value in `floor` (a grid of the same spec, cell for cell)
    /// instead of `Free`: one copy per run of cells, for a free fill that
    /// leaves some cells as they must stay.
    pub fn fill_polygon_from(&mut self, poly: &[Vec2], floor: &[Cell]) {
        assert_eq!(floor.len(), self.cells.len(), "a floor of the grid's size");
        let spec = self.spec;
        polygon_spans(&spec, poly, |row, cols| {
            let start = spec.index(0, row);
            let run = start + cols.start..start + cols.end;
            self.cells[run.clone()].copy_from_slice(&floor[run]);
        });
    }

    /// `inflate(map, radius)`: a copy with occupied cells dilated by the
    /// disk of `R = ceil(radius · resolution)` cells, `dx² + dy² ≤ (R + 0.75)²`.
    pub fn inflated(&self, radius: f64) -> OccupancyGrid {
        let r = (radius * self.spec.resolution - 1e-9).ceil().max(0.0) as i64;
        let reach = r as f64 + 0.75;
        let disk = disc_offsets(r, reach * reach);
        let mut out = self.clone();
        let size = self.spec.size();
        for (i, cell) in self.cells.iter().enumerate() {
            if *cell != Cell::Occupied {
                continue;
            }
            for (x, y) in size.around(size.cell(i), &disk) {
                out.set_cell(x, y, Cell::Occupied);
            }
        }
        out
    }

    /// A 64-bit FNV-1a hash of the cells (the `map_digest`).
    pub fn digest(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for v in [self.spec.cols as u64, self.spec.rows as u64] {
            for b in v.to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        for c in &self.cells {
            h = (h ^ (c.ternary() as u8) as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    }

    /// Number of cells in each state: (unknown, free, occupied).
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut n = (0, 0, 0);
        for c in &self.cells {
            match c {
                Cell::Unknown => n.0 += 1,
                Cell::Free => n.1 += 1,
                Cell::Occupied => n.2 += 1,
            }
        }
        n
    }
}

/// The cells whose centres lie inside or on `poly`.
///
/// A scanline fill: every edge adds its crossings to the rows it spans
/// (half-open in y, so a vertex is counted once), each row's crossings are
/// paired left to right, and edges or vertices lying exactly on a row's
/// centre line count as inside. The work grows with the rows the edges
/// span, not with rows × edges.
pub fn polygon_cells(spec: &GridSpec, poly: &[Vec2]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    polygon_spans(spec, poly, |row, cols| {
        out.extend(cols.map(|c| (c, row)));
    });
    out
}

/// [`polygon_cells`] as runs: `visit(row, cols)` for each run of columns
/// of one row (runs may overlap), rows bottom to top, each row's runs left
/// to right, then the runs that lie on a row's centre line.
pub fn polygon_spans(
    spec: &GridSpec,
    poly: &[Vec2],
    mut visit: impl FnMut(usize, std::ops::Range<usize>),
) {
    if poly.len() < 3 {
        return;
    }
    let (crossings, on_line) = row_crossings(spec, poly);
    let res = spec.resolution;
    let mut emit = |row: i64, xa: f64, xb: f64| {
        let c0 = ceil((xa - spec.origin[0]) * res - 0.5).max(0.0) as i64;
        let c1 = (floor((xb - spec.origin[0]) * res - 0.5) as i64).min(spec.cols as i64 - 1);
        if c0 <= c1 {
            visit(row as usize, c0 as usize..c1 as usize + 1);
        }
    };
    for (row, xs) in crossings.rows() {
        for pair in xs.chunks_exact(2) {
            emit(row, pair[0], pair[1]);
        }
    }
    for (row, xa, xb) in on_line {
        emit(row, xa, xb);
    }
}

/// Where the edges of `poly` cross the rows' centre lines (half-open in y,
/// so a vertex is counted once), and the `(row, x0, x1)` spans of edges or
/// vertices lying exactly on a centre line.
fn row_crossings(spec: &GridSpec, poly: &[Vec2]) -> (RowCrossings, Vec<(i64, f64, f64)>) {
    let n = poly.len();
    let row_y = |row: i64| row_centre_y(spec, row);
    let bands = vertex_bands(spec, poly);
    let mut crossings: Vec<(i64, f64)> = Vec::with_capacity(n);
    let mut on_line: Vec<(i64, f64, f64)> = Vec::new();
    for (i, &a) in poly.iter().enumerate() {
        let j = if i + 1 < n { i + 1 } else { 0 };
        let b = poly[j];
        let (lo, hi, k0, k1) = if a[1] < b[1] {
            (a, b, bands[i].0, bands[j].1)
        } else {
            (b, a, bands[j].0, bands[i].1)
        };
        for row in k0..=k1 {
            let y = row_y(row);
            if a[1] == y && b[1] == y {
                on_line.push((row, a[0].min(b[0]), a[0].max(b[0])));
            } else if y >= lo[1] && y < hi[1] {
                crossings.push((row, lo[0] + (y - lo[1]) * (hi[0] - lo[0]) / (hi[1] - lo[1])));
            } else if y == hi[1] {
                on_line.push((row, hi[0], hi[0]));
            }
        }
    }
    (RowCrossings::group(&crossings), on_line)
}

/// The y of row `row`'s centre line, metres.
#[inline]
fn row_centre_y(spec: &GridSpec, row: i64) -> f64 {
    spec.origin[1] + (row as f64 + 0.5) / spec.resolution
}

/// For each vertex at row coordinate `r`, the first row whose centre line
/// may pass at or above it (for the lower end of an edge) and the last
/// that may pass at or below it (for the upper end). Computed once per
/// vertex rather than once per edge end, as most edges of a scan's fan are
/// a few centimetres long and cross no centre line at all.
///
/// Only rows whose centre lies between an edge's ends can pass the exact
/// tests of [`row_crossings`], so any range that holds them gives the same
/// crossings. The range is widened by a margin `m` far above the rounding
/// of `r`, and truncating casts stand in for `ceil` and `floor`:
/// - first, `trunc(r − m + 1)`: the first integer above `r − m` when
///   `r − m ≥ −1` (up to rounding, which is far below `m`), and clamped to
///   row 0 otherwise, so no row from `r` down to within `m` is left out;
/// - last, `trunc(r + m)`: `floor(r + m)` at or above zero, and no less
///   below zero, where it can add row 0 to an edge just below that row,
///   which the exact tests then reject.
fn vertex_bands(spec: &GridSpec, poly: &[Vec2]) -> Vec<(i64, i64)> {
    let res = spec.resolution;
    let last_row = spec.rows as i64 - 1;
    poly.iter()
        .map(|v| {
            let r = (v[1] - spec.origin[1]) * res - 0.5;
            let margin = rounding_margin(r);
            let first = ((r - margin + 1.0) as i64).max(0);
            let last = ((r + margin) as i64).min(last_row);
            (first, last)
        })
        .collect()
}

/// A bound, in rows, far above the rounding error of a row coordinate
/// `r` (a few units in the last place of values of `r`'s size).
fn rounding_margin(r: f64) -> f64 {
    1e-6 * (1.0 + r.abs())
}

/// Crossings grouped by row, each row's sorted left to right: a counting
/// sort over the rows (a scan spans at most a few hundred), then a sort of
/// each row's handful, instead of one comparison sort of them all.
struct RowCrossings {
    first_row: i64,
    /// Where each row's crossings start in `xs`, one more entry at the end.
    starts: Vec<usize>,
    xs: Vec<f64>,
}

impl RowCrossings {
    fn group(crossings: &[(i64, f64)]) -> RowCrossings {
        let first_row = crossings.iter().map(|c| c.0).min().unwrap_or(0);
        let last_row = crossings.iter().map(|c| c.0).max().unwrap_or(-1);
        let rows = (last_row - first_row + 1).max(0) as usize;
        let mut starts = vec![0usize; rows + 1];
        for c in crossings {
            starts[(c.0 - first_row) as usize + 1] += 1;
        }
        for k in 1..starts.len() {
            starts[k] += starts[k - 1];
        }
        let mut next = starts.clone();
        let mut xs = vec![0.0; crossings.len()];
        for &(row, x) in crossings {
            let k = (row - first_row) as usize;
            xs[next[k]] = x;
            next[k] += 1;
        }
        for k in 0..rows {
            // Equal keys under total_cmp are equal bits, so an unstable sort gives the same list.
            xs[starts[k]..starts[k + 1]].sort_unstable_by(f64::total_cmp);
        }
        RowCrossings {
            first_row,
            starts,
            xs,
        }
    }

    /// `(row, crossings)` for each row that has any, bottom to top.
    fn rows(&self) -> impl Iterator<Item = (i64, &[f64])> {
        self.starts
            .windows(2)
            .enumerate()
            .filter(|(_, w)| w[1] > w[0])
            .map(|(k, w)| (self.first_row + k as i64, &self.xs[w[0]..w[1]]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> GridSpec {
        GridSpec::new([0.0, 0.0], 1.0, 1.0, 10.0)
    }

    #[test]
    fn set_and_check_use_matlab_cells() {
        let mut g = OccupancyGrid::new(GridSpec::thesis());
        assert_eq!(g.check([0.0, 0.0]), Some(Cell::Unknown));
        g.set([0.0, 0.0], Cell::Occupied);
        // (0, 0) belongs to the cell below-left: its centre is (−0.05, −0.05).
        assert_eq!(g.check([-0.05, -0.05]), Some(Cell::Occupied));
        assert_eq!(g.check([0.05, 0.05]), Some(Cell::Unknown));
        assert_eq!(g.check([8.01, 0.0]), None);
    }

    #[test]
    fn inflate_uses_the_matlab_disk_and_ignores_unknown() {
        let mut g = OccupancyGrid::new(small());
        g.set_cell(5, 5, Cell::Occupied);
        g.set_cell(0, 0, Cell::Free);
        // r = 0.2 m at 10 cells/m: R = 2, 21 cells.
        let i = g.inflated(0.2);
        assert_eq!(i.counts().2, 21);
        assert_eq!(
            i.get(7, 7),
            Cell::Unknown,
            "the (2, 2) corner is outside the disk"
        );
        assert_eq!(i.get(7, 6), Cell::Occupied);
        assert_eq!(i.get(0, 0), Cell::Free, "free and unknown never spread");
        // r = 0.4 → R = 4 → 69 cells; r = 0.1 → 9 cells.
        assert_eq!(g.inflated(0.4).counts().2, 69);
        assert_eq!(g.inflated(0.1).counts().2, 9);
        // The original is untouched (copy semantics).
        assert_eq!(g.counts().2, 1);
    }

    #[test]
    fn polygon_fill_matches_point_in_polygon_at_centres() {
        let spec = GridSpec::new([-2.0, -2.0], 4.0, 4.0, 10.0);
        let poly = [
            [0.0, 0.0],
            [1.5, -0.3],
            [1.2, 1.4],
            [0.3, 0.6],
            [-1.1, 1.7],
            [-0.8, -1.2],
        ];
        let got: std::collections::BTreeSet<_> = polygon_cells(&spec, &poly).into_iter().collect();
        let mut want = std::collections::BTreeSet::new();
        for row in 0..spec.rows {
            for col in 0..spec.cols {
                let p = spec.cell_center(col, row);
                if inside(&poly, p) {
                    want.insert((col, row));
                }
            }
        }
        let extra: Vec<_> = got.difference(&want).collect();
        let missing: Vec<_> = want.difference(&got).collect();
        assert!(
            extra.is_empty() && missing.is_empty(),
            "extra {extra:?} missing {missing:?}"
        );
        assert!(got.len() > 100);
    }

    /// Crossing number, with points on an edge inside (MATLAB's inpolygon).
    fn inside(poly: &[Vec2], p: Vec2) -> bool {
        let mut c = false;
        let n = poly.len();
        for i in 0..n {
            let a = poly[i];
            let b = poly[(i + 1) % n];
            let cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
            let within =
                (p[0] - a[0]) * (p[0] - b[0]) <= 0.0 && (p[1] - a[1]) * (p[1] - b[1]) <= 0.0;
            if cross.abs() < 1e-12 && within {
                return true;
            }
        }
        for i in 0..n {
            let a = poly[i];
            let b = poly[(i + 1) % n];
            if (a[1] > p[1]) != (b[1] > p[1])
                && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            {
                c = !c;
            }
        }
        c
    }

    proptest::proptest! {
        /// Star-shaped polygons around a centre, as a scan makes them.
        #[test]
        fn polygon_fill_matches_point_in_polygon_for_any_scan_shape(
            center in [-1.0..1.0f64, -1.0..1.0f64],
            radii in proptest::collection::vec(0.05..2.5f64, 3..40),
        ) {
            let spec = GridSpec::new([-2.0, -2.0], 4.0, 4.0, 10.0);
            let n = radii.len();
            let poly: Vec<Vec2> = radii
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    let (s, c) = libm::sincos(a);
                    [center[0] + r * c, center[1] + r * s]
                })
                .collect();
            let got: std::collections::BTreeSet<_> = polygon_cells(&spec, &poly).into_iter().collect();
            for row in 0..spec.rows {
                for col in 0..spec.cols {
                    let p = spec.cell_center(col, row);
                    proptest::prop_assert_eq!(got.contains(&(col, row)), inside(&poly, p), "cell {:?}", (col, row));
                }
            }
        }
    }

    proptest::proptest! {
        /// Every row whose centre line lies between an edge's ends, where
        /// the exact tests may accept it, is in the edge's candidate range,
        /// for ends on, a hair off and between centre lines, inside the
        /// grid and below or above it.
        #[test]
        fn candidate_rows_hold_every_row_between_an_edges_ends(
            rows in [-50i64..50, -50i64..50],
            offsets in [0usize..12, 0usize..12],
            origin_y in -3.0..3.0f64,
        ) {
            let spec = GridSpec::new([-2.0, origin_y], 4.0, 4.0, 10.0);
            let off = [0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-7, -1e-7, 0.03, 0.5, -0.37, 3.0, -3.0];
            let y = |k: usize| row_centre_y(&spec, rows[k]) + off[offsets[k]];
            let poly = [[0.0, y(0)], [0.5, y(1)]];
            let bands = vertex_bands(&spec, &poly);
            let (lo, hi) = if poly[0][1] < poly[1][1] { (0, 1) } else { (1, 0) };
            let (first, last) = (bands[lo].0, bands[hi].1);
            for row in 0..spec.rows as i64 {
                let c = row_centre_y(&spec, row);
                if poly[lo][1] <= c && c <= poly[hi][1] {
                    proptest::prop_assert!(first <= row && row <= last, "row {row} outside {first}..={last}");
                }
            }
        }
    }

    #[test]
    fn polygon_edges_count_as_inside() {
        let spec = small();
        // A square whose edges run exactly through cell centres 0.05 and 0.45.
        let poly = [[0.05, 0.05], [0.45, 0.05], [0.45, 0.45], [0.05, 0.45]];
        let cells: std::collections::BTreeSet<_> =
            polygon_cells(&spec, &poly).into_iter().collect();
        assert_eq!(cells.len(), 25, "{cells:?}");
    }
}
