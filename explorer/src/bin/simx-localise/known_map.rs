//! The map the filter is given: the scene's ground truth rasterised at the
//! explorer's grid, as a map the explorer built would show it — free where
//! the laser can reach from the scene's start, occupied at the surfaces
//! that bound that space, unknown everywhere else (behind walls, inside
//! obstacles, outside the building).

use simx_estimation::likelihood::{distance_transform, MapCell, OccupancyMap};
use simx_scenes::{GridSpec, GroundTruth, Scene, Vec2};

/// The scene's ground truth at the explorer's grid, and which of its free
/// cells can be reached from `start` (world metres).
pub fn ground_truth(scene: &Scene, start: Vec2) -> (GroundTruth, Vec<bool>) {
    let truth = GroundTruth::rasterise(scene, GridSpec::thesis());
    let reachable = truth.reachable_free(start);
    (truth, reachable)
}

/// [`ground_truth`] of a shipped scene, from its first robot's start.
#[cfg(test)]
pub fn shipped(name: &str) -> (GroundTruth, Vec<bool>) {
    let scene = simx_scenes::builtin(name).unwrap();
    let s = scene.robots[0].start;
    ground_truth(&scene, [s.x, s.y])
}

/// The known map: `reachable` cells free, occupied cells that touch one
/// (8-neighbourhood) occupied, the rest unknown.
pub fn known_map(truth: &GroundTruth, reachable: &[bool]) -> OccupancyMap {
    let spec = truth.spec;
    let size = spec.size();
    let touches_reachable =
        |c: usize, r: usize| size.neighbours8((c, r)).any(|n| reachable[size.index(n)]);
    let cells = (0..spec.len())
        .map(|i| {
            let (c, r) = (i % spec.cols, i / spec.cols);
            if reachable[i] {
                MapCell::Free
            } else if truth.occupied[i] && touches_reachable(c, r) {
                MapCell::Occupied
            } else {
                MapCell::Unknown
            }
        })
        .collect();
    OccupancyMap {
        origin: spec.origin,
        resolution: spec.resolution,
        cols: spec.cols,
        rows: spec.rows,
        cells,
    }
}

/// Where the global filter's particles are drawn: the free cells of `map`
/// whose centre is at least `radius` metres from every occupied cell (the
/// robot's centre cannot be nearer a wall than its footprint's half width).
/// Unknown cells do not bound it: the map's free space is what is reachable.
pub fn particle_prior(map: &OccupancyMap, radius: f64) -> OccupancyMap {
    let far_enough = match distance_transform(map) {
        Ok(d) => d
            .iter()
            .map(|cells| cells / map.resolution >= radius)
            .collect(),
        // No occupied cell at all: nothing bounds the free space.
        Err(_) => vec![true; map.cells.len()],
    };
    let cells = map
        .cells
        .iter()
        .zip(far_enough)
        .map(|(c, ok)| match (c, ok) {
            (MapCell::Free, true) => MapCell::Free,
            (MapCell::Free, false) => MapCell::Unknown,
            (other, _) => *other,
        })
        .collect();
    OccupancyMap {
        cells,
        ..map.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_is_free_inside_walled_and_unknown_outside() {
        let (truth, reach) = shipped("thesis_room");
        let map = known_map(&truth, &reach);
        let at = |p: [f64; 2]| {
            let (c, r) = map.cell_of(p).unwrap();
            map.cells[r * map.cols + c]
        };
        assert_eq!(at([-2.5, 0.0]), MapCell::Free);
        assert_eq!(at([3.0, 0.0]), MapCell::Free, "through the door");
        assert_eq!(at([-6.0, 0.0]), MapCell::Occupied, "the outer wall");
        assert_eq!(at([-7.5, 0.0]), MapCell::Unknown, "outside");
        assert_eq!(at([3.0, 2.0]), MapCell::Unknown, "inside a basket");
        let prior = particle_prior(&map, 0.2);
        let free = |m: &OccupancyMap| m.cells.iter().filter(|c| **c == MapCell::Free).count();
        assert!(free(&prior) < free(&map) && free(&prior) > free(&map) / 2);
        let (c, r) = prior.cell_of([-5.85, 0.0]).unwrap();
        assert_eq!(
            prior.cells[r * prior.cols + c],
            MapCell::Unknown,
            "next to the wall"
        );
    }
}
