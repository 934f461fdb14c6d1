//! Seeded placement of extra robots in a scene's free space (for benchmarks
//! and crowd experiments).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::SceneError;
use crate::model::{Pose2, RobotModel, RobotSpec, Scene};

/// Spacing of the candidate lattice, metres: a youBot's bounding disc
/// (radius 0.353 m) plus a 0.05 m gap on each side fits twice in it.
const LATTICE_SPACING: f64 = 0.81;

/// Most points of the candidate lattice.
const MAX_CANDIDATES: usize = 1 << 20;

/// Clearance kept between a placed robot's bounding disc and any obstacle, metres.
const OBSTACLE_GAP: f64 = 0.05;

impl Scene {
    /// A copy of the scene with youBots added until it has `total` robots.
    ///
    /// New robots are named as V-REP names copies (`youBot#0`, `youBot#1`, …,
    /// skipping names in use). Their positions are points of a 0.81 m lattice
    /// (wider in huge worlds) over the bounds whose footprint disc keeps 5 cm
    /// from every obstacle and robot, taken in an order shuffled by `seed`;
    /// their yaws are seeded too.
    /// The same scene, `total` and `seed` always give the same robots. The
    /// added robots are appended to [`Scene::source`] too, so a record of
    /// the result replays; asking for fewer robots than the scene has drops
    /// the last ones from `robots` only (such a scene does not replay).
    pub fn with_robots(&self, total: usize, seed: u64) -> Result<Scene, SceneError> {
        let mut scene = self.clone();
        if total <= scene.robots.len() {
            scene.robots.truncate(total);
            return Ok(scene);
        }
        let model = RobotModel::YouBot;
        let radius = model.footprint_radius();
        // Salted, so that a caller drawing from a ChaCha8 generator seeded
        // with the same `seed` gets another stream than the placement.
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_0000_0B07);
        let mut candidates = Vec::new();
        let (min, max) = (scene.bounds.min, scene.bounds.max);
        // Wider spacing in worlds so large that the lattice would pass MAX_CANDIDATES points.
        let area = (max[0] - min[0]) * (max[1] - min[1]);
        let spacing = LATTICE_SPACING.max((area / MAX_CANDIDATES as f64).sqrt());
        let mut y = min[1] + radius + OBSTACLE_GAP;
        while y <= max[1] - radius - OBSTACLE_GAP {
            let mut x = min[0] + radius + OBSTACLE_GAP;
            while x <= max[0] - radius - OBSTACLE_GAP {
                candidates.push([x, y]);
                x += spacing;
            }
            y += spacing;
        }
        candidates.shuffle(&mut rng);
        let mut copy_index = 0usize;
        for p in candidates {
            if scene.robots.len() == total {
                break;
            }
            let clear_of_obstacles = scene
                .shapes()
                .all(|s| s.signed_distance(p) > radius + OBSTACLE_GAP);
            let clear_of_robots = scene.robots.iter().all(|r| {
                let other = r.model.footprint_radius();
                libm::hypot(r.start.x - p[0], r.start.y - p[1]) > radius + other + OBSTACLE_GAP
            });
            if !(clear_of_obstacles && clear_of_robots) {
                continue;
            }
            let name = loop {
                let n = format!("youBot#{copy_index}");
                copy_index += 1;
                if scene.robot_index(&n).is_none() && !scene.robots.iter().any(|r| r.name == n) {
                    break n;
                }
            };
            let yaw = rng.random::<f64>() * std::f64::consts::TAU - std::f64::consts::PI;
            // Keep the TOML source in step, so that records of this scene replay.
            scene.source.push_str(&format!(
                "\n[[robot]]\nmodel = \"youbot\"\nname = \"{name}\"\npose = [{:?}, {:?}, {:?}]\n",
                p[0], p[1], yaw
            ));
            scene.robots.push(RobotSpec {
                model,
                name,
                start: Pose2 {
                    x: p[0],
                    y: p[1],
                    yaw,
                },
            });
        }
        if scene.robots.len() < total {
            return Err(SceneError::Crowded {
                scene: scene.name.clone(),
                requested: total,
                fits: scene.robots.len(),
            });
        }
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use crate::builtin;

    #[test]
    fn placed_robots_are_seeded_free_and_apart() {
        let base = builtin("thesis_room").unwrap();
        let a = base.with_robots(60, 7).unwrap();
        let b = base.with_robots(60, 7).unwrap();
        let c = base.with_robots(60, 8).unwrap();
        assert_eq!(a.robots, b.robots);
        assert_ne!(a.robots, c.robots);
        assert_eq!(a.robots.len(), 60);
        assert_eq!(a.robots[0], base.robots[0]);
        assert_eq!(a.robots[1].name, "youBot#0");
        let reparsed = crate::parse_scene(&a.source, "placed.toml").unwrap();
        assert_eq!(
            reparsed.robots, a.robots,
            "the source describes the placed robots"
        );
        for (i, r) in a.robots.iter().enumerate() {
            let p = [r.start.x, r.start.y];
            let radius = r.model.footprint_radius();
            assert!(a.shapes().all(|s| s.signed_distance(p) > radius));
            assert!(a.bounds.contains(p));
            for o in &a.robots[..i] {
                assert!(libm::hypot(o.start.x - p[0], o.start.y - p[1]) > 2.0 * radius);
            }
        }
    }

    #[test]
    fn too_many_robots_is_a_clear_error() {
        let base = builtin("empty_room").unwrap();
        let e = base.with_robots(10_000, 1).unwrap_err().to_string();
        assert!(e.contains("10000") && e.contains("empty_room"), "{e}");
    }
}
