//! Scan-matching SLAM: each scan is matched against the map built so far by
//! Gauss–Newton, coarse to fine over a pyramid of maps, and the map is
//! extended with the scan at the matched pose (the front end of Hector SLAM,
//! Kohlbrecher et al., SSRR 2011). The map is a normal-distributions map
//! ([`crate::ndt`]) rather than Hector's occupancy grid: matching a scan
//! against interpolated occupancy pulls its points towards cell centres, a
//! bias of up to half a cell that builds up as the map is extended at the
//! biased poses (measured: 0.1–0.7 m RMS over a 30 m drive with 5 cm cells),
//! while point-to-line residuals against each cell's fitted line have none.
//! Each level has two maps, the second shifted by half a cell, so that a
//! point near a cell's corner still finds a line (this halved the error:
//! mean RMS 0.068 m → 0.029 m in the two-room test).
//! The prediction enters the match as a prior, as in an information filter:
//! its covariance is the last match's (the inverse of the Gauss–Newton
//! Hessian) grown by the odometry since ([`crate::odometry::OdometryNoise`]).
//! Along a corridor that the scans cannot pin down the covariance grows until
//! some feature ahead corrects the slip; across it the scans hold the pose.
//!
//! Per step: [`ScanMatchSlam::predict`] with the odometry increment, then,
//! when a scan arrives, [`ScanMatchSlam::add_scan`] with its points in the
//! `youBot_center` frame; [`ScanMatchSlam::pose`] is the estimate.

use crate::degeneracy::ScanSystem;
use crate::error::{check_finite, EstimationError};
use crate::ndt::NdtMap;
use crate::odometry::{propagate, OdometryNoise};
use crate::pose::{between, compose, frame, Increment, Pose};
use crate::scan_normals::local_normals;
use nalgebra::{Matrix3, Vector3};
use simx_geometry::{angdiff, wrap_to_pi};

/// A hit with a local normal matches only a line within 30° of it.
const NORMAL_COS: f64 = 0.866;

/// Settings of the matcher.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanMatchConfig {
    /// Lower-left corner of the mapped area, world metres.
    pub origin: [f64; 2],
    /// Size of the mapped area, metres.
    pub size: [f64; 2],
    /// Cell side of the finest map, metres (each coarser level doubles it).
    /// Cells must be large enough to hold several hits of one surface.
    pub cell: f64,
    /// Number of pyramid levels.
    pub levels: usize,
    /// Gauss–Newton iterations per level.
    pub iterations: usize,
    /// Where the laser's rays start, in the `youBot_center` frame (the TRS
    /// scene's fastHokuyo sensors: (−0.000234, −0.23)), metres.
    pub sensor_origin: [f64; 2],
    /// Hits closer than this to the sensor are ignored, metres.
    pub min_range: f64,
    /// Radius of the neighbourhood along the scan that gives a hit its
    /// local normal ([`crate::scan_normals`]), metres (0: none, every hit
    /// may match any line it faces).
    pub normal_radius: f64,
    /// Assumed σ of a point's distance from its cell's line, metres.
    pub scan_sigma: f64,
    /// The odometry noise model of the prior.
    pub odometry: OdometryNoise,
    /// The map is extended once the pose moved this far since the last
    /// extension, metres …
    pub update_distance: f64,
    /// … or turned this much, radians.
    pub update_angle: f64,
    /// Translation information a scan must give along a direction for the
    /// match to move the pose along it (m⁻²; [`crate::degeneracy`]): below
    /// it the odometry's increment is kept there (0: never).
    pub min_information: f64,
    /// Odometry that moved less than this (metres) since the last match
    /// while it turned is a turn on the spot: the match corrects the
    /// heading only (0: never).
    pub turn_translation: f64,
}

impl ScanMatchConfig {
    /// Defaults for an area: 0.25 m and 0.5 m cells, and the youBot's laser.
    pub fn for_area(origin: [f64; 2], size: [f64; 2]) -> ScanMatchConfig {
        ScanMatchConfig {
            origin,
            size,
            cell: 0.25,
            levels: 2,
            iterations: 8,
            sensor_origin: [-0.000234, -0.23],
            min_range: 0.1,
            // Off by default: on the two-room test's noisy scans (1 % of
            // the range) the normals of 7 hits are rough and the test
            // costs more (mean RMS 0.029 → 0.032 m); `simx-explore --pose
            // slam`, on exact scans, turns it on.
            normal_radius: 0.0,
            scan_sigma: 0.02,
            // Looser than the slip itself: a prior as tight as the odometry's
            // true noise follows a systematic slip (3 % of every step, each
            // step within 1σ) instead of correcting it.
            odometry: OdometryNoise {
                per_metre: 0.06,
                per_radian: 0.05,
                heading_per_metre: 0.02,
                floor: [5e-4; 3],
            },
            update_distance: 0.1,
            update_angle: 0.1,
            // Off by default: on the two-room test (3 % slip, a match every
            // step) the weak information is real (far walls at grazing
            // angles) and discarding it, or a turn's translation, costs
            // more than the drag it avoids (mean RMS 0.029 → 0.033–0.05 m);
            // `simx-explore --pose slam` turns the second on.
            min_information: 0.0,
            turn_translation: 0.0,
        }
    }
}

/// The SLAM state: the map pyramid and the pose.
#[derive(Debug, Clone)]
pub struct ScanMatchSlam {
    config: ScanMatchConfig,
    /// Per level, two maps: one on the grid and one shifted by half a cell
    /// in x and y (the overlapping grids of Biber & Straßer), so that a point
    /// near a corner of one map's cell still finds a line in the other's.
    maps: Vec<[NdtMap; 2]>,
    pose: Pose,
    /// The pose covariance: the last match's (the inverse of its
    /// Gauss–Newton Hessian), grown by the odometry since.
    prior: Matrix3<f64>,
    /// Pose at the last map extension, `None` before the first scan.
    last_insert: Option<Pose>,
    /// Pose after the last scan.
    last_scan: Pose,
}

impl ScanMatchSlam {
    /// Starts at `pose` with an empty map.
    pub fn new(config: ScanMatchConfig, pose: Pose) -> Result<ScanMatchSlam, EstimationError> {
        check_finite("initial pose", &pose)?;
        if config.levels == 0 || config.levels > 6 || config.scan_sigma <= 0.0 {
            return Err(EstimationError::BadParameter {
                what: "levels / scan_sigma",
                rule: "1–6 levels, σ > 0",
            });
        }
        let mut maps = Vec::with_capacity(config.levels);
        for l in 0..config.levels {
            let cell = config.cell * (1 << l) as f64;
            let shifted = [config.origin[0] - 0.5 * cell, config.origin[1] - 0.5 * cell];
            let size = [config.size[0] + cell, config.size[1] + cell];
            maps.push([
                NdtMap::new(config.origin, config.size, cell)?,
                NdtMap::new(shifted, size, cell)?,
            ]);
        }
        Ok(ScanMatchSlam {
            config,
            maps,
            pose,
            prior: Matrix3::zeros(),
            last_insert: None,
            last_scan: pose,
        })
    }

    /// The pose estimate.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The pose covariance (x, y, yaw): the last match's, the inverse of its
    /// Gauss–Newton Hessian, grown by the odometry since.
    pub fn covariance(&self) -> Matrix3<f64> {
        self.prior
    }

    /// The finest map.
    pub fn map(&self) -> &NdtMap {
        &self.maps[0][0]
    }

    /// Moves the estimate by an odometry increment.
    pub fn predict(&mut self, inc: Increment) -> Result<(), EstimationError> {
        check_finite("odometry increment", &inc)?;
        let v = self.config.odometry.covariance(inc);
        self.prior = propagate(self.pose, inc, &self.prior, &v);
        self.pose = compose(self.pose, inc);
        Ok(())
    }

    /// Matches a scan (points in the `youBot_center` frame, `hits` true where
    /// a ray hit something) against the map, from the predicted pose, and
    /// extends the map. Returns the new pose estimate.
    pub fn add_scan(
        &mut self,
        points: &[[f64; 2]],
        hits: &[bool],
    ) -> Result<Pose, EstimationError> {
        let so = self.config.sensor_origin;
        let min2 = self.config.min_range * self.config.min_range;
        let pts: Vec<[f64; 2]> = points
            .iter()
            .zip(hits)
            .filter(|(p, h)| **h && p[0].is_finite() && p[1].is_finite())
            .map(|(p, _)| *p)
            .filter(|p| (p[0] - so[0]) * (p[0] - so[0]) + (p[1] - so[1]) * (p[1] - so[1]) >= min2)
            .collect();
        if self.last_insert.is_some() && pts.len() >= 10 {
            let normals = if self.config.normal_radius > 0.0 {
                local_normals(&pts, self.config.normal_radius)
            } else {
                vec![None; pts.len()]
            };
            let predicted = self.pose;
            let omega = (self.prior + Matrix3::from_diagonal_element(1e-12))
                .try_inverse()
                .ok_or(EstimationError::Singular {
                    what: "odometry covariance",
                })?;
            let odometry = between(self.last_scan, predicted);
            let turning = libm::hypot(odometry[0], odometry[1]) < self.config.turn_translation
                && odometry[2] != 0.0;
            let mut hessian = omega;
            for level in (0..self.maps.len()).rev() {
                for _ in 0..self.config.iterations {
                    let (h, more) =
                        self.gauss_newton_step(level, (&pts, &normals), predicted, &omega, turning);
                    hessian = h;
                    if !more {
                        break;
                    }
                }
            }
            if let Some(cov) = hessian.try_inverse() {
                self.prior = (cov + cov.transpose()) * 0.5;
            }
        }
        let moved = self.last_insert.is_none_or(|last| {
            libm::hypot(self.pose[0] - last[0], self.pose[1] - last[1])
                >= self.config.update_distance
                || angdiff(self.pose[2], last[2]).abs() >= self.config.update_angle
        });
        if moved {
            self.insert(&pts);
            self.last_insert = Some(self.pose);
        }
        self.last_scan = self.pose;
        Ok(self.pose)
    }

    /// One Gauss–Newton step on `level`: the scan's system, without what it
    /// does not constrain (only its heading on a turn on the spot), plus
    /// the prior. Returns the Hessian and false once the step is negligible.
    fn gauss_newton_step(
        &mut self,
        level: usize,
        scan: (&[[f64; 2]], &[Option<[f64; 2]>]),
        predicted: Pose,
        omega: &Matrix3<f64>,
        turning: bool,
    ) -> (Matrix3<f64>, bool) {
        let scan = self.scan_system(level, scan.0, scan.1);
        let scan = if turning {
            scan.rotation_only()
        } else {
            scan.without_weak_translation(self.config.min_information)
        };
        let e = Vector3::new(
            predicted[0] - self.pose[0],
            predicted[1] - self.pose[1],
            angdiff(predicted[2], self.pose[2]),
        );
        let h = scan.h + omega;
        let b = scan.b + omega * e;
        let Some(step) = h.try_inverse().map(|hi| hi * b) else {
            return (h, false);
        };
        if !step.iter().all(|v| v.is_finite()) {
            return (h, false);
        }
        // A bounded step: a bad association cannot throw the pose far.
        let step = step.map(|v| v.clamp(-0.1, 0.1));
        self.pose = [
            self.pose[0] + step[0],
            self.pose[1] + step[1],
            wrap_to_pi(self.pose[2] + step[2]),
        ];
        (
            h,
            step[0].abs() + step[1].abs() > 1e-6 || step[2].abs() > 1e-6,
        )
    }

    /// The scan's normal equations at the current pose on `level`, the
    /// points associated afresh with their cells' lines (residuals beyond
    /// half a cell, or seen from behind its line, ignored).
    fn scan_system(
        &self,
        level: usize,
        pts: &[[f64; 2]],
        normals: &[Option<[f64; 2]>],
    ) -> ScanSystem {
        let placed = frame(self.pose);
        let (s, c) = (placed.rotation.sin, placed.rotation.cos);
        let w = 1.0 / (self.config.scan_sigma * self.config.scan_sigma);
        let gate = 0.5 * self.maps[level][0].cell();
        let sensor = placed.to_world(self.config.sensor_origin);
        let mut h = Matrix3::zeros();
        let mut b = Vector3::zeros();
        for (p, normal) in pts.iter().zip(normals) {
            let q = placed.to_world(*p);
            let normal = normal.map(|n| [c * n[0] - s * n[1], s * n[0] + c * n[1]]);
            for patch in self.maps[level].iter().filter_map(|m| m.patch(q, sensor)) {
                let n = patch.normal;
                let r = n[0] * (q[0] - patch.mean[0]) + n[1] * (q[1] - patch.mean[1]);
                let along = normal.is_none_or(|m| (m[0] * n[0] + m[1] * n[1]).abs() >= NORMAL_COS);
                if r.abs() > gate || !along {
                    continue;
                }
                let j = Vector3::new(
                    n[0],
                    n[1],
                    n[0] * (-s * p[0] - c * p[1]) + n[1] * (c * p[0] - s * p[1]),
                );
                h += j * j.transpose() * w;
                b -= j * (r * w);
            }
        }
        ScanSystem { h, b }
    }

    /// Adds the scan at the current pose to every level.
    fn insert(&mut self, pts: &[[f64; 2]]) {
        let placed = frame(self.pose);
        let sensor = placed.to_world(self.config.sensor_origin);
        for p in pts {
            let q = placed.to_world(*p);
            for map in self.maps.iter_mut().flatten() {
                map.add(q, sensor);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::World;

    /// A corridor along x, 2 m wide, its ends out of the laser's range:
    /// the scans pin y and the heading, never x.
    fn corridor() -> World {
        World {
            walls: vec![([-15.0, -1.0], [15.0, -1.0]), ([-15.0, 1.0], [15.0, 1.0])],
            cylinders: Vec::new(),
        }
    }

    #[test]
    fn along_a_corridor_the_estimate_follows_odometry_and_across_it_the_scans() {
        let world = corridor();
        // Yaw π/2: body −y, the way the youBot drives, is world +x.
        let start = [-5.0, 0.0, std::f64::consts::FRAC_PI_2];
        let config = ScanMatchConfig {
            min_information: 1e4,
            ..ScanMatchConfig::for_area([-16.0, -3.0], [32.0, 6.0])
        };
        let mut slam = ScanMatchSlam::new(config, start).unwrap();
        let first = world.scan(start, None);
        slam.add_scan(&first.points, &first.hits).unwrap();
        let (mut truth, mut odometry) = (start, start);
        for _ in 0..60 {
            // The wheels report 5 cm; the base makes 4.85 cm and creeps 2 mm
            // sideways (towards +y).
            let reported = [0.0, -0.05, 0.0];
            truth = compose(truth, [-0.002, -0.0485, 0.0]);
            odometry = compose(odometry, reported);
            slam.predict(reported).unwrap();
            let scan = world.scan(truth, None);
            slam.add_scan(&scan.points, &scan.hits).unwrap();
        }
        let p = slam.pose();
        assert!(
            (odometry[0] - truth[0]).abs() > 0.08,
            "the slip must matter"
        );
        assert!(
            (p[0] - odometry[0]).abs() < 0.01,
            "along: {} vs odometry {}",
            p[0],
            odometry[0]
        );
        assert!(
            (p[1] - truth[1]).abs() < 0.01 && (odometry[1] - truth[1]).abs() > 0.1,
            "across: {} vs {} (odometry {})",
            p[1],
            truth[1],
            odometry[1]
        );
        assert!(slam.covariance()[(0, 0)] > 10.0 * slam.covariance()[(1, 1)]);
    }

    #[test]
    fn a_turn_on_the_spot_keeps_the_odometry_position() {
        let world = World::two_rooms();
        let start = [-3.0, -2.5, 0.0];
        let config = ScanMatchConfig {
            turn_translation: 0.01,
            ..ScanMatchConfig::for_area([-6.0, -5.0], [12.0, 10.0])
        };
        let mut slam = ScanMatchSlam::new(config, start).unwrap();
        let first = world.scan(start, None);
        slam.add_scan(&first.points, &first.hits).unwrap();
        let mut truth = start;
        for _ in 0..20 {
            // Reported 0.05 rad, turned 0.052 rad, and the scans are noisy.
            truth = compose(truth, [0.0, 0.0, 0.052]);
            slam.predict([0.0, 0.0, 0.05]).unwrap();
            let mut rng = rand::SeedableRng::seed_from_u64(3);
            let scan = world.scan(truth, Some(&mut rng));
            slam.add_scan(&scan.points, &scan.hits).unwrap();
        }
        let p = slam.pose();
        assert!(
            libm::hypot(p[0] - start[0], p[1] - start[1]) < 1e-3,
            "{p:?}"
        );
        assert!(
            angdiff(p[2], truth[2]).abs()
                < angdiff(compose(start, [0.0, 0.0, 1.0])[2], truth[2]).abs()
        );
    }
}
