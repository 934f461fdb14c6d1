//! The EKF on simulated robots: consistency (NEES) of localisation on a
//! known landmark map over 50 seeded runs, with unbiased odometry and, with
//! the odometry's systematic errors estimated, with biased odometry; and
//! EKF-SLAM accuracy on a synthetic room of cylinders seen through the
//! Hokuyo with slip.

use nalgebra::{Matrix2, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use simx_estimation::calibration::{correct, CalibrationPrior};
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

/// The NEES of the pose and the calibration `[x, y, θ, s, k, δ]` against
/// the truth's.
fn nees_calibrated(ekf: &Ekf, truth: Pose, bias: [f64; 3]) -> f64 {
    let est = ekf.pose();
    let c = ekf.calibration().unwrap();
    let e = nalgebra::DVector::from_column_slice(&[
        truth[0] - est[0],
        truth[1] - est[1],
        angdiff(truth[2], est[2]),
        bias[0] - c[0],
        bias[1] - c[1],
        bias[2] - c[2],
    ]);
    let p = ekf.covariance().view((0, 0), (6, 6)).into_owned();
    (e.transpose() * p.try_inverse().unwrap() * e)[(0, 0)]
}

/// One run of localisation whose odometry has systematic errors drawn from
/// the calibration prior: 400 steps on a circle turning 0.02 rad per step,
/// the landmarks within 4 m seen every 10th step. Returns the NEES per
/// step: of the pose and calibration if the filter calibrates, of the
/// pose alone if not.
fn biased_run(seed: u64, calibrate: bool) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
    let landmarks: Vec<[f64; 2]> = (0..12)
        .map(|_| [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)])
        .collect();
    let prior = CalibrationPrior::default();
    let prior_cov = prior.covariance().unwrap();
    let b = draw(&mut rng, &prior_cov);
    let bias = [b[0], b[1], b[2]];
    let noise = OdometryNoise::default();
    let config = EkfConfig {
        calibration: calibrate.then_some(prior),
        ..EkfConfig::default()
    };
    let mut truth: Pose = [0.0, -1.0, 0.0];
    let mut ekf = Ekf::localisation(truth, Matrix3::zeros(), landmarks.clone(), config).unwrap();
    let (sr, sb) = (
        libm::sqrt(config.sensor[(0, 0)]),
        libm::sqrt(config.sensor[(1, 1)]),
    );
    let mut out = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let inc = [0.02, 0.0, 0.02];
        let v = noise.covariance(inc);
        let (moved, _) = correct(inc, bias);
        let n = draw(&mut rng, &v);
        truth = compose(truth, [moved[0] + n[0], moved[1] + n[1], moved[2] + n[2]]);
        ekf.predict(inc, &v).unwrap();
        for (i, m) in landmarks.iter().enumerate() {
            let (z, _, _) = observe(truth, *m);
            if z.range < 4.0 && k % 10 == 9 {
                let noisy = RangeBearing {
                    range: z.range + sr * standard_normal(&mut rng),
                    bearing: z.bearing + sb * standard_normal(&mut rng),
                };
                ekf.update_landmark(i, noisy).unwrap();
            }
        }
        out.push(if calibrate {
            nees_calibrated(&ekf, truth, bias)
        } else {
            nees(&ekf, truth)
        });
    }
    out
}

/// The mean over the steps of the NEES averaged over the runs.
fn mean_nees(runs: &[Vec<f64>]) -> f64 {
    let per_step = (0..STEPS).map(|k| runs.iter().map(|r| r[k]).sum::<f64>() / runs.len() as f64);
    per_step.sum::<f64>() / STEPS as f64
}

#[test]
fn calibrating_localisation_is_consistent_on_biased_odometry() {
    let runs: Vec<Vec<f64>> = (0..RUNS as u64).map(|s| biased_run(s, true)).collect();
    // Six states: N·(average NEES) ~ χ² with 6N degrees of freedom.
    let lo = chi2::quantile(6 * RUNS, 0.025).unwrap() / RUNS as f64;
    let hi = chi2::quantile(6 * RUNS, 0.975).unwrap() / RUNS as f64;
    let mean = mean_nees(&runs);
    eprintln!("calibrated NEES: bounds [{lo:.3}, {hi:.3}], mean {mean:.3}");
    assert!(
        (lo..=hi).contains(&mean),
        "mean NEES {mean} outside [{lo}, {hi}]"
    );
    // The same odometry, a filter that takes it as unbiased: its pose is
    // over-confident (the systematic turn error is not white noise).
    let blind: Vec<Vec<f64>> = (0..RUNS as u64).map(|s| biased_run(s, false)).collect();
    let hi3 = chi2::quantile(3 * RUNS, 0.975).unwrap() / RUNS as f64;
    let blind_mean = mean_nees(&blind);
    eprintln!("uncalibrated NEES: bound {hi3:.3}, mean {blind_mean:.3}");
    assert!(
        blind_mean > hi3,
        "uncalibrated NEES {blind_mean} within {hi3}"
    );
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

/// What one EKF-SLAM run on [`basket_room`] gives: RMS position error
/// (m), the same of odometry alone, RMS heading error (degrees), the
/// landmark count and the calibration estimate.
struct SlamRun {
    rms: f64,
    rms_odo: f64,
    rms_heading: f64,
    landmarks: usize,
    calibration: Option<[f64; 3]>,
}

fn slam_run(calibration: Option<CalibrationPrior>) -> SlamRun {
    let world = basket_room();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = OdometryNoise::default();
    // Driving along −y (towards the Hokuyo) keeps the circle's centre in view.
    let mut truth: Pose = [0.0, -3.2, std::f64::consts::FRAC_PI_2];
    let b = 1.0f64.to_radians();
    let config = EkfConfig {
        sensor: Matrix2::new(0.03 * 0.03, 0.0, 0.0, b * b),
        calibration,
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
    let run = SlamRun {
        rms: libm::sqrt(se / n as f64),
        rms_odo: libm::sqrt(odo_se / n as f64),
        rms_heading: libm::sqrt(sh / n as f64).to_degrees(),
        landmarks: ekf.landmarks().len(),
        calibration: ekf.calibration(),
    };
    eprintln!(
        "EKF-SLAM: RMS position {:.3} m (odometry alone {:.3} m), heading {:.2}°, {} landmarks, calibration {:?}",
        run.rms, run.rms_odo, run.rms_heading, run.landmarks, run.calibration
    );
    run
}

#[test]
fn ekf_slam_on_cylinders_with_slip() {
    let plain = slam_run(None);
    assert!(plain.rms < 0.10, "RMS {}", plain.rms);
    assert!(plain.rms < plain.rms_odo);
    assert!(
        plain.landmarks <= 6,
        "{} landmarks for 5 baskets",
        plain.landmarks
    );
    // Estimating the systematic errors finds the slip's 3 % of travel lost
    // and 2 % of turn gained, and follows the truth more closely.
    let calibrated = slam_run(Some(CalibrationPrior::default()));
    let [s, k, drift] = calibrated.calibration.unwrap();
    // On a circle of 2 m radius every metre turns 0.5 rad: turn scale and
    // drift are seen only as one heading error per radian turned, k + 2δ.
    let turn_error = k + drift * 2.0;
    assert!((s + 0.03).abs() < 0.003, "travel scale {s}");
    assert!((turn_error - 0.02).abs() < 0.002, "turn error {turn_error}");
    assert!(
        calibrated.rms < plain.rms,
        "{} vs {}",
        calibrated.rms,
        plain.rms
    );
    assert!(
        calibrated.landmarks <= 6,
        "{} landmarks",
        calibrated.landmarks
    );
}
