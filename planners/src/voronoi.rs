//! A Voronoi roadmap (RVC2 §5.2): the free space thinned to a one-cell-wide
//! skeleton (MVTB `ithin`: hit-or-miss templates in four rotations,
//! removed until nothing changes), which approximates the generalised
//! Voronoi diagram, the cells farthest from obstacles; a clearance map (the
//! 1/√2 chamfer distance to the nearest obstacle, two passes); and a
//! shortest-path search on the skeleton.
//!
//! A path runs from the start through free space to the nearest skeleton
//! cell, along the skeleton (8-connected, moves of 1 and √2), and from the
//! skeleton to the goal. Cells outside the grid count as obstacles, so the
//! grid's border is a wall, as RVC makes it before thinning.

use std::collections::BinaryHeap;

use crate::dxform::{Entry, EIGHT_MOVES, ROOT2};
use crate::grid::{Cell, Grid};
use crate::PlanError;

/// A thinning template, rows from +y (top) to −y: 1 = free, 0 = obstacle,
/// 2 = either.
type Template = [[u8; 3]; 3];

/// MVTB `ithin`'s two templates.
const TEMPLATES: [Template; 2] = [
    [[0, 0, 0], [2, 1, 2], [1, 1, 1]],
    [[2, 0, 0], [1, 1, 0], [2, 1, 2]],
];

fn rotate(t: &Template) -> Template {
    let mut r = [[0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = t[2 - j][i];
        }
    }
    r
}

/// A skeleton of the free space with its clearance map.
///
/// ```
/// use simx_planners::{Grid, VoronoiRoadmap};
/// // A 21 × 9 room with a pillar in the middle.
/// let occupied: Vec<bool> = (0..21 * 9)
///     .map(|i| (9..12).contains(&(i % 21)) && (3..6).contains(&(i / 21)))
///     .collect();
/// let grid = Grid::from_cells(21, 9, occupied).unwrap();
/// let roadmap = VoronoiRoadmap::new(&grid);
/// let path = roadmap.path((1, 4), (19, 4)).unwrap();
/// assert_eq!((path[0], *path.last().unwrap()), ((1, 4), (19, 4)));
/// assert!(path.iter().all(|c| !grid.occupied()[grid.index(*c)]));
/// ```
#[derive(Debug, Clone)]
pub struct VoronoiRoadmap {
    grid: Grid,
    skeleton: Vec<bool>,
    clearance: Vec<f64>,
}

impl VoronoiRoadmap {
    /// Thin the free space of `grid` and compute its clearance.
    pub fn new(grid: &Grid) -> VoronoiRoadmap {
        VoronoiRoadmap {
            skeleton: thin(grid),
            clearance: clearance(grid),
            grid: grid.clone(),
        }
    }

    /// True for skeleton (roadmap) cells, row-major.
    pub fn skeleton(&self) -> &[bool] {
        &self.skeleton
    }

    /// Distance of a free cell to the nearest obstacle, in cells (0 on an
    /// obstacle, NaN outside the grid).
    pub fn clearance(&self, cell: Cell) -> f64 {
        if cell.0 >= self.grid.cols() || cell.1 >= self.grid.rows() {
            return f64::NAN;
        }
        self.clearance[self.grid.index(cell)]
    }

    /// The shortest path from `start` to the skeleton, along it, and off it
    /// to `goal`.
    pub fn path(&self, start: Cell, goal: Cell) -> Result<Vec<Cell>, PlanError> {
        let g = &self.grid;
        let s = g.index(g.free_cell(start, "start")?);
        let t = g.index(g.free_cell(goal, "goal")?);
        let free = |i: usize| !g.occupied()[i];
        let on_road = |i: usize| self.skeleton[i];
        let entry = search(g, s, free, on_road).ok_or(PlanError::NoPath)?;
        let exit = search(g, t, free, on_road).ok_or(PlanError::NoPath)?;
        let road = search(g, *entry.last().expect("entry"), on_road, |i| {
            i == *exit.last().expect("exit")
        })
        .ok_or(PlanError::NoPath)?;
        let mut cells: Vec<usize> = entry;
        cells.extend(&road[1..]);
        cells.extend(exit.iter().rev().skip(1));
        Ok(cells.into_iter().map(|i| g.cell(i)).collect())
    }
}

/// Dijkstra from `from` through cells where `passable` holds, to the first
/// cell where `stop` holds: the cells from `from` to it.
fn search(
    g: &Grid,
    from: usize,
    passable: impl Fn(usize) -> bool,
    stop: impl Fn(usize) -> bool,
) -> Option<Vec<usize>> {
    let mut dist = vec![f64::INFINITY; g.len()];
    let mut parent = vec![usize::MAX; g.len()];
    let mut heap = BinaryHeap::new();
    dist[from] = 0.0;
    heap.push(Entry(0.0, from));
    let cols = g.cols() as i64;
    while let Some(Entry(d, i)) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        if stop(i) {
            let mut path = vec![i];
            while *path.last()? != from {
                path.push(parent[*path.last()?]);
            }
            path.reverse();
            return Some(path);
        }
        let (c, r) = ((i as i64) % cols, (i as i64) / cols);
        for (dc, dr, w) in EIGHT_MOVES {
            if !g.contains(c + dc, r + dr) {
                continue;
            }
            let j = ((r + dr) * cols + c + dc) as usize;
            if passable(j) && d + w < dist[j] {
                dist[j] = d + w;
                parent[j] = i;
                heap.push(Entry(d + w, j));
            }
        }
    }
    None
}

/// Thinning of the free space: each pass removes, for each of four
/// rotations, the cells matching template A and then those matching B
/// (matches found on the whole image before removal), until a pass removes
/// nothing.
fn thin(grid: &Grid) -> Vec<bool> {
    let mut templates = Vec::with_capacity(8);
    let mut pair = TEMPLATES;
    for _ in 0..4 {
        templates.extend(pair);
        pair = [rotate(&pair[0]), rotate(&pair[1])];
    }
    let mut image: Vec<bool> = grid.occupied().iter().map(|o| !o).collect();
    let (cols, rows) = (grid.cols() as i64, grid.rows() as i64);
    let at = |im: &[bool], c: i64, r: i64| {
        c >= 0 && r >= 0 && c < cols && r < rows && im[(r * cols + c) as usize]
    };
    loop {
        let mut changed = false;
        for t in &templates {
            let matches: Vec<usize> = (0..image.len())
                .filter(|&i| {
                    let (c, r) = ((i as i64) % cols, (i as i64) / cols);
                    image[i]
                        && (0..3).all(|ti| {
                            (0..3).all(|tj| {
                                let want = t[ti][tj];
                                want == 2
                                    || (want == 1)
                                        == at(&image, c + tj as i64 - 1, r + 1 - ti as i64)
                            })
                        })
                })
                .collect();
            changed |= !matches.is_empty();
            for i in matches {
                image[i] = false;
            }
        }
        if !changed {
            return image;
        }
    }
}

/// Two-pass 1/√2 chamfer distance of every cell to the nearest obstacle
/// (cells outside the grid count as obstacles).
fn clearance(grid: &Grid) -> Vec<f64> {
    let (cols, rows) = (grid.cols() as i64, grid.rows() as i64);
    let mut d: Vec<f64> = grid
        .occupied()
        .iter()
        .map(|o| if *o { 0.0 } else { f64::INFINITY })
        .collect();
    let get = |d: &[f64], c: i64, r: i64| {
        if c < 0 || r < 0 || c >= cols || r >= rows {
            0.0
        } else {
            d[(r * cols + c) as usize]
        }
    };
    let forward = [(-1, -1, ROOT2), (0, -1, 1.0), (1, -1, ROOT2), (-1, 0, 1.0)];
    let backward = [(1, 1, ROOT2), (0, 1, 1.0), (-1, 1, ROOT2), (1, 0, 1.0)];
    for r in 0..rows {
        for c in 0..cols {
            let best = forward
                .iter()
                .map(|&(dc, dr, w)| get(&d, c + dc, r + dr) + w)
                .fold(d[(r * cols + c) as usize], f64::min);
            d[(r * cols + c) as usize] = best;
        }
    }
    for r in (0..rows).rev() {
        for c in (0..cols).rev() {
            let best = backward
                .iter()
                .map(|&(dc, dr, w)| get(&d, c + dc, r + dr) + w)
                .fold(d[(r * cols + c) as usize], f64::min);
            d[(r * cols + c) as usize] = best;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_corridor_thins_to_its_centre_line() {
        // 15 × 5 free corridor (the border is a wall): the skeleton is row 2.
        let g = Grid::from_cells(15, 5, vec![false; 75]).unwrap();
        let v = VoronoiRoadmap::new(&g);
        for c in 3..12 {
            assert!(v.skeleton()[g.index((c, 2))], "({c}, 2)");
            assert!(!v.skeleton()[g.index((c, 0))] && !v.skeleton()[g.index((c, 4))]);
        }
        assert_eq!(v.clearance((7, 2)), 3.0);
        assert_eq!(v.clearance((7, 0)), 1.0);
    }

    #[test]
    fn skeleton_cells_are_free_and_connected_around_a_pillar() {
        let occupied: Vec<bool> = (0..25 * 15)
            .map(|i| (10..15).contains(&(i % 25)) && (5..10).contains(&(i / 25)))
            .collect();
        let g = Grid::from_cells(25, 15, occupied).unwrap();
        let v = VoronoiRoadmap::new(&g);
        assert!(v
            .skeleton()
            .iter()
            .zip(g.occupied())
            .all(|(s, o)| !(*s && *o)));
        let p = v.path((1, 1), (23, 13)).unwrap();
        for w in p.windows(2) {
            assert!(w[0].0.abs_diff(w[1].0) <= 1 && w[0].1.abs_diff(w[1].1) <= 1);
        }
        assert!(p.iter().any(|c| v.skeleton()[g.index(*c)]));
    }

    #[test]
    fn separated_regions_have_no_path() {
        let occupied: Vec<bool> = (0..100).map(|i| i % 10 == 5).collect();
        let g = Grid::from_cells(10, 10, occupied).unwrap();
        assert_eq!(
            VoronoiRoadmap::new(&g).path((1, 1), (8, 8)),
            Err(PlanError::NoPath)
        );
    }
}
