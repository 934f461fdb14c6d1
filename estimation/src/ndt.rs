//! A normal-distributions map (Biber & Straßer, "The normal distributions
//! transform: a new approach to laser scan matching", IROS 2003): a grid of
//! cells, each holding the mean and covariance of the laser hits that fell
//! in it. A cell whose points lie along a line gives a point-to-line
//! residual with sub-centimetre accuracy whatever its size, which an
//! occupancy grid's cells cannot (they pull points towards cell centres).

use crate::error::{check_finite, EstimationError};

/// Points a cell takes before it stops changing.
pub const FULL: f64 = 20.0;

/// Sums of the points of one cell.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: f64,
    x: f64,
    y: f64,
    xx: f64,
    xy: f64,
    yy: f64,
}

/// A surface patch: a point on it and its unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Patch {
    /// Mean of the cell's points, world metres.
    pub mean: [f64; 2],
    /// Unit normal of the fitted line.
    pub normal: [f64; 2],
}

/// The map.
#[derive(Debug, Clone)]
pub struct NdtMap {
    origin: [f64; 2],
    cell: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Sums>,
}

impl NdtMap {
    /// An empty map of `[origin, origin + size]` with cells of `cell` metres
    /// (at most 2²⁴ cells).
    pub fn new(origin: [f64; 2], size: [f64; 2], cell: f64) -> Result<NdtMap, EstimationError> {
        check_finite(
            "map geometry",
            &[origin[0], origin[1], size[0], size[1], cell],
        )?;
        if cell <= 0.0 || size[0] <= 0.0 || size[1] <= 0.0 {
            return Err(EstimationError::BadParameter {
                what: "map size and cell",
                rule: "positive",
            });
        }
        let (cols, rows) = (
            (size[0] / cell).ceil() as usize,
            (size[1] / cell).ceil() as usize,
        );
        if cols.saturating_mul(rows) > 1 << 24 {
            return Err(EstimationError::BadParameter {
                what: "map",
                rule: "at most 2^24 cells",
            });
        }
        Ok(NdtMap {
            origin,
            cell,
            cols,
            rows,
            cells: vec![Sums::default(); cols * rows],
        })
    }

    /// Cell side, metres.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    fn index(&self, p: [f64; 2]) -> Option<usize> {
        let cx = libm::floor((p[0] - self.origin[0]) / self.cell);
        let cy = libm::floor((p[1] - self.origin[1]) / self.cell);
        (cx >= 0.0 && cy >= 0.0 && (cx as usize) < self.cols && (cy as usize) < self.rows)
            .then(|| cy as usize * self.cols + cx as usize)
    }

    /// Adds a hit point (world metres), unless its cell already holds
    /// [`FULL`] points: a cell keeps the points of its first sightings, made
    /// from poses closer to the start, rather than drift with later ones.
    pub fn add(&mut self, p: [f64; 2]) {
        if let Some(i) = self.index(p) {
            let s = &mut self.cells[i];
            if s.n >= FULL {
                return;
            }
            s.n += 1.0;
            s.x += p[0];
            s.y += p[1];
            s.xx += p[0] * p[0];
            s.xy += p[0] * p[1];
            s.yy += p[1] * p[1];
        }
    }

    /// The line patch of the cell containing `p`, if it has at least 4
    /// points lying along a line (the spread across it below a fifth of
    /// the spread along it).
    pub fn patch(&self, p: [f64; 2]) -> Option<Patch> {
        let s = self.cells[self.index(p)?];
        if s.n < 4.0 {
            return None;
        }
        let m = [s.x / s.n, s.y / s.n];
        let sxx = s.xx / s.n - m[0] * m[0];
        let syy = s.yy / s.n - m[1] * m[1];
        let sxy = s.xy / s.n - m[0] * m[1];
        let half = 0.5 * (sxx + syy);
        let root = libm::sqrt((0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy).max(0.0));
        let (big, small) = (half + root, (half - root).max(0.0));
        if big <= 0.0 || small > 0.04 * big {
            return None;
        }
        // Eigenvector of the smallest eigenvalue.
        let (nx, ny) = if sxy.abs() > 1e-15 {
            (sxy, small - sxx)
        } else if sxx < syy {
            (1.0, 0.0)
        } else {
            (0.0, 1.0)
        };
        let len = libm::hypot(nx, ny);
        Some(Patch {
            mean: m,
            normal: [nx / len, ny / len],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_of_points_gives_its_normal_and_a_blob_gives_none() {
        let mut m = NdtMap::new([0.0, 0.0], [2.0, 2.0], 0.5).unwrap();
        for i in 0..10 {
            let t = i as f64 * 0.04;
            m.add([0.55 + t, 0.6 + 0.5 * t]);
        }
        let p = m.patch([0.7, 0.7]).unwrap();
        let expected = [-0.5 / libm::hypot(1.0, 0.5), 1.0 / libm::hypot(1.0, 0.5)];
        let dot = p.normal[0] * expected[0] + p.normal[1] * expected[1];
        assert!((dot.abs() - 1.0).abs() < 1e-9, "{p:?}");
        for (x, y) in [(1.6, 1.6), (1.9, 1.6), (1.6, 1.9), (1.9, 1.9), (1.75, 1.75)] {
            m.add([x, y]);
        }
        assert!(m.patch([1.7, 1.7]).is_none());
        assert!(m.patch([5.0, 5.0]).is_none() && NdtMap::new([0.0; 2], [1e9, 1e9], 0.01).is_err());
    }
}
