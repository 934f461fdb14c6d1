//! How good a map is against the scene's ground truth.

use simx_scenes::{GridSpec, GroundTruth, Scene};

use crate::mapping::{Cell, OccupancyGrid};

/// Share of `reachable` cells the map marks free.
pub fn coverage(map: &OccupancyGrid, reachable: &[bool]) -> f64 {
    // Sums of 0s and 1s rather than filtered counts: the compiler turns
    // them into vector code, and the explorer scores every 20 steps.
    let total: usize = reachable.iter().map(|&r| usize::from(r)).sum();
    if total == 0 {
        return 0.0;
    }
    let covered: usize = map
        .cells()
        .iter()
        .zip(reachable)
        .map(|(&c, &r)| usize::from(r & (c == Cell::Free)))
        .sum();
    covered as f64 / total as f64
}

/// Share of the map's known cells, farther than 0.1 m from every obstacle
/// boundary (by their centre), that disagree with the ground truth.
pub fn map_error(map: &OccupancyGrid, truth: &GroundTruth) -> f64 {
    let spec = map.spec;
    let (mut known, mut wrong) = (0usize, 0usize);
    for r in 0..spec.rows {
        for c in 0..spec.cols {
            let cell = map.get(c, r);
            if cell == Cell::Unknown {
                continue;
            }
            let p = spec.cell_center(c, r);
            if truth.distance_to_boundary(p) < 0.1 {
                continue;
            }
            known += 1;
            let occupied =
                truth.spec == spec && truth.occupied[spec.index(c, r)] || truth.clearance(p) <= 0.0;
            if occupied != (cell == Cell::Occupied) {
                wrong += 1;
            }
        }
    }
    if known == 0 {
        0.0
    } else {
        wrong as f64 / known as f64
    }
}

/// Ground truth and reachable free cells of `scene` for robot `robot` on `spec`.
pub fn ground_truth(
    scene: &Scene,
    robot: &str,
    spec: GridSpec,
) -> Option<(GroundTruth, Vec<bool>)> {
    let r = scene.robots.iter().find(|r| r.name == robot)?;
    let truth = GroundTruth::rasterise(scene, spec);
    let reach = truth.reachable_free([r.start.x, r.start.y]);
    Some((truth, reach))
}

/// Sim time at which the coverage curve first reaches `level`.
pub fn time_to(curve: &[(f64, f64)], level: f64) -> Option<f64> {
    curve.iter().find(|(_, c)| *c >= level).map(|(t, _)| *t)
}
