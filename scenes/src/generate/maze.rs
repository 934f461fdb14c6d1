//! Mazes: a square grid of cells carved by a randomised depth-first search
//! (a perfect maze), then a few walls knocked out so that it has loops.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::draft::{mm, Draft};

/// Smallest cell, metres (centre line to centre line).
pub const MIN_CELL: f64 = 1.5;

/// The open passages of an `n` × `n` maze.
struct Passages {
    n: usize,
    /// `east[r * n + c]`: (c, r) opens onto (c + 1, r).
    east: Vec<bool>,
    /// `north[r * n + c]`: (c, r) opens onto (c, r + 1).
    north: Vec<bool>,
}

/// A maze for `seed`.
pub fn maze(rng: &mut ChaCha8Rng) -> Draft {
    let cell = mm(rng.random_range(MIN_CELL..2.0));
    let n = (13.0 / cell).floor() as usize;
    let mut p = carve(rng, n);
    knock_out(rng, &mut p, n * n / 8);
    let half = mm(n as f64 * cell / 2.0);
    let mut d = Draft {
        bounds: ([-7.5, -7.5], [7.5, 7.5]),
        description: format!("A {n} x {n} maze of {cell:.2} m cells, with loops."),
        ..Draft::default()
    };
    let at = |k: usize| mm(-half + k as f64 * cell);
    for r in 0..=n {
        let closed: Vec<bool> = (0..n)
            .map(|c| r == 0 || r == n || !p.north[(r - 1) * n + c])
            .collect();
        for (a, b) in runs(&closed) {
            d.wall([at(a), at(r)], [at(b), at(r)]);
        }
    }
    for c in 0..=n {
        let closed: Vec<bool> = (0..n)
            .map(|r| c == 0 || c == n || !p.east[r * n + c - 1])
            .collect();
        for (a, b) in runs(&closed) {
            d.wall([at(c), at(a)], [at(c), at(b)]);
        }
    }
    let heading = [0.0, 0.5, 1.0, -0.5][rng.random_range(0..4u32) as usize] * std::f64::consts::PI;
    d.robot = [mm(-half + cell / 2.0), mm(-half + cell / 2.0), heading];
    d
}

/// A perfect maze: every cell reachable by exactly one path.
fn carve(rng: &mut ChaCha8Rng, n: usize) -> Passages {
    let mut p = Passages {
        n,
        east: vec![false; n * n],
        north: vec![false; n * n],
    };
    let mut seen = vec![false; n * n];
    let mut stack = vec![0usize];
    seen[0] = true;
    while let Some(&here) = stack.last() {
        let mut next: Vec<usize> = neighbours(n, here)
            .into_iter()
            .flatten()
            .filter(|&c| !seen[c])
            .collect();
        next.shuffle(rng);
        match next.first() {
            None => {
                stack.pop();
            }
            Some(&there) => {
                p.open(here, there);
                seen[there] = true;
                stack.push(there);
            }
        }
    }
    p
}

/// Open `count` more walls between neighbouring cells, chosen at random.
fn knock_out(rng: &mut ChaCha8Rng, p: &mut Passages, count: usize) {
    let n = p.n;
    for _ in 0..count {
        let here = rng.random_range(0..(n * n) as u32) as usize;
        let options: Vec<usize> = neighbours(n, here).into_iter().flatten().collect();
        let there = options[rng.random_range(0..options.len() as u32) as usize];
        p.open(here, there);
    }
}

/// The four neighbours of cell `i` (west, east, south, north) that exist.
fn neighbours(n: usize, i: usize) -> [Option<usize>; 4] {
    let (c, r) = (i % n, i / n);
    [
        (c > 0).then(|| i - 1),
        (c + 1 < n).then(|| i + 1),
        (r > 0).then(|| i - n),
        (r + 1 < n).then(|| i + n),
    ]
}

impl Passages {
    fn open(&mut self, a: usize, b: usize) {
        let (lo, hi) = (a.min(b), a.max(b));
        if hi == lo + 1 {
            self.east[lo] = true;
        } else {
            self.north[lo] = true;
        }
    }
}

/// Maximal runs of `true` as (first index, one past the last).
fn runs(closed: &[bool]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &c) in closed.iter().chain([&false]).enumerate() {
        match (c, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    out
}
