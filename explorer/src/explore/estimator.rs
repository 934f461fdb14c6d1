//! The pose the loop drives on when it is not the simulator's
//! (`simx-explore --pose`, issue 14): one estimator of `simx_estimation`,
//! fed each step with the four wheel joint angles and the laser scan.
//!
//! Pure: it takes readings and gives an estimate, so that it is tested on
//! synthetic data without a server ([`super::pose_source`] reads the
//! server).

use nalgebra::Matrix3;
use simx_estimation::calibration::CalibrationPrior;
use simx_estimation::cylinders::{extract, CylinderConfig};
use simx_estimation::ekf::{Ekf, EkfConfig, RangeBearing};
use simx_estimation::kinematics::{Mecanum, WheelEncoders, Wheels};
use simx_estimation::odometry::{DeadReckoning, OdometryNoise};
use simx_estimation::scan_match::{ScanMatchConfig, ScanMatchSlam};
use simx_estimation::{EstimationError, Pose};
use simx_geometry::angdiff;

/// Where the loop's pose comes from (`simx-explore --pose`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum PoseChoice {
    /// The simulator's pose (`simxGetObjectPosition`/`Orientation`), as in the thesis.
    #[default]
    Truth,
    /// Dead reckoning from the wheel joint angles.
    Odometry,
    /// EKF-SLAM on the cylinders the laser sees, fused with odometry.
    Ekf,
    /// Scan matching of each scan against the map being built, fused with odometry.
    Slam,
}

impl PoseChoice {
    /// The source's name, as `--pose` takes it and summaries give it.
    pub fn as_str(self) -> &'static str {
        match self {
            PoseChoice::Truth => "truth",
            PoseChoice::Odometry => "odometry",
            PoseChoice::Ekf => "ekf",
            PoseChoice::Slam => "slam",
        }
    }
}

/// A pose estimate: `[x, y, yaw]` (metres, radians) of `youBot_center`
/// and its covariance (m², m·rad, rad²), row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The estimated pose.
    pub pose: Pose,
    /// Its covariance, x, y, yaw.
    pub covariance: [[f64; 3]; 3],
}

/// One step's laser scan in the `youBot_center` frame: points (metres) and
/// whether each ray hit something (`youbot_hokuyo`'s contacts).
#[derive(Debug, Clone, Copy)]
pub struct Scan<'a> {
    /// Points, robot frame, metres.
    pub points: &'a [[f64; 2]],
    /// True where the ray hit something within range.
    pub hits: &'a [bool],
}

/// The estimator behind a [`PoseChoice`] other than the truth.
#[derive(Debug, Clone)]
enum Filter {
    Odometry(DeadReckoning),
    Ekf(Box<Ekf>),
    Slam {
        slam: Box<ScanMatchSlam>,
        /// The pose of the last match, `None` before the first scan.
        matched: Option<Pose>,
    },
}

/// Scan matching runs once the estimate moved this far since the last
/// match (metres) …
pub const MATCH_DISTANCE: f64 = 0.05;
/// … or turned this much (radians): a robot that stands still is not
/// matched again and again (which costs time and lets the estimate wander).
pub const MATCH_ANGLE: f64 = 0.05;

/// The estimator of one robot.
#[derive(Debug, Clone)]
pub struct PoseEstimator {
    encoders: WheelEncoders,
    kinematics: Mecanum,
    noise: OdometryNoise,
    cylinders: CylinderConfig,
    filter: Filter,
}

impl PoseEstimator {
    /// The estimator of `choice` (not the truth), started at the
    /// known pose `start` with the wheel angles `wheels` (fl, rl, rr, fr)
    /// and the first scan. Scan matching maps `[origin, origin + size]`.
    pub fn start(
        choice: PoseChoice,
        start: Pose,
        wheels: Wheels,
        scan: Scan<'_>,
        area: ([f64; 2], [f64; 2]),
    ) -> Result<PoseEstimator, EstimationError> {
        if !start.iter().all(|v| v.is_finite()) {
            return Err(EstimationError::BadParameter {
                what: "start pose",
                rule: "finite",
            });
        }
        let noise = OdometryNoise::default();
        let filter = match choice {
            PoseChoice::Truth => {
                return Err(EstimationError::BadParameter {
                    what: "pose source",
                    rule: "an estimator: odometry, ekf or slam",
                })
            }
            PoseChoice::Odometry => Filter::Odometry(DeadReckoning::new(start, zero(), noise)),
            PoseChoice::Ekf => Filter::Ekf(Box::new(Ekf::slam(start, zero(), ekf_config())?)),
            PoseChoice::Slam => Filter::Slam {
                slam: Box::new(ScanMatchSlam::new(slam_config(area), start)?),
                matched: None,
            },
        };
        let mut estimator = PoseEstimator {
            encoders: WheelEncoders::new(),
            kinematics: Mecanum::default(),
            noise,
            cylinders: CylinderConfig::default(),
            filter,
        };
        estimator.step(wheels, scan)?;
        Ok(estimator)
    }

    /// One step: the wheel angles read after it (radians, fl, rl, rr, fr)
    /// and its scan (empty when the laser gave none); [`PoseEstimator::predict`]
    /// then [`PoseEstimator::correct`].
    pub fn step(&mut self, wheels: Wheels, scan: Scan<'_>) -> Result<(), EstimationError> {
        self.predict(wheels)?;
        self.correct(scan)
    }

    /// A step's odometry: the wheel angles read after it (radians, fl, rl,
    /// rr, fr).
    pub fn predict(&mut self, wheels: Wheels) -> Result<(), EstimationError> {
        let inc = self
            .kinematics
            .body_motion(self.encoders.increments(wheels)?);
        match &mut self.filter {
            Filter::Odometry(dr) => dr.step(inc)?,
            Filter::Ekf(ekf) => ekf.predict(inc, &self.noise.covariance(inc))?,
            Filter::Slam { slam, .. } => slam.predict(inc)?,
        }
        Ok(())
    }

    /// Whether [`PoseEstimator::correct`] would use a scan now: always for
    /// the EKF, once the estimate moved [`MATCH_DISTANCE`] or turned
    /// [`MATCH_ANGLE`] since the last match for scan matching, never for
    /// odometry. The loop reads the laser only then.
    pub fn wants_scan(&self) -> bool {
        match &self.filter {
            Filter::Odometry(_) => false,
            Filter::Ekf(_) => true,
            Filter::Slam { slam, matched } => match_due(slam.pose(), *matched),
        }
    }

    /// The correction by the scan of the step last predicted (empty when
    /// the laser gave none): landmarks for the EKF, a match when due for
    /// scan matching, nothing for odometry.
    pub fn correct(&mut self, scan: Scan<'_>) -> Result<(), EstimationError> {
        match &mut self.filter {
            Filter::Odometry(_) => {}
            Filter::Ekf(ekf) => {
                if scan.points.len() == scan.hits.len() {
                    let seen: Vec<RangeBearing> = extract(scan.points, scan.hits, &self.cylinders)
                        .iter()
                        .map(|c| c.observation())
                        .collect();
                    ekf.update(&seen)?;
                }
            }
            Filter::Slam { slam, matched } => {
                if match_due(slam.pose(), *matched) && scan.hits.iter().any(|h| *h) {
                    *matched = Some(slam.add_scan(scan.points, scan.hits)?);
                }
            }
        }
        Ok(())
    }

    /// The estimate now.
    pub fn estimate(&self) -> Estimate {
        let (pose, p) = match &self.filter {
            Filter::Odometry(dr) => (dr.pose(), dr.covariance()),
            Filter::Ekf(ekf) => (ekf.pose(), ekf.pose_covariance()),
            Filter::Slam { slam, .. } => (slam.pose(), slam.covariance()),
        };
        Estimate {
            pose,
            covariance: std::array::from_fn(|i| std::array::from_fn(|j| p[(i, j)])),
        }
    }
}

/// Whether a scan match is due at `pose`: none yet, or the pose moved or
/// turned far enough since the last one at `matched`.
fn match_due(pose: Pose, matched: Option<Pose>) -> bool {
    matched.is_none_or(|m| {
        libm::hypot(pose[0] - m[0], pose[1] - m[1]) >= MATCH_DISTANCE
            || angdiff(pose[2], m[2]).abs() >= MATCH_ANGLE
    })
}

/// The matcher's settings for the mapped area (measured with `--slip
/// realistic` on `thesis_room` seeds 1–5, `trs_house` and `maze` grid, and
/// `gen:office:1`–`2`, `gen:spiral:1`, `gen:cluttered:1`, `gen:maze:6`
/// grid): cells of 0.125, 0.25 and 0.5 m, a point's σ 3 cm, a hit matching
/// only lines within 30° of its local normal (over 0.1 m of the scan;
/// `gen:maze:6` 3.5 → 1.2 cm RMS, `trs_house` without slip 3.1 → 1.1 cm),
/// and a turn on the spot correcting the heading only (single matches
/// jumped 3–9 cm).
/// The finer finest level sees door jambs and wall ends, the along-track
/// features of a corridor, that a 0.25 m cell holding a wall's end face
/// and its side together loses (no line fits them): with 0.25 and 0.5 m
/// cells `trs_house` was 9 cm RMS, drifting with the slip along its
/// corridors. With them the scan's information is used in every
/// direction: discarding it where it pins the pose down to less than
/// 4.5 mm ([`ScanMatchConfig::min_information`], needed while a wall's far
/// face was matched to its near face's line) cost `trs_house` 2.3 → 6.4 cm
/// and `thesis_room` up to 0.7 → 2.3 cm. σ: 2 cm made a pose so sure
/// that it held the next match (`trs_house` 17 cm RMS); 3, 4, 5 and 8 cm
/// gave `thesis_room` 0.3–0.4, 0.3–0.7, 0.5–0.7 and 0.6–1.1 cm RMS.
fn slam_config(area: ([f64; 2], [f64; 2])) -> ScanMatchConfig {
    ScanMatchConfig {
        cell: 0.125,
        levels: 3,
        scan_sigma: 0.03,
        normal_radius: 0.1,
        min_information: 0.0,
        turn_translation: 0.01,
        ..ScanMatchConfig::for_area(area.0, area.1)
    }
}

/// EKF-SLAM's settings: the library's defaults, with the odometry's
/// systematic errors estimated (the turn-scale error of wheel slip is not
/// white noise, see `simx_estimation::calibration`).
fn ekf_config() -> EkfConfig {
    EkfConfig {
        calibration: Some(CalibrationPrior::default()),
        ..EkfConfig::default()
    }
}

/// The start is known exactly.
fn zero() -> Matrix3<f64> {
    Matrix3::zeros()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use simx_estimation::kinematics::{HALF_TRACK, HALF_WHEELBASE, WHEEL_RADIUS};
    use simx_estimation::pose::compose;
    use simx_estimation::synthetic::{waypoint_drive, Slip, World};

    /// Wheel angle increments that make the body move by `inc`
    /// (`youbot_drive.m`'s mapping: f along body y, l along x, r the turn).
    fn wheel_increments(inc: [f64; 3]) -> Wheels {
        let (f, l, r) = (
            inc[1] / WHEEL_RADIUS,
            inc[0] / WHEEL_RADIUS,
            inc[2] * (HALF_TRACK + HALF_WHEELBASE) / WHEEL_RADIUS,
        );
        [-f - l + r, -f + l + r, -f - l - r, -f + l - r]
    }

    fn scan(s: &simx_estimation::synthetic::Scan) -> Scan<'_> {
        Scan {
            points: &s.points,
            hits: &s.hits,
        }
    }

    /// Errors of a synthetic run: RMS position (m), final position (m).
    fn run(choice: PoseChoice, world: &World, slip: Option<Slip>) -> (f64, f64, PoseEstimator) {
        let start = [-3.0, -2.5, 0.0];
        let route = [
            [-3.0, 2.5],
            [1.0, 2.5],
            [3.5, 0.0],
            [1.0, -2.5],
            [-3.0, -2.5],
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut wheels = [0.3, -1.0, 2.0, 3.0];
        let first = world.scan(start, None);
        let area = ([-6.0, -5.0], [12.0, 10.0]);
        let mut est = PoseEstimator::start(choice, start, wheels, scan(&first), area).unwrap();
        let (mut truth, mut sum2, mut n) = (start, 0.0, 0.0);
        for inc in waypoint_drive(start, &route, 0.3, 0.5, 0.05) {
            let moved = slip.map_or(inc, |s| s.apply(inc, &mut rng));
            truth = compose(truth, moved);
            for (q, dq) in wheels.iter_mut().zip(wheel_increments(inc)) {
                *q = simx_geometry::wrap_to_pi(*q + dq);
            }
            est.step(wheels, scan(&world.scan(truth, None))).unwrap();
            let p = est.estimate().pose;
            let e = libm::hypot(p[0] - truth[0], p[1] - truth[1]);
            sum2 += e * e;
            n += 1.0;
        }
        let p = est.estimate().pose;
        let last = libm::hypot(p[0] - truth[0], p[1] - truth[1]);
        (libm::sqrt(sum2 / n), last, est)
    }

    const SLIP: Slip = Slip {
        scale: 0.97,
        turn_scale: 1.02,
        sigma: 0.02,
        creep: 0.01,
    };

    #[test]
    fn odometry_without_slip_follows_the_wheels_exactly() {
        let (rms, last, est) = run(PoseChoice::Odometry, &World::two_rooms(), None);
        assert!(rms < 1e-9 && last < 1e-9, "{rms} {last}");
        let p = est.estimate().covariance;
        assert!(
            p[0][0] > 0.0 && p[1][1] > 0.0 && p[2][2] > 0.0,
            "the covariance grows"
        );
        assert_eq!(p[0][1], p[1][0]);
    }

    #[test]
    fn slam_and_ekf_hold_what_odometry_lets_slip() {
        let world = World::two_rooms();
        let (odo_rms, odo_last, _) = run(PoseChoice::Odometry, &world, Some(SLIP));
        assert!(odo_last > 0.2, "the slip must matter: {odo_last} m");
        let (slam_rms, slam_last, _) = run(PoseChoice::Slam, &world, Some(SLIP));
        assert!(
            slam_rms < 0.5 * odo_rms && slam_rms < 0.08,
            "slam {slam_rms} vs {odo_rms}"
        );
        assert!(slam_last < 0.1, "slam ends {slam_last} m off");
        // Two baskets only: the EKF corrects while it sees one of them, and
        // learns the slip's scale and turn scale from them, which carries it
        // between them (without the calibration: 0.44 m, odometry's 0.47 m).
        let (ekf_rms, _, _) = run(PoseChoice::Ekf, &world, Some(SLIP));
        assert!(
            ekf_rms < 0.25 * odo_rms && ekf_rms < 0.1,
            "ekf {ekf_rms} vs odometry {odo_rms}"
        );
    }

    #[test]
    fn bad_readings_are_errors_not_panics() {
        let area = ([-6.0, -5.0], [12.0, 10.0]);
        let empty = Scan {
            points: &[],
            hits: &[],
        };
        assert!(PoseEstimator::start(PoseChoice::Truth, [0.0; 3], [0.0; 4], empty, area).is_err());
        let mut est =
            PoseEstimator::start(PoseChoice::Slam, [0.0; 3], [0.0; 4], empty, area).unwrap();
        assert!(est.step([f64::NAN; 4], empty).is_err());
        est.step([0.1; 4], empty).unwrap();
        assert!(est.estimate().pose[1] < 0.0, "all wheels forward: along −y");
        let nan = [f64::NAN, 0.0, 0.0];
        assert!(PoseEstimator::start(PoseChoice::Odometry, nan, [0.0; 4], empty, area).is_err());
    }
}
