//! D*'s open list: the states to process, smallest key first, ties by cell
//! index, with stale entries left in place and skipped by the caller.
//!
//! Keys are never negative, so a key's IEEE-754 bits order as the key does
//! (`f64::total_cmp` and `u64` comparison agree on `[0, ∞]`): entries
//! compare as plain integers, packed into one `u128` each. Infinite keys (obstacles, and cells that
//! cannot reach the goal) always come after every finite one, and among
//! themselves in cell order, so they wait in a bit set rather than the
//! heap. The heap then holds only the wavefront, a few hundred entries
//! rather than the whole grid, and the order of processing is exactly that
//! of one heap of `(key, cell)`.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// An entry: its key, its cell index, and the cell's version when pushed.
pub(super) type Popped = (f64, usize, u32);

/// The open list of a grid of `n` cells.
#[derive(Debug, Clone)]
pub(super) struct OpenList {
    finite: BinaryHeap<Reverse<u128>>,
    infinite: InfiniteSet,
}

impl OpenList {
    /// An empty list for cells `0..n`.
    pub(super) fn new(n: usize) -> OpenList {
        OpenList {
            finite: BinaryHeap::new(),
            infinite: InfiniteSet::new(n),
        }
    }

    /// Add an entry with key `k ≥ 0` (∞ allowed) for cell `x`.
    pub(super) fn push(&mut self, k: f64, x: usize, version: u32) {
        debug_assert!(k >= 0.0, "D* keys are never negative");
        if k.is_finite() {
            self.finite.push(Reverse(pack(k, x, version)));
        } else {
            self.infinite.insert(x, version);
        }
    }

    /// The smallest entry, without removing it.
    pub(super) fn peek(&mut self) -> Option<Popped> {
        match self.finite.peek() {
            Some(&Reverse(e)) => Some(unpack(e)),
            None => self.infinite.first().map(|(x, v)| (f64::INFINITY, x, v)),
        }
    }

    /// Remove and return the smallest entry.
    pub(super) fn pop(&mut self) -> Option<Popped> {
        match self.finite.pop() {
            Some(Reverse(e)) => Some(unpack(e)),
            None => {
                let (x, v) = self.infinite.first()?;
                self.infinite.remove(x);
                Some((f64::INFINITY, x, v))
            }
        }
    }

    /// Remove every entry.
    pub(super) fn clear(&mut self) {
        self.finite.clear();
        self.infinite.clear();
    }
}

/// One integer that orders as `(key, cell, version)` does: the key's bits,
/// then the cell (under [`crate::grid::MAX_CELLS`]), then the version.
fn pack(k: f64, x: usize, version: u32) -> u128 {
    debug_assert!(x <= crate::grid::MAX_CELLS);
    (u128::from(k.to_bits()) << 64) | ((x as u128) << 32) | u128::from(version)
}

/// The entry [`pack`] packed.
fn unpack(e: u128) -> Popped {
    (
        f64::from_bits((e >> 64) as u64),
        ((e >> 32) as u32) as usize,
        e as u32,
    )
}

/// The cells with an infinite key, as a bit set with the version of each
/// cell's latest push. A cell pushed twice keeps only its latest version:
/// the earlier entry was stale, and one heap would have skipped it.
#[derive(Debug, Clone)]
struct InfiniteSet {
    words: Vec<u64>,
    version: Vec<u32>,
    /// No word before this one has a bit set.
    first_word: usize,
}

impl InfiniteSet {
    fn new(n: usize) -> InfiniteSet {
        InfiniteSet {
            words: vec![0; n.div_ceil(64)],
            version: vec![0; n],
            first_word: n.div_ceil(64),
        }
    }

    fn insert(&mut self, x: usize, version: u32) {
        self.words[x / 64] |= 1 << (x % 64);
        self.version[x] = version;
        self.first_word = self.first_word.min(x / 64);
    }

    /// The smallest cell in the set and its version.
    fn first(&mut self) -> Option<(usize, u32)> {
        while let Some(&w) = self.words.get(self.first_word) {
            if w != 0 {
                let x = self.first_word * 64 + w.trailing_zeros() as usize;
                return Some((x, self.version[x]));
            }
            self.first_word += 1;
        }
        None
    }

    fn remove(&mut self, x: usize) {
        self.words[x / 64] &= !(1 << (x % 64));
    }

    fn clear(&mut self) {
        self.words.fill(0);
        self.first_word = self.words.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dxform::Entry;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The next live entry (the latest push of its cell) of `list`, as D*
    /// reads it: stale entries are popped and skipped.
    fn next_live(
        mut pop: impl FnMut() -> Option<Popped>,
        latest: &mut [u32],
    ) -> Option<(f64, usize)> {
        while let Some((k, x, v)) = pop() {
            if latest[x] == v {
                latest[x] = u32::MAX;
                return Some((k, x));
            }
        }
        None
    }

    #[test]
    fn pops_in_the_order_of_one_heap_of_key_and_cell() {
        const CELLS: usize = 300;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut one_heap: BinaryHeap<(Entry, u32)> = BinaryHeap::new();
        let mut open = OpenList::new(CELLS);
        let (mut latest_one, mut latest_open) = (vec![u32::MAX; CELLS], vec![u32::MAX; CELLS]);
        let mut pushes = vec![0_u32; CELLS];
        for step in 0..5000 {
            // Phases that fill the list and phases that drain it.
            if rng.random_bool(if step % 400 < 200 { 0.7 } else { 0.3 }) {
                let k = match rng.random_range(0..5) {
                    0 => f64::INFINITY,
                    1 => 0.0,
                    _ => {
                        rng.random_range(0..50) as f64 * 0.5
                            + std::f64::consts::SQRT_2 * rng.random_range(0..3) as f64
                    }
                };
                let x = rng.random_range(0..CELLS);
                pushes[x] += 1;
                let v = pushes[x];
                (latest_one[x], latest_open[x]) = (v, v);
                one_heap.push((Entry(k, x), v));
                open.push(k, x, v);
            } else {
                let want = next_live(
                    || one_heap.pop().map(|(Entry(k, x), v)| (k, x, v)),
                    &mut latest_one,
                );
                let peeked = open.peek();
                let got = next_live(|| open.pop(), &mut latest_open);
                assert_eq!(got, want);
                assert!(peeked.is_some() || got.is_none());
            }
        }
        open.clear();
        assert!(open.pop().is_none());
    }
}
