//! KLD-sampling (Fox, "Adapting the sample size in particle filters
//! through KLD-sampling", *Int. J. Robotics Research* 22(12), 2003; the
//! `pf_resample_limit` of ROS's AMCL): as many particles as keep the
//! Kullback–Leibler divergence between the sample-based and the true
//! posterior below ε with probability 1 − δ, on a histogram of the pose.
//! A spread-out cloud (a global localisation's start) occupies many bins
//! and keeps many particles; a converged one occupies few and needs few.

use std::collections::BTreeSet;

use crate::pose::Pose;

/// The settings of KLD-sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KldSampling {
    /// Histogram bin sides: x, y (m) and θ (rad).
    pub bin: [f64; 3],
    /// The bound ε on the KL divergence.
    pub epsilon: f64,
    /// The upper 1 − δ quantile of the standard normal.
    pub z: f64,
    /// Fewest particles kept.
    pub min_particles: usize,
}

impl Default for KldSampling {
    /// AMCL's defaults: 0.5 m × 0.5 m × 10° bins, ε = 0.01, δ = 0.01
    /// (z = 2.326); at least 500 particles.
    fn default() -> KldSampling {
        KldSampling {
            bin: [0.5, 0.5, 10.0f64.to_radians()],
            epsilon: 0.01,
            z: 2.326,
            min_particles: 500,
        }
    }
}

impl KldSampling {
    /// The number of histogram bins `particles` occupy.
    pub fn occupied_bins(&self, particles: &[Pose]) -> usize {
        let key = |p: &Pose| {
            [0, 1, 2].map(|i| libm::floor(p[i] / self.bin[i].max(f64::MIN_POSITIVE)) as i64)
        };
        particles.iter().map(key).collect::<BTreeSet<_>>().len()
    }

    /// Fox's bound for `k` occupied bins (the Wilson–Hilferty form of the
    /// χ² quantile with k − 1 degrees of freedom, divided by 2ε), at least
    /// [`KldSampling::min_particles`] and at most `max`.
    pub fn sample_size(&self, k: usize, max: usize) -> usize {
        let min = self.min_particles.min(max);
        if k < 2 {
            return min;
        }
        let d = 2.0 / (9.0 * (k - 1) as f64);
        let cube = 1.0 - d + libm::sqrt(d) * self.z;
        let n = (k - 1) as f64 / (2.0 * self.epsilon) * cube * cube * cube;
        (libm::ceil(n) as usize).clamp(min, max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_grows_with_the_bins_and_is_clamped() {
        let k = KldSampling::default();
        assert_eq!(k.sample_size(1, 10_000), 500);
        // k = 100, ε = 0.01, z = 2.326: 99/0.02 · (1 − 2/891 + √(2/891)·2.326)³ ≈ 6,733.
        let n100 = k.sample_size(100, 100_000);
        assert_eq!(n100, 6_733);
        assert!(k.sample_size(200, 100_000) > n100);
        assert_eq!(k.sample_size(10_000, 20_000), 20_000);
        assert_eq!(k.sample_size(5, 300), 300, "min above max: max wins");
    }

    #[test]
    fn bins_are_counted_once_each() {
        let k = KldSampling::default();
        let near = [[0.1, 0.1, 0.01], [0.2, 0.3, 0.02], [0.4, 0.1, 0.1]];
        assert_eq!(k.occupied_bins(&near), 1);
        let apart = [
            [0.1, 0.1, 0.0],
            [0.6, 0.1, 0.0],
            [0.1, -0.1, 0.0],
            [0.1, 0.1, 0.5],
        ];
        assert_eq!(k.occupied_bins(&apart), 4);
    }
}
