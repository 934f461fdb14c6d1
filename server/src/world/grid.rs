//! A uniform grid over axis-aligned boxes, for "what is near here" queries.

use simx_scenes::Vec2;

/// Most cells along either side of a [`SpatialGrid`].
pub const MAX_AXIS_CELLS: usize = 2048;

/// Items (by index) bucketed into square cells by their bounding boxes.
#[derive(Debug, Clone)]
pub struct SpatialGrid {
    origin: Vec2,
    cell: f64,
    cols: usize,
    rows: usize,
    /// Start offsets into `items` per cell (CSR layout), `cols·rows + 1` long.
    starts: Vec<u32>,
    items: Vec<u32>,
    len: usize,
}

impl SpatialGrid {
    /// Bucket the boxes `(min, max)`, metres; item `i` is `boxes[i]`.
    pub fn new(boxes: &[(Vec2, Vec2)]) -> SpatialGrid {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (a, b) in boxes {
            lo = [lo[0].min(a[0]), lo[1].min(a[1])];
            hi = [hi[0].max(b[0]), hi[1].max(b[1])];
        }
        if boxes.is_empty() {
            lo = [0.0, 0.0];
            hi = [1.0, 1.0];
        }
        let (width, height) = (hi[0] - lo[0], hi[1] - lo[1]);
        let area = (width * height).max(1.0);
        // About two items per cell, within sane limits, and never more than
        // MAX_AXIS_CELLS cells a side however far apart the items are.
        let cell = (2.0 * area / boxes.len().max(1) as f64)
            .sqrt()
            .clamp(0.5, 8.0)
            .max(width / MAX_AXIS_CELLS as f64)
            .max(height / MAX_AXIS_CELLS as f64);
        let cols = (((hi[0] - lo[0]) / cell).ceil() as usize).max(1);
        let rows = (((hi[1] - lo[1]) / cell).ceil() as usize).max(1);
        let mut grid = SpatialGrid {
            origin: lo,
            cell,
            cols,
            rows,
            starts: Vec::new(),
            items: Vec::new(),
            len: boxes.len(),
        };
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); cols * rows];
        for (i, (a, b)) in boxes.iter().enumerate() {
            let (c0, r0, c1, r1) = grid.cell_range(*a, *b);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    buckets[r * cols + c].push(i as u32);
                }
            }
        }
        grid.starts.reserve(cols * rows + 1);
        for b in &buckets {
            grid.starts.push(grid.items.len() as u32);
            grid.items.extend_from_slice(b);
        }
        grid.starts.push(grid.items.len() as u32);
        grid
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if there are no items.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn cell_range(&self, lo: Vec2, hi: Vec2) -> (usize, usize, usize, usize) {
        let f = |v: f64, o: f64, n: usize| {
            ((v - o) / self.cell).floor().clamp(0.0, (n - 1) as f64) as usize
        };
        (
            f(lo[0], self.origin[0], self.cols),
            f(lo[1], self.origin[1], self.rows),
            f(hi[0], self.origin[0], self.cols),
            f(hi[1], self.origin[1], self.rows),
        )
    }

    /// Call `visit` with every item whose cells overlap the box `lo`–`hi`.
    /// An item spanning several cells is visited once per cell: use a
    /// [`Dedup`] to see each once.
    pub fn query(&self, lo: Vec2, hi: Vec2, mut visit: impl FnMut(u32)) {
        let (c0, r0, c1, r1) = self.cell_range(lo, hi);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let k = r * self.cols + c;
                for &i in &self.items[self.starts[k] as usize..self.starts[k + 1] as usize] {
                    visit(i);
                }
            }
        }
    }
}

impl SpatialGrid {
    /// Side of a cell, metres.
    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    /// Column and row of the cell containing `p`, unclamped (may lie outside the grid).
    pub fn cell_coords(&self, p: Vec2) -> (isize, isize) {
        (
            ((p[0] - self.origin[0]) / self.cell).floor() as isize,
            ((p[1] - self.origin[1]) / self.cell).floor() as isize,
        )
    }

    /// Lower-left corner of cell (`col`, `row`), metres.
    pub fn cell_min(&self, col: usize, row: usize) -> (f64, f64) {
        (
            self.origin[0] + col as f64 * self.cell,
            self.origin[1] + row as f64 * self.cell,
        )
    }

    /// Where the items of cell (`col`, `row`) sit in [`SpatialGrid::items`];
    /// empty outside the grid. The grid spans every item's box, so each item
    /// lies within its cells.
    #[inline]
    pub fn cell_span(&self, col: isize, row: isize) -> std::ops::Range<usize> {
        if col < 0 || row < 0 || col as usize >= self.cols || row as usize >= self.rows {
            return 0..0;
        }
        let k = row as usize * self.cols + col as usize;
        self.starts[k] as usize..self.starts[k + 1] as usize
    }

    /// Number of columns and rows.
    pub fn dims(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    /// Every cell's items, cell after cell (an item appears once per cell it overlaps).
    pub fn items(&self) -> &[u32] {
        &self.items
    }
}

/// Generation stamps that tell whether an item was already seen in this query.
#[derive(Debug, Default, Clone)]
pub struct Dedup {
    stamps: Vec<u32>,
    stamp: u32,
}

impl Dedup {
    /// Start a new query over `len` items.
    pub fn begin(&mut self, len: usize) {
        if self.stamps.len() != len {
            self.stamps = vec![0; len];
            self.stamp = 0;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.stamps.iter_mut().for_each(|v| *v = 0);
            self.stamp = 1;
        }
    }

    /// True the first time `i` is seen since [`Dedup::begin`].
    #[inline]
    pub fn first(&mut self, i: u32) -> bool {
        let s = &mut self.stamps[i as usize];
        if *s == self.stamp {
            false
        } else {
            *s = self.stamp;
            true
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_is_in_the_cells_its_box_overlaps() {
        let boxes = [
            ([0.0, 0.0], [0.2, 0.2]),
            ([5.0, 5.0], [9.0, 5.5]),
            ([-3.0, 2.0], [-2.9, 8.0]),
        ];
        let grid = SpatialGrid::new(&boxes);
        for (i, (lo, hi)) in boxes.iter().enumerate() {
            let mut found = Vec::new();
            grid.query(*lo, *hi, |k| found.push(k));
            assert!(found.contains(&(i as u32)), "item {i} found by its own box");
            // And in the cell of each corner, through the CSR layout.
            for p in [*lo, *hi] {
                let (c, r) = grid.cell_coords(p);
                let c = c.min(grid.cols as isize - 1);
                let r = r.min(grid.rows as isize - 1);
                let span = grid.cell_span(c, r);
                assert!(
                    grid.items()[span].contains(&(i as u32)),
                    "item {i} at {p:?}"
                );
            }
        }
        assert!(grid.cell_span(-1, 0).is_empty());
        assert!(grid.cell_span(0, 10_000).is_empty());
    }

    #[test]
    fn far_apart_items_do_not_blow_up_the_grid() {
        let boxes = [
            ([-1e6, -1e6], [-1e6 + 0.1, -1e6 + 0.1]),
            ([1e6, 5.0], [1e6 + 1.0, 6.0]),
        ];
        let grid = SpatialGrid::new(&boxes);
        let (cols, rows) = grid.dims();
        assert!(
            cols <= MAX_AXIS_CELLS && rows <= MAX_AXIS_CELLS,
            "{cols} x {rows}"
        );
        let mut found = Vec::new();
        grid.query([1e6, 5.0], [1e6 + 1.0, 6.0], |k| found.push(k));
        assert!(found.contains(&1));
    }

    #[test]
    fn dedup_sees_each_item_once_per_query() {
        let mut d = Dedup::default();
        d.begin(3);
        assert!(d.first(1));
        assert!(!d.first(1));
        d.begin(3);
        assert!(d.first(1), "a new query starts afresh");
    }
}
