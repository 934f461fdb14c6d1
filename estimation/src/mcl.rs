//! Monte Carlo localisation on a known occupancy map (Thrun, Burgard & Fox,
//! *Probabilistic Robotics*, ch. 8; the weighting of Corke's
//! `ParticleFilter.m` replaced by a likelihood field of the scan, §6.4).
//!
//! Per step: [`Mcl::predict`] with the odometry increment (each particle
//! moved by a noisy copy, drawn from [`OdometryNoise`]); per scan:
//! [`Mcl::update`] with the points in the `youBot_center` frame, which
//! weights the particles by the likelihood field at a subset of the beams'
//! end points, and resamples (systematic resampling, with a little
//! roughening) when the effective sample size falls below
//! [`MclConfig::resample_below`].
//! [`Mcl::estimate`] gives the weighted mean and spread.

use crate::error::{check_finite, EstimationError};
use crate::kld::KldSampling;
use crate::likelihood::{LikelihoodField, MapCell, OccupancyMap};
use crate::odometry::OdometryNoise;
use crate::pose::{compose, Increment, Pose};
use crate::random::standard_normal;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use simx_geometry::{angdiff, wrap_to_pi};

/// Settings of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MclConfig {
    /// Number of particles.
    pub particles: usize,
    /// Beams used per update (evenly spread over the hits).
    pub beams: usize,
    /// Odometry noise of each particle's motion.
    pub odometry: OdometryNoise,
    /// Roughening after a resampling: σ of x, y (m) and θ (rad).
    pub jitter: [f64; 3],
    /// Beams are taken as independent; their log-likelihoods are scaled by
    /// this (< 1) since neighbouring beams are not.
    pub beam_weight: f64,
    /// Recovery from a wrong mode (a simplified augmented MCL, Probabilistic
    /// Robotics §8.3.5): when even the best particle's mean log-likelihood
    /// per beam is below this, a resampling replaces
    /// [`MclConfig::inject_fraction`] of the particles by uniform ones (only
    /// for a filter made by [`Mcl::global`]).
    pub inject_below: f64,
    /// Fraction of particles replaced, see [`MclConfig::inject_below`].
    pub inject_fraction: f64,
    /// Resample when the effective sample size falls below this fraction
    /// of the particles. Low (0.05): the weights gather the evidence of
    /// several scans before the cloud collapses, which keeps a global
    /// localisation from settling on the first plausible mode (6 → 7 of 10
    /// starts against 0.5).
    pub resample_below: f64,
    /// Adapt the number of particles at each resampling by KLD-sampling
    /// ([`crate::kld`]), between its minimum and [`MclConfig::particles`]
    /// (which a global filter starts with); `None`: always `particles`.
    pub kld: Option<KldSampling>,
}

impl Default for MclConfig {
    /// 3000 particles, 40 beams, 2 cm / 1° roughening.
    fn default() -> MclConfig {
        MclConfig {
            particles: 3000,
            beams: 40,
            odometry: OdometryNoise {
                per_metre: 0.1,
                per_radian: 0.1,
                heading_per_metre: 0.05,
                floor: [2e-3, 2e-3, 2e-3],
            },
            jitter: [0.02, 0.02, 1.0f64.to_radians()],
            beam_weight: 0.2,
            inject_below: -0.5,
            inject_fraction: 0.1,
            resample_below: 0.05,
            kld: None,
        }
    }
}

/// The weighted mean pose and its spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Weighted mean (circular mean for θ).
    pub pose: Pose,
    /// Weighted RMS distance of the particles from the mean, metres.
    pub spread: f64,
    /// Weighted RMS heading difference from the mean, radians.
    pub heading_spread: f64,
}

/// The filter.
#[derive(Debug, Clone)]
pub struct Mcl {
    config: MclConfig,
    field: LikelihoodField,
    particles: Vec<Pose>,
    /// Normalised weights.
    weights: Vec<f64>,
    /// Free cell centres and the cell side, for uniform draws (global only).
    free: Vec<[f64; 2]>,
    cell: f64,
    /// The best particle's mean log-likelihood per beam at the last update.
    best_fit: f64,
}

/// A pose uniform over a cell of `free` (side `cell`) and in heading.
fn uniform_pose(free: &[[f64; 2]], cell: f64, rng: &mut ChaCha8Rng) -> Pose {
    let c = free[rng.random_range(0..free.len())];
    [
        c[0] + cell * (rng.random::<f64>() - 0.5),
        c[1] + cell * (rng.random::<f64>() - 0.5),
        wrap_to_pi(2.0 * std::f64::consts::PI * rng.random::<f64>()),
    ]
}

impl Mcl {
    /// Global localisation: particles uniform over the free cells of `map`
    /// and uniform in heading. `field` is `map`'s likelihood field.
    pub fn global(
        map: &OccupancyMap,
        field: LikelihoodField,
        config: MclConfig,
        rng: &mut ChaCha8Rng,
    ) -> Result<Mcl, EstimationError> {
        let free: Vec<[f64; 2]> = (0..map.cells.len())
            .filter(|&i| map.cells[i] == MapCell::Free)
            .map(|i| map.centre(i % map.cols, i / map.cols))
            .collect();
        if free.is_empty() || config.particles == 0 {
            return Err(EstimationError::EmptyMap);
        }
        let cell = 1.0 / map.resolution;
        let particles = (0..config.particles)
            .map(|_| uniform_pose(&free, cell, rng))
            .collect();
        let weights = vec![1.0 / config.particles as f64; config.particles];
        Ok(Mcl {
            weights,
            config,
            field,
            particles,
            free,
            cell,
            best_fit: 0.0,
        })
    }

    /// Tracking from a known pose: all particles at `pose`.
    pub fn at(
        pose: Pose,
        field: LikelihoodField,
        config: MclConfig,
    ) -> Result<Mcl, EstimationError> {
        check_finite("initial pose", &pose)?;
        if config.particles == 0 {
            return Err(EstimationError::BadParameter {
                what: "particles",
                rule: "at least 1",
            });
        }
        let weights = vec![1.0 / config.particles as f64; config.particles];
        let particles = vec![pose; config.particles];
        Ok(Mcl {
            weights,
            particles,
            config,
            field,
            free: Vec::new(),
            cell: 0.0,
            best_fit: 0.0,
        })
    }

    /// The particles.
    pub fn particles(&self) -> &[Pose] {
        &self.particles
    }

    /// Moves every particle by a noisy copy of the odometry increment.
    pub fn predict(&mut self, inc: Increment, rng: &mut ChaCha8Rng) -> Result<(), EstimationError> {
        check_finite("odometry increment", &inc)?;
        let v = self.config.odometry.covariance(inc);
        let sd = [
            libm::sqrt(v[(0, 0)]),
            libm::sqrt(v[(1, 1)]),
            libm::sqrt(v[(2, 2)]),
        ];
        for p in &mut self.particles {
            let noisy = [
                inc[0] + sd[0] * standard_normal(rng),
                inc[1] + sd[1] * standard_normal(rng),
                inc[2] + sd[2] * standard_normal(rng),
            ];
            *p = compose(*p, noisy);
        }
        Ok(())
    }

    /// Weights the particles by the scan (points in the `youBot_center`
    /// frame, `hits` true where a ray hit something) and resamples if the
    /// effective sample size fell below half.
    pub fn update(
        &mut self,
        points: &[[f64; 2]],
        hits: &[bool],
        rng: &mut ChaCha8Rng,
    ) -> Result<(), EstimationError> {
        let hit_points: Vec<[f64; 2]> = points
            .iter()
            .zip(hits)
            .filter(|(p, h)| **h && p[0].is_finite() && p[1].is_finite())
            .map(|(p, _)| *p)
            .collect();
        if hit_points.is_empty() {
            return Ok(());
        }
        let step = (hit_points.len() as f64 / self.config.beams.max(1) as f64).max(1.0);
        let beams: Vec<[f64; 2]> = (0..self.config.beams.min(hit_points.len()))
            .map(|k| hit_points[((k as f64 * step) as usize).min(hit_points.len() - 1)])
            .collect();
        let fits: Vec<f64> = self
            .particles
            .iter()
            .map(|p| {
                let (sn, cs) = libm::sincos(p[2]);
                beams
                    .iter()
                    .map(|b| {
                        self.field
                            .at([p[0] + cs * b[0] - sn * b[1], p[1] + sn * b[0] + cs * b[1]])
                    })
                    .sum::<f64>()
            })
            .collect();
        self.best_fit = fits.iter().copied().fold(f64::NEG_INFINITY, f64::max) / beams.len() as f64;
        let logs: Vec<f64> = fits
            .iter()
            .zip(&self.weights)
            .map(|(f, w)| libm::log(*w) + self.config.beam_weight * f)
            .collect();
        let top = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut total = 0.0;
        for (w, l) in self.weights.iter_mut().zip(&logs) {
            *w = libm::exp(l - top);
            total += *w;
        }
        for w in &mut self.weights {
            *w /= total;
        }
        let n_eff = 1.0 / self.weights.iter().map(|w| w * w).sum::<f64>();
        if n_eff < self.config.resample_below * self.particles.len() as f64 {
            self.resample(rng);
        }
        Ok(())
    }

    /// The best particle's mean log-likelihood per beam at the last update.
    pub fn best_fit(&self) -> f64 {
        self.best_fit
    }

    /// Systematic (low-variance) resampling, then roughening; and uniform
    /// particles injected if the best fit is poor. With KLD-sampling the
    /// new count is the bound for the bins a full-size resampling occupies.
    fn resample(&mut self, rng: &mut ChaCha8Rng) {
        let full = self
            .config
            .kld
            .map_or(self.particles.len(), |_| self.config.particles);
        let mut chosen = self.systematic(full, rng);
        if let Some(kld) = self.config.kld {
            let n = kld.sample_size(kld.occupied_bins(&chosen), full);
            if n < full {
                chosen = self.systematic(n, rng);
            }
        }
        let n = chosen.len();
        let inject = if !self.free.is_empty() && self.best_fit < self.config.inject_below {
            (self.config.inject_fraction.clamp(0.0, 1.0) * n as f64) as usize
        } else {
            0
        };
        let j = self.config.jitter;
        let mut out: Vec<Pose> = chosen
            .iter()
            .map(|p| {
                [
                    p[0] + j[0] * standard_normal(rng),
                    p[1] + j[1] * standard_normal(rng),
                    wrap_to_pi(p[2] + j[2] * standard_normal(rng)),
                ]
            })
            .collect();
        for p in out.iter_mut().take(inject) {
            *p = uniform_pose(&self.free, self.cell, rng);
        }
        self.particles = out;
        self.weights = vec![1.0 / n as f64; n];
    }

    /// `n` particles drawn by systematic resampling (one uniform draw).
    fn systematic(&self, n: usize, rng: &mut ChaCha8Rng) -> Vec<Pose> {
        let m = self.particles.len();
        let start: f64 = rng.random::<f64>() / n as f64;
        let mut out = Vec::with_capacity(n);
        let (mut i, mut cumulative) = (0, self.weights[0]);
        for k in 0..n {
            let u = start + k as f64 / n as f64;
            while u > cumulative && i + 1 < m {
                i += 1;
                cumulative += self.weights[i];
            }
            out.push(self.particles[i]);
        }
        out
    }

    /// The weighted mean and spread of the particles.
    pub fn estimate(&self) -> Estimate {
        let (mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0);
        for (p, w) in self.particles.iter().zip(&self.weights) {
            x += w * p[0];
            y += w * p[1];
            let (ps, pc) = libm::sincos(p[2]);
            s += w * ps;
            c += w * pc;
        }
        let yaw = libm::atan2(s, c);
        let (mut d2, mut h2) = (0.0, 0.0);
        for (p, w) in self.particles.iter().zip(&self.weights) {
            d2 += w * ((p[0] - x) * (p[0] - x) + (p[1] - y) * (p[1] - y));
            h2 += w * angdiff(p[2], yaw) * angdiff(p[2], yaw);
        }
        Estimate {
            pose: [x, y, yaw],
            spread: libm::sqrt(d2),
            heading_spread: libm::sqrt(h2),
        }
    }
}
