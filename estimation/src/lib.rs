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
//! - [`chi2`]: χ² quantiles (Wilson–Hilferty) for gates and consistency
//!   bounds;
//! - [`scan_match`]: scan-matching SLAM (Gauss–Newton matching of each scan
//!   against the map being built, a normal-distributions map ([`ndt`]),
//!   fused with odometry as an information-filter prior);
//! - [`mcl`]: Monte Carlo localisation on a known occupancy map with a
//!   likelihood field, including global localisation;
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

pub mod chi2;
pub mod cylinders;
pub mod ekf;
pub mod error;
pub mod kinematics;
pub mod likelihood;
pub mod mcl;
pub mod ndt;
pub mod odometry;
pub mod pose;
pub mod random;
pub mod scan_match;
pub mod synthetic;

pub use error::EstimationError;
pub use pose::Pose;
