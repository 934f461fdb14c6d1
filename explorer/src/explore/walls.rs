//! The memory of laser hits: a cell a scan ever hit stays occupied.
//!
//! The thesis's update marks free every cell whose centre lies inside the
//! scan polygon, hits of earlier scans included: a later scan whose rays
//! pass beside the end of a thin wall (a door jamb, 0.1 m) or the rim of a
//! cylinder clears those cells, and a plan then grazes them. Over the 60
//! generated scenes of the README, that cost the thesis loop 15 contacts
//! (1 with the hits kept) and the grid loop most of its 37. The scene does
//! not move (hits on teammates are never mapped), so every hit is kept
//! unless `simx-explore --forget-hits` asks for the thesis's update as
//! written.

use simx_geometry::Vec2;

use crate::mapping::{Cell, OccupancyGrid};

/// The cells laser hits have marked, as the value a free fill leaves in
/// each cell: `Occupied` where a hit was, `Free` elsewhere.
#[derive(Debug, Clone, Default)]
pub(super) struct HitMemory {
    floor: Vec<Cell>,
}

impl HitMemory {
    /// Mark the cell of the hit `q` occupied in `map`, and remember it.
    pub fn mark(&mut self, map: &mut OccupancyGrid, q: Vec2) {
        let Some((c, r)) = map.spec.cell_of(q) else {
            return;
        };
        map.set_cell(c, r, Cell::Occupied);
        if self.floor.is_empty() {
            self.floor = vec![Cell::Free; map.spec.len()];
        }
        self.floor[map.spec.index(c, r)] = Cell::Occupied;
    }

    /// The thesis's free fill of `poly` in `map`, remembered hits kept
    /// occupied. Remembered cells are occupied in `map` from their first
    /// hit on and no fill frees them, so this is a free fill followed by
    /// marking every remembered hit again, at the cost of the fill alone.
    pub fn fill_free(&self, map: &mut OccupancyGrid, poly: &[Vec2]) {
        if self.floor.is_empty() {
            map.fill_polygon_free(poly);
        } else {
            map.fill_polygon_from(poly, &self.floor);
        }
    }
}

#[cfg(test)]
mod tests {
    use simx_scenes::GridSpec;

    use super::*;

    #[test]
    fn remembered_hits_survive_a_free_fill() {
        let mut map = OccupancyGrid::new(GridSpec::new([0.0, 0.0], 2.0, 2.0, 10.0));
        let mut hits = HitMemory::default();
        let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        hits.fill_free(&mut map, &square);
        assert_eq!(
            map.counts(),
            (0, 400, 0),
            "with no hit yet, a plain free fill"
        );
        hits.mark(&mut map, [1.05, 1.05]);
        hits.mark(&mut map, [1.05, 1.05]);
        hits.mark(&mut map, [9.0, 9.0]); // off the map: ignored
        hits.fill_free(&mut map, &square);
        assert_eq!(map.check([1.05, 1.05]), Some(Cell::Occupied));
        assert_eq!(map.counts(), (0, 399, 1), "one cell remembered once");
    }

    proptest::proptest! {
        /// Filling from the memory equals the thesis's free fill followed
        /// by marking every remembered hit again, for any hits and scans.
        #[test]
        fn filling_from_the_memory_is_a_free_fill_then_the_hits_again(
            scans in proptest::collection::vec(
                (
                    [0.2..3.8f64, 0.2..3.8f64],
                    proptest::collection::vec(0.1..3.0f64, 3..24),
                    proptest::collection::vec([0.0..4.0f64, 0.0..4.0f64], 0..30),
                ),
                1..6,
            ),
        ) {
            let spec = GridSpec::new([0.0, 0.0], 4.0, 4.0, 10.0);
            let (mut fast, mut plain) = (OccupancyGrid::new(spec), OccupancyGrid::new(spec));
            let mut memory = HitMemory::default();
            let mut remembered = Vec::new();
            for (centre, radii, scan_hits) in scans {
                let n = radii.len();
                let poly: Vec<Vec2> = radii
                    .iter()
                    .enumerate()
                    .map(|(k, r)| {
                        let (s, c) = libm::sincos(std::f64::consts::TAU * k as f64 / n as f64);
                        [centre[0] + r * c, centre[1] + r * s]
                    })
                    .collect();
                memory.fill_free(&mut fast, &poly);
                plain.fill_polygon_free(&poly);
                for &q in &remembered {
                    plain.set(q, Cell::Occupied);
                }
                for q in scan_hits {
                    memory.mark(&mut fast, q);
                    plain.set(q, Cell::Occupied);
                    remembered.push(q);
                }
                proptest::prop_assert_eq!(fast.digest(), plain.digest());
            }
        }
    }
}
