//! An occupancy map and its likelihood field (Thrun, Burgard & Fox,
//! *Probabilistic Robotics*, §6.4): the distance from every cell to the
//! nearest occupied cell (an exact Euclidean distance transform,
//! Felzenszwalb & Huttenlocher, "Distance transforms of sampled functions",
//! 2012), turned into the log-likelihood of a beam ending there.

use crate::error::EstimationError;

/// What is known of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapCell {
    /// Never observed.
    Unknown,
    /// Observed free.
    Free,
    /// Observed occupied.
    Occupied,
}

/// A grid map. Cell `(col, row)` covers `[origin + col/resolution, origin +
/// (col + 1)/resolution)` in x and the same with `row` in y; cells are
/// stored row-major from the bottom row (as the explorer's grid).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyMap {
    /// World position of the lower-left corner, metres.
    pub origin: [f64; 2],
    /// Cells per metre (the explorer's is 10).
    pub resolution: f64,
    /// Columns (along x).
    pub cols: usize,
    /// Rows (along y).
    pub rows: usize,
    /// The cells, `rows · cols` of them.
    pub cells: Vec<MapCell>,
}

impl OccupancyMap {
    /// The cell of a world point, if inside.
    pub fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let c = libm::floor((p[0] - self.origin[0]) * self.resolution);
        let r = libm::floor((p[1] - self.origin[1]) * self.resolution);
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows)
            .then_some((c as usize, r as usize))
    }

    /// The world centre of a cell.
    pub fn centre(&self, col: usize, row: usize) -> [f64; 2] {
        [
            self.origin[0] + (col as f64 + 0.5) / self.resolution,
            self.origin[1] + (row as f64 + 0.5) / self.resolution,
        ]
    }
}

/// 1-D squared Euclidean distance transform of `f` (lower envelope of
/// parabolas), into `out`.
fn edt_1d(f: &[f64], out: &mut [f64]) {
    let n = f.len();
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let mut k = 0usize;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let inter = |q: usize, p: usize| {
        ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * q as f64 - 2.0 * p as f64)
    };
    for q in 1..n {
        let mut s = inter(q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = inter(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        *o = d * d + f[v[k]];
    }
}

/// Distances in cells from every cell to the nearest occupied one.
pub fn distance_transform(map: &OccupancyMap) -> Result<Vec<f64>, EstimationError> {
    let (cols, rows) = (map.cols, map.rows);
    if cols == 0 || rows == 0 || map.cells.len() != cols * rows {
        return Err(EstimationError::BadParameter {
            what: "map cells",
            rule: "rows · cols of them, at least one",
        });
    }
    if !map.cells.contains(&MapCell::Occupied) {
        return Err(EstimationError::EmptyMap);
    }
    // A large finite value: parabola intersections stay finite.
    let big = 1e12;
    let mut d: Vec<f64> = map
        .cells
        .iter()
        .map(|c| if *c == MapCell::Occupied { 0.0 } else { big })
        .collect();
    let mut col_in = vec![0.0; rows];
    let mut col_out = vec![0.0; rows];
    for c in 0..cols {
        for r in 0..rows {
            col_in[r] = d[r * cols + c];
        }
        edt_1d(&col_in, &mut col_out);
        for r in 0..rows {
            d[r * cols + c] = col_out[r];
        }
    }
    let mut row_out = vec![0.0; cols];
    for r in 0..rows {
        edt_1d(&d[r * cols..(r + 1) * cols], &mut row_out);
        d[r * cols..(r + 1) * cols].copy_from_slice(&row_out);
    }
    Ok(d.into_iter().map(libm::sqrt).collect())
}

/// The log-likelihood of a beam ending in each cell:
/// `ln(z_hit · exp(−d²/2σ²) + z_rand)`, with d the distance to the nearest
/// occupied cell in metres.
#[derive(Debug, Clone)]
pub struct LikelihoodField {
    /// The map's geometry (its cells are not kept).
    pub map: OccupancyMap,
    log_likelihood: Vec<f64>,
    outside: f64,
}

impl LikelihoodField {
    /// The field of `map` with hit spread `sigma` (m), mixed with a uniform
    /// `z_rand` (the weight of random returns and unmapped obstacles).
    pub fn new(
        map: &OccupancyMap,
        sigma: f64,
        z_rand: f64,
    ) -> Result<LikelihoodField, EstimationError> {
        if !(sigma > 0.0 && z_rand > 0.0 && z_rand < 1.0) {
            return Err(EstimationError::BadParameter {
                what: "sigma / z_rand",
                rule: "σ > 0 and 0 < z_rand < 1",
            });
        }
        let d = distance_transform(map)?;
        let k = 1.0 / (2.0 * sigma * sigma * map.resolution * map.resolution);
        let log_likelihood = d
            .iter()
            .map(|di| libm::log((1.0 - z_rand) * libm::exp(-di * di * k) + z_rand))
            .collect();
        let geometry = OccupancyMap {
            cells: Vec::new(),
            ..map.clone()
        };
        Ok(LikelihoodField {
            map: geometry,
            log_likelihood,
            outside: libm::log(z_rand),
        })
    }

    /// The log-likelihood of a beam ending at world point `p`.
    pub fn at(&self, p: [f64; 2]) -> f64 {
        match self.map.cell_of(p) {
            Some((c, r)) => self.log_likelihood[r * self.map.cols + c],
            None => self.outside,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_are_exact_euclidean() {
        let (cols, rows) = (9, 7);
        let mut cells = vec![MapCell::Free; cols * rows];
        cells[2 * cols + 3] = MapCell::Occupied;
        cells[6 * cols + 8] = MapCell::Occupied;
        let map = OccupancyMap {
            origin: [0.0, 0.0],
            resolution: 10.0,
            cols,
            rows,
            cells,
        };
        let d = distance_transform(&map).unwrap();
        for r in 0..rows {
            for c in 0..cols {
                let a = libm::hypot(c as f64 - 3.0, r as f64 - 2.0);
                let b = libm::hypot(c as f64 - 8.0, r as f64 - 6.0);
                assert!((d[r * cols + c] - a.min(b)).abs() < 1e-9, "({c}, {r})");
            }
        }
        let empty = OccupancyMap {
            cells: vec![MapCell::Free; cols * rows],
            ..map
        };
        assert_eq!(distance_transform(&empty), Err(EstimationError::EmptyMap));
    }
}
