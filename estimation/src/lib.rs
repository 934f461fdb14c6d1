//! State estimation for the youBot without the simulator's pose (issue 14):
//! library modules that need no server, so that they can be unit-tested on
//! recorded or simulated data.
//!
//! - [`kinematics`]: the youBot's mecanum forward kinematics, from wheel
//!   joint angle increments to a body-frame pose increment;
//! - [`odometry`]: dead reckoning with a covariance (Corke's odometry noise
//!   model, generalised to a holonomic increment);
//! - [`ekf`]: an extended Kalman filter (Corke's `EKF.m`): localisation on a
//!   known landmark map and EKF-SLAM, with range-bearing updates and
//!   nearest-neighbour data association;
//! - [`cylinders`]: landmark extraction from a laser scan (round baskets,
//!   tables: clusters of points fit by a circle);
//! - [`calibration`]: the odometry's systematic errors (scale, turn
//!   scale, drift) as filter states, for the EKF to estimate;
//! - [`chi2`]: χ² quantiles (Wilson–Hilferty) for gates and consistency
//!   bounds;
//! - [`scan_match`]: scan-matching SLAM (Gauss–Newton matching of each scan
//!   against the map being built, a normal-distributions map ([`ndt`]),
//!   fused with odometry as an information-filter prior; [`degeneracy`]:
//!   what a match may change where the scan constrains little;
//!   [`scan_normals`]: each hit's local surface normal, so that it matches
//!   only a line of its direction);
//! - [`mcl`]: Monte Carlo localisation on a known occupancy map with a
//!   likelihood field, including global localisation; [`kld`]: its
//!   particle count adapted by KLD-sampling;
//! - [`random`]: Gaussian draws from a seeded ChaCha8 generator;
//! - [`synthetic`]: a walls-and-cylinders world scanned with the
//!   fastHokuyo's ray layout, waypoint trajectories and wheel slip, for
//!   tests and benchmarks.
//!
//! Conventions: a pose is `[x, y, yaw]` of `youBot_center` in the world
//! (metres, radians, yaw counter-clockwise), as the explorer reads it.
//! Laser points are given in the `youBot_center` frame (what `youbot_hokuyo`
//! returns without a transform). Every transcendental function comes from
//! [`libm`]; every random draw from a `ChaCha8Rng` passed in explicitly.

//!
//! # Calling the estimators from an exploration loop
//!
//! Per 50 ms step, read the four wheel joint angles (fl, rl, rr, fr, as
//! `simxGetJointPosition` streams them) and turn them into a body
//! increment; per scan, pass the Hokuyo points in the `youBot_center`
//! frame (`youbot_hokuyo` without a transform) with their contact flags:
//!
//! ```
//! use rand::SeedableRng;
//! use simx_estimation::cylinders::{extract, CylinderConfig};
//! use simx_estimation::ekf::{Ekf, EkfConfig, RangeBearing};
//! use simx_estimation::kinematics::{Mecanum, WheelEncoders};
//! use simx_estimation::odometry::OdometryNoise;
//! use simx_estimation::scan_match::{ScanMatchConfig, ScanMatchSlam};
//! use simx_estimation::synthetic::World;
//!
//! let world = World::two_rooms();
//! let start = [-3.0, -2.5, 0.0];
//! let mut encoders = WheelEncoders::new();
//! let base = Mecanum::default();
//! let noise = OdometryNoise::default();
//! let mut slam = ScanMatchSlam::new(ScanMatchConfig::for_area([-6.0, -5.0], [12.0, 10.0]), start)?;
//! let mut ekf = Ekf::slam(start, nalgebra::Matrix3::zeros(), EkfConfig::default())?;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let mut wheels = [0.0f64; 4];
//! for _ in 0..3 {
//!     // Every step: wheel angles → body increment → each estimator.
//!     wheels.iter_mut().for_each(|q| *q += 0.2); // all four positive: along −y
//!     let inc = base.body_motion(encoders.increments(wheels)?);
//!     slam.predict(inc)?;
//!     ekf.predict(inc, &noise.covariance(inc))?;
//!     // Every scan: robot-frame points and hit flags.
//!     let scan = world.scan(slam.pose(), Some(&mut rng));
//!     let pose = slam.add_scan(&scan.points, &scan.hits)?; // --pose slam
//!     let seen: Vec<RangeBearing> =
//!         extract(&scan.points, &scan.hits, &CylinderConfig::default()).iter().map(|c| c.observation()).collect();
//!     ekf.update(&seen)?; // --pose ekf: ekf.pose()
//!     assert!(pose[2].is_finite());
//! }
//! # Ok::<(), simx_estimation::EstimationError>(())
//! ```

pub mod calibration;
pub mod chi2;
pub mod cylinders;
pub mod degeneracy;
pub mod ekf;
pub mod error;
pub mod kinematics;
pub mod kld;
pub mod likelihood;
pub mod mcl;
pub mod ndt;
pub mod odometry;
pub mod pose;
pub mod random;
pub mod scan_match;
pub mod scan_normals;
pub mod synthetic;

pub use error::EstimationError;
pub use pose::Pose;
