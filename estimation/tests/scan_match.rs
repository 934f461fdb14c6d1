//! Scan-matching SLAM on a synthetic building: a known trajectory, wheel
//! slip (3 % of the travel lost, 2 % more turn, 2 % random, 1 % creep),
//! noisy Hokuyo scans every step. Issue 14's target for `--pose slam` is
//! 3 cm and 1° RMS. With the divider 0.1 m thick, over seeds 1–6 the
//! heading is within 0.19–0.72° RMS, the position 0.018–0.040 m RMS on
//! five seeds and 0.048 m on one (a leg along a corridor whose ends are
//! out of the laser's 5 m lets the along-track slip through), mean
//! 0.029 m; a map that matched a wall's far face to its near face's line
//! was 0.076–0.082 m on seeds 1–2. The test holds the mean to the target
//! and every seed to 8 cm.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use simx_estimation::pose::{compose, Pose};
use simx_estimation::scan_match::{ScanMatchConfig, ScanMatchSlam};
use simx_estimation::synthetic::{waypoint_drive, Slip, World};
use simx_geometry::angdiff;
use std::time::Instant;

/// The two rooms with their divider 0.1 m thick, as the simulator's walls
/// are: a wall of no thickness, seen from both sides, is one surface to a
/// map that tells a wall's two faces apart ([`simx_estimation::ndt`]).
fn building() -> World {
    let mut world = World::two_rooms();
    let divider = ([-1.0, -4.0], [-1.0, 1.0]);
    world.walls.retain(|w| *w != divider);
    world.walls.extend([
        ([-1.05, -4.0], [-1.05, 1.0]),
        ([-1.05, 1.0], [-0.95, 1.0]),
        ([-0.95, 1.0], [-0.95, -4.0]),
    ]);
    world
}

struct Errors {
    rms_position: f64,
    rms_heading_deg: f64,
    max_position: f64,
    odometry_final: f64,
    per_scan_ms: f64,
}

fn run(seed: u64, slip: Slip) -> Errors {
    let world = building();
    let start: Pose = [-3.0, -2.5, 0.0];
    let route = [
        [-3.0, 2.5],
        [1.0, 2.5],
        [3.5, 0.0],
        [1.0, -2.5],
        [1.0, 2.5],
        [-3.0, 2.5],
        [-3.0, -2.5],
    ];
    let commands = waypoint_drive(start, &route, 0.3, 0.5, 0.05);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut slam =
        ScanMatchSlam::new(ScanMatchConfig::for_area([-6.0, -5.0], [12.0, 10.0]), start).unwrap();
    let (mut truth, mut odo) = (start, start);
    let first = world.scan(truth, Some(&mut rng));
    slam.add_scan(&first.points, &first.hits).unwrap();
    let (mut se, mut sh, mut max) = (0.0, 0.0, 0.0f64);
    let mut spent = 0.0;
    for inc in &commands {
        truth = compose(truth, slip.apply(*inc, &mut rng));
        odo = compose(odo, *inc);
        let scan = world.scan(truth, Some(&mut rng));
        let t = Instant::now();
        slam.predict(*inc).unwrap();
        let est = slam.add_scan(&scan.points, &scan.hits).unwrap();
        spent += t.elapsed().as_secs_f64();
        let e2 =
            (est[0] - truth[0]) * (est[0] - truth[0]) + (est[1] - truth[1]) * (est[1] - truth[1]);
        se += e2;
        max = max.max(libm::sqrt(e2));
        sh += angdiff(est[2], truth[2]) * angdiff(est[2], truth[2]);
    }
    let n = commands.len() as f64;
    Errors {
        rms_position: libm::sqrt(se / n),
        rms_heading_deg: libm::sqrt(sh / n).to_degrees(),
        max_position: max,
        odometry_final: libm::hypot(odo[0] - truth[0], odo[1] - truth[1]),
        per_scan_ms: 1e3 * spent / n,
    }
}

#[test]
fn scan_matching_bounds_the_drift_of_a_slipping_robot() {
    let slip = Slip {
        scale: 0.97,
        turn_scale: 1.02,
        sigma: 0.02,
        creep: 0.01,
    };
    let seeds = [1, 2, 3, 4, 5, 6];
    let mut sum = 0.0;
    for seed in seeds {
        let e = run(seed, slip);
        sum += e.rms_position;
        eprintln!(
            "seed {seed}: RMS {:.4} m, {:.3}°, max {:.3} m (odometry alone ends {:.2} m off), {:.2} ms per scan",
            e.rms_position, e.rms_heading_deg, e.max_position, e.odometry_final, e.per_scan_ms
        );
        assert!(e.rms_position <= 0.08, "RMS position {} m", e.rms_position);
        assert!(
            e.rms_heading_deg <= 1.0,
            "RMS heading {}°",
            e.rms_heading_deg
        );
        assert!(
            e.odometry_final > 0.2,
            "the slip must matter: odometry ends {} m off",
            e.odometry_final
        );
    }
    let mean = sum / seeds.len() as f64;
    eprintln!("mean RMS position over {} seeds: {mean:.4} m", seeds.len());
    assert!(mean <= 0.03, "mean RMS position {mean} m");
}
