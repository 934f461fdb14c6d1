//! The EKF on simulated robots: consistency (NEES) of localisation on a
//! known landmark map over 50 seeded runs, and EKF-SLAM accuracy on a
//! synthetic room of cylinders seen through the Hokuyo with slip.

use nalgebra::{Matrix2, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use simx_estimation::chi2;
use simx_estimation::cylinders::{extract, CylinderConfig};
use simx_estimation::ekf::{observe, Ekf, EkfConfig, RangeBearing};
use simx_estimation::odometry::OdometryNoise;
use simx_estimation::pose::{compose, Pose};
use simx_estimation::random::standard_normal;
use simx_estimation::synthetic::World;
use simx_geometry::angdiff;

const RUNS: usize = 50;
const STEPS: usize = 400;

/// A draw from N(0, diag(var)).
fn draw(rng: &mut ChaCha8Rng, var: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::from_fn(|i, _| libm::sqrt(var[(i, i)]) * standard_normal(rng))
}

/// The pose NEES of every step of one run of map-based localisation.
/// The normalised estimation error squared of the filter's pose against `truth`.
fn nees(ekf: &Ekf, truth: Pose) -> f64 {
    let est = ekf.pose();
    let e = Vector3::new(
        truth[0] - est[0],
        truth[1] - est[1],
        angdiff(truth[2], est[2]),
    );
    let pi = ekf.pose_covariance().try_inverse().unwrap();
    (e.transpose() * pi * e)[(0, 0)]
}

fn nees_run(seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let landmarks: Vec<[f64; 2]> = (0..12)
        .map(|_| [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)])
        .collect();
    let noise = OdometryNoise::default();
    let config = EkfConfig::default();
    let p0 = Matrix3::from_diagonal(&Vector3::new(0.05 * 0.05, 0.05 * 0.05, 0.02 * 0.02));
    let start: Pose = [0.0, -2.0, 0.0];
    let e0 = draw(&mut rng, &p0);
    let mut truth: Pose = [start[0] + e0[0], start[1] + e0[1], start[2] + e0[2]];
    let mut ekf = Ekf::localisation(start, p0, landmarks.clone(), config).unwrap();
    let mut out = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        // A circle of 2 m radius, with a sideways component half the time.
        let side = if (k / 100) % 2 == 0 { 0.0 } else { 0.01 };
        let inc = [0.02, side, 0.01];
        let v = noise.covariance(inc);
        let n = draw(&mut rng, &v);
        truth = compose(truth, [inc[0] + n[0], inc[1] + n[1], inc[2] + n[2]]);
        ekf.predict(inc, &v).unwrap();
        let sr = libm::sqrt(config.sensor[(0, 0)]);
        let sb = libm::sqrt(config.sensor[(1, 1)]);
        for (i, m) in landmarks.iter().enumerate() {
            let (z, _, _) = observe(truth, *m);
            if z.range < 4.0 && k % 2 == 0 {
                let noisy = RangeBearing {
                    range: z.range + sr * standard_normal(&mut rng),
                    bearing: z.bearing + sb * standard_normal(&mut rng),
                };
                ekf.update_landmark(i, noisy).unwrap();
            }
        }
        out.push(nees(&ekf, truth));
    }
    out
}

#[test]
fn localisation_nees_lies_inside_its_95_percent_bounds() {
    let runs: Vec<Vec<f64>> = (0..RUNS as u64).map(nees_run).collect();
    // N·(average NEES) ~ χ² with 3N degrees of freedom.
    let lo = chi2::quantile(3 * RUNS, 0.025).unwrap() / RUNS as f64;
    let hi = chi2::quantile(3 * RUNS, 0.975).unwrap() / RUNS as f64;
    let mut inside = 0;
    let mut total = 0.0;
    for k in 0..STEPS {
        let avg = runs.iter().map(|r| r[k]).sum::<f64>() / RUNS as f64;
        total += avg;
        if (lo..=hi).contains(&avg) {
            inside += 1;
        }
    }
    let mean = total / STEPS as f64;
    let fraction = inside as f64 / STEPS as f64;
    eprintln!(
        "NEES: bounds [{lo:.3}, {hi:.3}], mean {mean:.3}, {:.1} % of steps inside",
        100.0 * fraction
    );
    assert!(
        (lo..=hi).contains(&mean),
        "mean NEES {mean} outside [{lo}, {hi}]"
    );
    assert!(fraction >= 0.9, "only {fraction} of the steps inside");
}

#[test]
fn a_filter_that_ignores_its_odometry_noise_is_caught_inconsistent() {
    // The same test must be able to fail: an over-confident V.
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let noise = OdometryNoise::default();
    let mut ekf = Ekf::slam([0.0; 3], Matrix3::zeros(), EkfConfig::default()).unwrap();
    let mut truth: Pose = [0.0; 3];
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let inc = [0.02, 0.0, 0.01];
        let v = noise.covariance(inc);
        let n = draw(&mut rng, &v);
        truth = compose(truth, [inc[0] + n[0], inc[1] + n[1], inc[2] + n[2]]);
        ekf.predict(inc, &(v * 0.01)).unwrap();
        worst = worst.max(nees(&ekf, truth));
    }
    assert!(
        worst > chi2::quantile(3, 0.999).unwrap(),
        "NEES never exceeded the bound: {worst}"
    );
}

/// A room with five baskets (0.4 m radius) and a trajectory around them.
fn basket_room() -> World {
    let mut w = World::room(-5.0, -4.0, 5.0, 4.0);
    w.cylinders = vec![
        ([-2.5, 1.5], 0.4),
        ([2.5, 1.5], 0.4),
        ([0.0, -1.0], 0.4),
        ([-3.5, -2.5], 0.4),
        ([3.5, -2.5], 0.4),
    ];
    w
}

#[test]
fn ekf_slam_on_cylinders_with_slip() {
    let world = basket_room();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = OdometryNoise::default();
    // Driving along −y (towards the Hokuyo) keeps the circle's centre in view.
    let mut truth: Pose = [0.0, -3.2, std::f64::consts::FRAC_PI_2];
    let b = 1.0f64.to_radians();
    let config = EkfConfig {
        sensor: Matrix2::new(0.03 * 0.03, 0.0, 0.0, b * b),
        ..Default::default()
    };
    let mut ekf = Ekf::slam(truth, Matrix3::zeros(), config).unwrap();
    let cyl = CylinderConfig {
        radius: Some(0.4),
        ..Default::default()
    };
    let (mut se, mut sh, mut n, mut odo_se) = (0.0, 0.0, 0, 0.0);
    let mut odo: Pose = truth;
    // Two laps of a 2 m circle at 0.3 m/s (50 ms steps). Slip: the wheels
    // report 3 % more travel and 2 % less turn than the body makes, with
    // 2 % of random slip on top and a little sideways creep.
    let lap = (2.0 * std::f64::consts::PI * 2.0 / 0.015) as usize;
    for k in 0..2 * lap {
        let inc = [0.0, -0.015, 0.015 / 2.0];
        let slip = 0.97 + 0.02 * standard_normal(&mut rng);
        let creep = 0.02 * standard_normal(&mut rng) * inc[1];
        let moved = [
            creep,
            inc[1] * slip,
            inc[2] * (1.02 + 0.02 * standard_normal(&mut rng)),
        ];
        truth = compose(truth, moved);
        odo = compose(odo, inc);
        ekf.predict(inc, &noise.covariance(inc)).unwrap();
        if k % 4 == 0 {
            let scan = world.scan(truth, Some(&mut rng));
            let obs: Vec<RangeBearing> = extract(&scan.points, &scan.hits, &cyl)
                .iter()
                .map(|c| c.observation())
                .collect();
            ekf.update(&obs).unwrap();
        }
        let est = ekf.pose();
        se += (est[0] - truth[0]) * (est[0] - truth[0]) + (est[1] - truth[1]) * (est[1] - truth[1]);
        odo_se +=
            (odo[0] - truth[0]) * (odo[0] - truth[0]) + (odo[1] - truth[1]) * (odo[1] - truth[1]);
        sh += angdiff(est[2], truth[2]) * angdiff(est[2], truth[2]);
        n += 1;
    }
    let rms = libm::sqrt(se / n as f64);
    let rms_odo = libm::sqrt(odo_se / n as f64);
    let rms_h = libm::sqrt(sh / n as f64).to_degrees();
    let found = ekf.landmarks().len();
    eprintln!("EKF-SLAM: RMS position {rms:.3} m (odometry alone {rms_odo:.3} m), heading {rms_h:.2}°, {found} landmarks");
    assert!(rms < 0.10, "RMS {rms}");
    assert!(rms < rms_odo);
    assert!(found <= 6, "{found} landmarks for 5 baskets");
}
