//! A normal-distributions map (Biber & Straßer, "The normal distributions
//! transform: a new approach to laser scan matching", IROS 2003): a grid of
//! cells, each holding the mean and covariance of the laser hits that fell
//! in it. A cell whose points lie along a line gives a point-to-line
//! residual with sub-centimetre accuracy whatever its size, which an
//! occupancy grid's cells cannot (they pull points towards cell centres).
//!
//! Each cell also sums the directions from its hits towards the sensor, so
//! that its line has a front: the side it was seen from. A thin wall's two
//! faces 0.1 m apart share cells (a 0.25 m cell across the wall, or the
//! half-shifted grid's), and a scan of the far face, matched to the near
//! face's line, pulled the pose through the wall by its thickness
//! (measured: 3–4 cm of error building up as `thesis_room`'s robot passed
//! the door). A cell therefore keeps two sides, each with its own line:
//! hits seen from behind one side's line go to the other, and a hit matches
//! only a line it faces. A wall of no thickness, seen from both sides,
//! gets the same line on both.

use crate::error::{check_finite, EstimationError};

/// Points a cell takes before it stops changing.
pub const FULL: f64 = 20.0;

/// Sums of the points of one side of a cell.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: f64,
    x: f64,
    y: f64,
    xx: f64,
    xy: f64,
    yy: f64,
    /// Sums of the unit vectors from the hits towards the sensor.
    vx: f64,
    vy: f64,
}

/// A surface patch: a point on it and its unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Patch {
    /// Mean of the cell's points, world metres.
    pub mean: [f64; 2],
    /// Unit normal of the fitted line, on the side the cell's hits were
    /// seen from.
    pub normal: [f64; 2],
}

/// The map.
#[derive(Debug, Clone)]
pub struct NdtMap {
    origin: [f64; 2],
    cell: f64,
    /// `1 / cell` when that is exact (a cell of a power of two metres, as
    /// the matcher's 0.125, 0.25 and 0.5 m): a cell's index then takes a
    /// multiplication, with the same result, instead of a division.
    exact_inverse: Option<f64>,
    cols: usize,
    rows: usize,
    /// Per cell, the sums of its two sides: the hits seen from one side of
    /// its surface and those seen from the other.
    sums: Vec<[Sums; 2]>,
    /// Per cell, the lines fitted to its sides, refitted whenever a point
    /// joins (at most [`FULL`] times); apart from the sums, so that
    /// matching reads only these.
    lines: Vec<[Option<Patch>; 2]>,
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
        let mantissa = cell.to_bits() & ((1u64 << 52) - 1);
        Ok(NdtMap {
            origin,
            cell,
            exact_inverse: (mantissa == 0).then(|| 1.0 / cell),
            cols,
            rows,
            sums: vec![[Sums::default(); 2]; cols * rows],
            lines: vec![[None; 2]; cols * rows],
        })
    }

    /// Cell side, metres.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    fn index(&self, p: [f64; 2]) -> Option<usize> {
        let (fx, fy) = match self.exact_inverse {
            Some(inverse) => (
                (p[0] - self.origin[0]) * inverse,
                (p[1] - self.origin[1]) * inverse,
            ),
            None => (
                (p[0] - self.origin[0]) / self.cell,
                (p[1] - self.origin[1]) / self.cell,
            ),
        };
        // Truncation is the floor for these non-negative values (and NaN
        // fails the test). Through i64, whose conversion is one instruction
        // where x86-64 has none for an unsigned one: the same cell, as a
        // value too large for either saturates past every column.
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (cx, cy) = (fx as i64 as usize, fy as i64 as usize);
        (cx < self.cols && cy < self.rows).then(|| cy * self.cols + cx)
    }

    /// Adds a hit point `p` seen from `sensor` (world metres) to the side
    /// of its cell that it belongs to, unless that side already holds
    /// [`FULL`] points: a cell keeps the points of its first sightings,
    /// made from poses closer to the start, rather than drift with later
    /// ones.
    pub fn add(&mut self, p: [f64; 2], sensor: [f64; 2]) {
        let Some(view) = unit(sensor[0] - p[0], sensor[1] - p[1]) else {
            return;
        };
        let Some(i) = self.index(p) else {
            return;
        };
        let Some(k) = (0..2).find(|&k| takes(self.lines[i][k], view)) else {
            return;
        };
        let s = &mut self.sums[i][k];
        if s.n >= FULL {
            return;
        }
        s.n += 1.0;
        s.vx += view[0];
        s.vy += view[1];
        s.x += p[0];
        s.y += p[1];
        s.xx += p[0] * p[0];
        s.xy += p[0] * p[1];
        s.yy += p[1] * p[1];
        self.lines[i][k] = fit(s);
    }

    /// The line patch, of the cell containing `p`, that a hit at `p` seen
    /// from `sensor` (world metres) belongs to: of the cell's sides with at
    /// least 4 points lying along a line (the spread across it below a
    /// fifth of the spread along it) and the sensor not behind it, the one
    /// that faces the sensor most squarely.
    pub fn patch(&self, p: [f64; 2], sensor: [f64; 2]) -> Option<Patch> {
        // Unnormalised: only the sign and the order of the cosines matter.
        let view = [sensor[0] - p[0], sensor[1] - p[1]];
        let mut best: Option<(f64, Patch)> = None;
        for line in self.lines[self.index(p)?].iter().flatten() {
            let facing = line.facing(view);
            if facing > 0.0 && best.is_none_or(|(most, _)| facing >= most) {
                best = Some((facing, *line));
            }
        }
        best.map(|(_, line)| line)
    }
}

/// Whether a hit seen along the unit vector `view` (hit to sensor) belongs
/// to the side of a cell whose line is `line`: the side has no line yet, or
/// its line does not have the sensor behind it. (Sending hits to the other
/// side by their direction before there is a line split noisy lines seen
/// from far apart: the synthetic test's RMS 0.03 → 0.26 m.)
fn takes(line: Option<Patch>, view: [f64; 2]) -> bool {
    line.is_none_or(|patch| patch.facing(view) > 0.0)
}

impl Patch {
    /// The cosine between the normal and `view`, the unit vector from a hit
    /// towards the sensor that saw it: 1 seen square on from the front, 0
    /// grazing, −1 from behind (scaled by `view`'s length if not a unit).
    pub fn facing(&self, view: [f64; 2]) -> f64 {
        self.normal[0] * view[0] + self.normal[1] * view[1]
    }
}

/// The unit vector along `(x, y)`, `None` for a zero or non-finite one.
fn unit(x: f64, y: f64) -> Option<[f64; 2]> {
    let len = libm::hypot(x, y);
    (len > 0.0 && len.is_finite()).then(|| [x / len, y / len])
}

/// The line fitted to the points of a cell's side (see [`NdtMap::patch`]), its normal
/// turned towards where they were seen from.
fn fit(s: &Sums) -> Option<Patch> {
    if s.n < 4.0 {
        return None;
    }
    let m = [s.x / s.n, s.y / s.n];
    let [nx, ny] = line_normal(
        s.xx / s.n - m[0] * m[0],
        s.xy / s.n - m[0] * m[1],
        s.yy / s.n - m[1] * m[1],
    )?;
    let side = if nx * s.vx + ny * s.vy < 0.0 {
        -1.0
    } else {
        1.0
    };
    Some(Patch {
        mean: m,
        normal: [side * nx, side * ny],
    })
}

/// The unit normal (either sign) of points whose covariance is `sxx`,
/// `sxy`, `syy` (m²), if they lie along a line: the spread across it below
/// a fifth of the spread along it.
pub(crate) fn line_normal(sxx: f64, sxy: f64, syy: f64) -> Option<[f64; 2]> {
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
    unit(nx, ny)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A power-of-two cell's index by the exact inverse is the division's.
    #[test]
    fn cells_of_a_power_of_two_index_as_by_division() {
        for cell in [0.125, 0.25, 0.5, 1.0] {
            let m = NdtMap::new([-3.3, 1.7], [8.0, 8.0], cell).unwrap();
            assert!(m.exact_inverse.is_some());
            for k in 0..20_000 {
                let p = [
                    -3.3 + 8.0 * (k as f64 * 0.618_034).fract(),
                    1.7 + k as f64 * 4e-4,
                ];
                let fx = (p[0] - m.origin[0]) / cell;
                let fy = (p[1] - m.origin[1]) / cell;
                let by_division = (fx >= 0.0 && fy >= 0.0)
                    .then_some((fx as usize, fy as usize))
                    .filter(|&(cx, cy)| cx < m.cols && cy < m.rows)
                    .map(|(cx, cy)| cy * m.cols + cx);
                assert_eq!(m.index(p), by_division, "cell {cell}, point {p:?}");
            }
        }
        assert!(NdtMap::new([0.0, 0.0], [1.0, 1.0], 0.3)
            .unwrap()
            .exact_inverse
            .is_none());
    }

    #[test]
    fn a_line_of_points_gives_its_normal_and_a_blob_gives_none() {
        let mut m = NdtMap::new([0.0, 0.0], [2.0, 2.0], 0.5).unwrap();
        let above = [0.0, 1.5];
        for i in 0..10 {
            let t = i as f64 * 0.04;
            m.add([0.55 + t, 0.6 + 0.5 * t], above);
        }
        let p = m.patch([0.7, 0.7], above).unwrap();
        let expected = [-0.5 / libm::hypot(1.0, 0.5), 1.0 / libm::hypot(1.0, 0.5)];
        let dot = p.normal[0] * expected[0] + p.normal[1] * expected[1];
        assert!((dot - 1.0).abs() < 1e-9, "towards the sensor: {p:?}");
        for (x, y) in [(1.6, 1.6), (1.9, 1.6), (1.6, 1.9), (1.9, 1.9), (1.75, 1.75)] {
            m.add([x, y], above);
        }
        assert!(m.patch([1.7, 1.7], above).is_none());
        assert!(
            m.patch([5.0, 5.0], above).is_none()
                && NdtMap::new([0.0; 2], [1e9, 1e9], 0.01).is_err()
        );
    }

    #[test]
    fn the_two_faces_of_a_thin_wall_keep_their_own_lines() {
        let mut m = NdtMap::new([0.0, 0.0], [2.0, 2.0], 0.5).unwrap();
        // A wall 0.1 m thick along y: its faces at x = 0.55 and 0.65 share
        // the cell [0.5, 1.0) × [0.5, 1.0).
        let (west, east) = ([-1.0, 0.75], [2.5, 0.75]);
        for i in 0..8 {
            m.add([0.55, 0.55 + 0.05 * i as f64], west);
        }
        let near = m.patch([0.6, 0.7], west).unwrap();
        assert!(near.facing([-1.0, 0.0]) == 1.0 && near.facing([1.0, 0.0]) == -1.0);
        assert!(
            m.patch([0.65, 0.7], east).is_none(),
            "the far face is not seen yet"
        );
        for i in 0..8 {
            m.add([0.65, 0.57 + 0.05 * i as f64], east);
        }
        assert_eq!(
            m.patch([0.6, 0.7], west),
            Some(near),
            "the west face is left alone"
        );
        let far = m.patch([0.65, 0.7], east).unwrap();
        assert!(
            (far.mean[0] - 0.65).abs() < 1e-9 && far.normal == [1.0, 0.0],
            "{far:?}"
        );
        assert_eq!(near.normal, [-1.0, 0.0]);
    }
}
