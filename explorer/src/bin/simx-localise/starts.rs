//! Random start poses: uniform over the free space reachable from the
//! scene's own start, at least a clearance from every surface, uniform in
//! heading; drawn from a seeded ChaCha8 generator, so a seed gives the same
//! poses on every machine.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use simx_scenes::{GroundTruth, Pose2};

/// Draws per pose before giving up (a scene with almost no room that clear).
const TRIES_PER_POSE: usize = 10_000;

/// `n` start poses in the `reachable` cells of `truth`, each at least
/// `clearance` metres from every obstacle; an error if the scene has no
/// such room.
pub fn sample_starts(
    truth: &GroundTruth,
    reachable: &[bool],
    clearance: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> anyhow::Result<Vec<Pose2>> {
    let spec = truth.spec;
    let cells: Vec<usize> = (0..spec.len()).filter(|&i| reachable[i]).collect();
    if cells.is_empty() {
        anyhow::bail!("the scene's start is not in a free cell of the map");
    }
    let side = spec.cell_size();
    let mut starts = Vec::with_capacity(n);
    let mut tries = 0;
    while starts.len() < n {
        tries += 1;
        if tries > TRIES_PER_POSE * n {
            anyhow::bail!(
                "found {} of {n} start poses with {clearance} m of clearance in {} tries: the scene has too little room that clear",
                starts.len(),
                tries - 1
            );
        }
        let i = cells[rng.random_range(0..cells.len())];
        let c = spec.cell_center(i % spec.cols, i / spec.cols);
        let p = [
            c[0] + side * (rng.random::<f64>() - 0.5),
            c[1] + side * (rng.random::<f64>() - 0.5),
        ];
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        if truth.clearance(p) >= clearance {
            starts.push(Pose2 {
                x: p[0],
                y: p[1],
                yaw,
            });
        }
    }
    Ok(starts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::known_map::shipped;
    use rand::SeedableRng;

    #[test]
    fn starts_keep_their_clearance_and_stay_reachable() {
        for name in ["thesis_room", "trs_house"] {
            let (truth, reach) = shipped(name);
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            let starts = sample_starts(&truth, &reach, 0.6, 200, &mut rng).unwrap();
            assert_eq!(starts.len(), 200);
            for s in &starts {
                assert!(truth.clearance([s.x, s.y]) >= 0.6, "{name}: {s:?}");
                let (c, r) = truth.spec.cell_of([s.x, s.y]).unwrap();
                assert!(reach[truth.spec.index(c, r)], "{name}: {s:?}");
                assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&s.yaw));
            }
            // Spread over the building, not bunched.
            let xs: Vec<f64> = starts.iter().map(|s| s.x).collect();
            let span = xs.iter().copied().fold(f64::MIN, f64::max)
                - xs.iter().copied().fold(f64::MAX, f64::min);
            assert!(span > 5.0, "{name}: x span {span}");
        }
    }

    #[test]
    fn a_seed_gives_the_same_starts_and_too_much_clearance_is_an_error() {
        let (truth, reach) = shipped("thesis_room");
        let draw = |seed| {
            sample_starts(&truth, &reach, 0.6, 5, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap()
        };
        assert_eq!(draw(9), draw(9));
        assert_ne!(draw(9), draw(10));
        let e =
            sample_starts(&truth, &reach, 5.0, 1, &mut ChaCha8Rng::seed_from_u64(1)).unwrap_err();
        assert!(e.to_string().contains("too little room"), "{e}");
    }
}
