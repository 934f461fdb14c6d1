//! An extended Kalman filter on range-bearing landmark observations:
//! localisation on a known landmark map, and EKF-SLAM (Corke's `EKF.m`,
//! RVC §6.2–6.4).
//!
//! The state is `[x, y, θ]` of the robot, followed in SLAM by `[xᵢ, yᵢ]` of
//! each landmark. Prediction moves the robot by an odometry increment
//! ([`crate::pose::compose`]) with `P⁻ = Fx·P·Fxᵀ + Fv·V·Fvᵀ` on the robot
//! block and `Fx·Pvm` on its cross terms. An observation is associated with
//! the landmark of least Mahalanobis distance inside the χ² gate (nearest
//! neighbour, each landmark at most once per scan), and updates the state
//! with `H = [Hx, 0…, Hp, …0]` in the Joseph form. In SLAM, an observation
//! far outside every gate initialises a new landmark with `g(x, z)` and
//! `P_ext = M·blkdiag(P, W)·Mᵀ`, without an update on first sighting.
//! Unlike `RangeBearingSensor.h` in the toolbox, predictions carry no noise.
//!
//! With [`EkfConfig::calibration`] the robot's state gains the odometry's
//! systematic errors `[s, k, δ]` ([`crate::calibration`]) after `[x, y, θ]`,
//! before the landmarks: prediction moves by the corrected increment, with
//! `F = [Fx, Fv·J; 0, I]` on the robot and calibration block.

use crate::calibration::{self, CalibrationPrior};
use crate::chi2;
use crate::error::{check_finite, EstimationError};
use crate::pose::{compose, compose_jacobians, Increment, Pose};
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, SMatrix};
use simx_geometry::{angdiff, wrap_to_pi};

/// A landmark observation relative to `youBot_center`: range (m) and bearing
/// (rad, from the body +x axis, counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeBearing {
    /// Distance, metres.
    pub range: f64,
    /// Bearing, radians.
    pub bearing: f64,
}

/// Settings of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfConfig {
    /// Observation covariance W (range m², bearing rad²).
    pub sensor: Matrix2<f64>,
    /// Probability of the association gate: an observation updates a
    /// landmark only if its Mahalanobis distance² is below χ²₂(gate).
    pub gate: f64,
    /// SLAM: an observation whose distance² to every landmark exceeds
    /// χ²₂(new_landmark) starts a new landmark (between the two it is dropped
    /// as ambiguous).
    pub new_landmark: f64,
    /// Estimate the odometry's systematic errors (travel scale, turn
    /// scale, drift) from this prior; `None` trusts the odometry to be
    /// unbiased.
    pub calibration: Option<CalibrationPrior>,
}

impl Default for EkfConfig {
    /// W = diag(0.02 m, 1°)², a 99 % gate, a 99.99 % new-landmark bound,
    /// no calibration.
    fn default() -> EkfConfig {
        let b = 1.0f64.to_radians();
        EkfConfig {
            sensor: Matrix2::new(0.02 * 0.02, 0.0, 0.0, b * b),
            gate: 0.99,
            new_landmark: 0.9999,
            calibration: None,
        }
    }
}

/// What [`Ekf::update`] did with each observation, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Association {
    /// Updated the landmark of this index, with this Mahalanobis distance².
    Matched(usize, f64),
    /// SLAM: started the landmark of this index.
    New(usize),
    /// Outside the gate but not far enough to be new, or no map: ignored.
    Rejected,
}

/// The filter.
#[derive(Debug, Clone)]
pub struct Ekf {
    config: EkfConfig,
    x: DVector<f64>,
    p: DMatrix<f64>,
    /// Known landmarks (localisation); `None` in SLAM.
    map: Option<Vec<[f64; 2]>>,
    /// Where the landmarks start in the state: 3, or 3 + [`calibration::STATES`].
    base: usize,
    gate: f64,
    new_landmark: f64,
}

/// The predicted observation of landmark `m` from `pose` and its Jacobians
/// `(Hx, Hp)` (RangeBearingSensor.m's `h`, `Hx`, `Hp`).
pub fn observe(pose: Pose, m: [f64; 2]) -> (RangeBearing, SMatrix<f64, 2, 3>, Matrix2<f64>) {
    let (dx, dy) = (m[0] - pose[0], m[1] - pose[1]);
    let r2 = dx * dx + dy * dy;
    let r = libm::sqrt(r2);
    let z = RangeBearing {
        range: r,
        bearing: wrap_to_pi(libm::atan2(dy, dx) - pose[2]),
    };
    let hx = SMatrix::<f64, 2, 3>::new(-dx / r, -dy / r, 0.0, dy / r2, -dx / r2, -1.0);
    let hp = Matrix2::new(dx / r, dy / r, -dy / r2, dx / r2);
    (z, hx, hp)
}

impl Ekf {
    fn new(
        pose: Pose,
        p0: Matrix3<f64>,
        map: Option<Vec<[f64; 2]>>,
        config: EkfConfig,
    ) -> Result<Ekf, EstimationError> {
        check_finite("initial pose", &pose)?;
        check_finite("initial covariance", p0.as_slice())?;
        check_finite("sensor covariance", config.sensor.as_slice())?;
        let prior = config.calibration.map(|c| c.covariance()).transpose()?;
        let base = 3 + prior.map_or(0, |_| calibration::STATES);
        let mut p = DMatrix::zeros(base, base);
        p.view_mut((0, 0), (3, 3)).copy_from(&p0);
        if let Some(prior) = prior {
            p.view_mut((3, 3), (3, 3)).copy_from(&prior);
        }
        let mut x = DVector::zeros(base);
        x.rows_mut(0, 3).copy_from_slice(&pose);
        Ok(Ekf {
            gate: chi2::quantile(2, config.gate)?,
            new_landmark: chi2::quantile(2, config.new_landmark)?,
            config,
            x,
            p,
            map,
            base,
        })
    }

    /// Map-based localisation from `pose` (covariance `p0`) on known
    /// landmarks (world x, y).
    pub fn localisation(
        pose: Pose,
        p0: Matrix3<f64>,
        map: Vec<[f64; 2]>,
        config: EkfConfig,
    ) -> Result<Ekf, EstimationError> {
        for m in &map {
            check_finite("landmark", m)?;
        }
        Ekf::new(pose, p0, Some(map), config)
    }

    /// EKF-SLAM from `pose` (covariance `p0`), with no landmark yet.
    pub fn slam(pose: Pose, p0: Matrix3<f64>, config: EkfConfig) -> Result<Ekf, EstimationError> {
        Ekf::new(pose, p0, None, config)
    }

    /// The robot's pose estimate.
    pub fn pose(&self) -> Pose {
        [self.x[0], self.x[1], self.x[2]]
    }

    /// The robot's pose covariance.
    pub fn pose_covariance(&self) -> Matrix3<f64> {
        self.p.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// The estimated systematic odometry errors `[s, k, δ]` (travel scale,
    /// turn scale, drift rad/m), if the filter calibrates.
    pub fn calibration(&self) -> Option<[f64; 3]> {
        (self.base > 3).then(|| [self.x[3], self.x[4], self.x[5]])
    }

    /// The full state covariance (robot, calibration if any, then
    /// landmarks in SLAM).
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// The landmarks: the known map, or the SLAM estimates.
    pub fn landmarks(&self) -> Vec<[f64; 2]> {
        match &self.map {
            Some(m) => m.clone(),
            None => (0..(self.x.len() - self.base) / 2)
                .map(|i| self.landmark(i))
                .collect(),
        }
    }

    fn landmark(&self, i: usize) -> [f64; 2] {
        match &self.map {
            Some(m) => m[i],
            None => [self.x[self.base + 2 * i], self.x[self.base + 1 + 2 * i]],
        }
    }

    fn landmark_count(&self) -> usize {
        self.map
            .as_ref()
            .map_or((self.x.len() - self.base) / 2, Vec::len)
    }

    /// Prediction by an odometry increment `inc` of covariance `v` (the
    /// random part of its error; the systematic part is the calibration's).
    pub fn predict(&mut self, inc: Increment, v: &Matrix3<f64>) -> Result<(), EstimationError> {
        check_finite("odometry increment", &inc)?;
        check_finite("odometry covariance", v.as_slice())?;
        let pose = self.pose();
        let (b, n) = (self.base, self.x.len());
        let (moved, dbias) = match self.calibration() {
            Some(bias) => calibration::correct(inc, bias),
            None => (inc, Matrix3::zeros()),
        };
        let (fx, fv) = compose_jacobians(pose, moved);
        let fv = Matrix3::from_fn(|i, j| fv[i][j]);
        // F on the robot (and calibration) block, G the noise's Jacobian.
        let mut f = DMatrix::identity(b, b);
        f.view_mut((0, 0), (3, 3))
            .copy_from(&Matrix3::from_fn(|i, j| fx[i][j]));
        if b > 3 {
            f.view_mut((0, 3), (3, b - 3)).copy_from(&(fv * dbias));
        }
        let mut g = DMatrix::zeros(b, 3);
        g.view_mut((0, 0), (3, 3)).copy_from(&fv);
        let prr = &f * self.p.view((0, 0), (b, b)) * f.transpose() + &g * v * g.transpose();
        if n > b {
            let prm = &f * self.p.view((0, b), (b, n - b));
            self.p.view_mut((0, b), (b, n - b)).copy_from(&prm);
            self.p
                .view_mut((b, 0), (n - b, b))
                .copy_from(&prm.transpose());
        }
        self.p
            .view_mut((0, 0), (b, b))
            .copy_from(&((&prr + prr.transpose()) * 0.5));
        let next = compose(pose, moved);
        self.x.rows_mut(0, 3).copy_from_slice(&next);
        Ok(())
    }

    /// The innovation of `z` against landmark `i`, its covariance S and the
    /// observation Jacobian H (2 × state size).
    fn innovation(
        &self,
        i: usize,
        z: RangeBearing,
    ) -> (nalgebra::Vector2<f64>, Matrix2<f64>, DMatrix<f64>) {
        let (zh, hx, hp) = observe(self.pose(), self.landmark(i));
        let nu = nalgebra::Vector2::new(z.range - zh.range, angdiff(z.bearing, zh.bearing));
        let mut h = DMatrix::zeros(2, self.x.len());
        h.view_mut((0, 0), (2, 3)).copy_from(&hx);
        if self.map.is_none() {
            h.view_mut((0, self.base + 2 * i), (2, 2)).copy_from(&hp);
        }
        let s = &h * &self.p * h.transpose() + self.config.sensor;
        (nu, Matrix2::from_fn(|r, c| s[(r, c)]), h)
    }

    /// The Mahalanobis distance² of `z` to landmark `i`.
    pub fn distance2(&self, i: usize, z: RangeBearing) -> Result<f64, EstimationError> {
        let (nu, s, _) = self.innovation(i, z);
        let si = s.try_inverse().ok_or(EstimationError::Singular {
            what: "innovation covariance",
        })?;
        Ok((nu.transpose() * si * nu)[(0, 0)])
    }

    /// Updates with observation `z` of landmark `i` (known association),
    /// Joseph form. Returns the Mahalanobis distance² of the innovation.
    pub fn update_landmark(&mut self, i: usize, z: RangeBearing) -> Result<f64, EstimationError> {
        check_finite("observation", &[z.range, z.bearing])?;
        if i >= self.landmark_count() {
            return Err(EstimationError::BadParameter {
                what: "landmark index",
                rule: "below the landmark count",
            });
        }
        let (nu, s, h) = self.innovation(i, z);
        let si = s.try_inverse().ok_or(EstimationError::Singular {
            what: "innovation covariance",
        })?;
        let sid = DMatrix::from_fn(2, 2, |r, c| si[(r, c)]);
        let nud = DVector::from_column_slice(nu.as_slice());
        let k = &self.p * h.transpose() * &sid;
        self.x += &k * &nud;
        self.x[2] = wrap_to_pi(self.x[2]);
        let n = self.x.len();
        let ikh = DMatrix::identity(n, n) - &k * &h;
        let w = DMatrix::from_fn(2, 2, |r, c| self.config.sensor[(r, c)]);
        let p = &ikh * &self.p * ikh.transpose() + &k * w * k.transpose();
        self.p = (&p + p.transpose()) * 0.5;
        Ok((nu.transpose() * si * nu)[(0, 0)])
    }

    /// SLAM: appends the landmark seen as `z` from the current pose.
    pub fn add_landmark(&mut self, z: RangeBearing) -> Result<usize, EstimationError> {
        check_finite("observation", &[z.range, z.bearing])?;
        if self.map.is_some() {
            return Err(EstimationError::BadParameter {
                what: "add_landmark",
                rule: "used in SLAM only",
            });
        }
        let pose = self.pose();
        let (s, c) = libm::sincos(pose[2] + z.bearing);
        let gx = SMatrix::<f64, 2, 3>::new(1.0, 0.0, -z.range * s, 0.0, 1.0, z.range * c);
        let gz = Matrix2::new(c, -z.range * s, s, z.range * c);
        let n = self.x.len();
        let pxv = self.p.view((0, 0), (n, 3)) * gx.transpose();
        let pnn =
            gx * self.pose_covariance() * gx.transpose() + gz * self.config.sensor * gz.transpose();
        let mut p = DMatrix::zeros(n + 2, n + 2);
        p.view_mut((0, 0), (n, n)).copy_from(&self.p);
        p.view_mut((0, n), (n, 2)).copy_from(&pxv);
        p.view_mut((n, 0), (2, n)).copy_from(&pxv.transpose());
        p.view_mut((n, n), (2, 2)).copy_from(&pnn);
        self.p = p;
        self.x = self.x.clone().insert_rows(n, 2, 0.0);
        self.x[n] = pose[0] + z.range * c;
        self.x[n + 1] = pose[1] + z.range * s;
        Ok((n - self.base) / 2)
    }

    /// One scan's observations: nearest-neighbour association inside the
    /// gate (each landmark used once), sequential updates, and in SLAM new
    /// landmarks for observations far from every known one.
    pub fn update(
        &mut self,
        observations: &[RangeBearing],
    ) -> Result<Vec<Association>, EstimationError> {
        let mut used = vec![false; self.landmark_count()];
        let mut out = Vec::with_capacity(observations.len());
        for &z in observations {
            check_finite("observation", &[z.range, z.bearing])?;
            let mut best: Option<(usize, f64)> = None;
            let mut nearest = f64::INFINITY;
            for (i, taken) in used.iter().enumerate() {
                let d2 = self.distance2(i, z)?;
                nearest = nearest.min(d2);
                if !taken && d2 < self.gate && best.is_none_or(|(_, b)| d2 < b) {
                    best = Some((i, d2));
                }
            }
            let a = match best {
                Some((i, _)) => {
                    used[i] = true;
                    Association::Matched(i, self.update_landmark(i, z)?)
                }
                None if self.map.is_none() && nearest > self.new_landmark => {
                    used.push(true);
                    Association::New(self.add_landmark(z)?)
                }
                None => Association::Rejected,
            };
            out.push(a);
        }
        Ok(out)
    }
}
