//! Statistics of a metric over a configuration's runs.
//!
//! The values are sorted before anything is added up, so the figures do not
//! depend on the order the runs finished in, and two merges of the same
//! runs agree to the last bit. No transcendental function is used: the
//! 95 % interval's Student quantile comes from a table and, past 30 degrees
//! of freedom, the Cornish-Fisher expansion (Abramowitz & Stegun 26.7.5).

/// Figures of one metric over some runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    /// Runs with a value.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// The sample standard deviation (`n − 1`); `None` for one value.
    pub sd: Option<f64>,
    /// The 95 % confidence interval of the mean (Student's t); `None` for one
    /// value.
    pub ci95: Option<(f64, f64)>,
    /// The smallest value.
    pub min: f64,
    /// The first quartile.
    pub q1: f64,
    /// The median.
    pub median: f64,
    /// The third quartile.
    pub q3: f64,
    /// The largest value.
    pub max: f64,
}

impl Stats {
    /// The figures of `values` (finite numbers); `None` for none.
    pub fn of(values: &[f64]) -> Option<Stats> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = (n > 1).then(|| {
            let ss: f64 = v.iter().map(|x| (x - mean) * (x - mean)).sum();
            (ss / (n - 1) as f64).sqrt()
        });
        let ci95 = sd.map(|sd| {
            let half = t975(n as u64 - 1) * sd / (n as f64).sqrt();
            (mean - half, mean + half)
        });
        Some(Stats {
            n,
            mean,
            sd,
            ci95,
            min: v[0],
            q1: quantile(&v, 0.25),
            median: quantile(&v, 0.5),
            q3: quantile(&v, 0.75),
            max: v[n - 1],
        })
    }
}

/// The `p` quantile of sorted values, linearly interpolated between order
/// statistics (Hyndman & Fan's type 7, R's and NumPy's default).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Student's t 0.975 quantile for 1 to 30 degrees of freedom.
const T975: [f64; 30] = [
    12.706204736,
    4.302652730,
    3.182446305,
    2.776445105,
    2.570581836,
    2.446911851,
    2.364624252,
    2.306004135,
    2.262157163,
    2.228138852,
    2.200985160,
    2.178812830,
    2.160368656,
    2.144786688,
    2.131449546,
    2.119905299,
    2.109815578,
    2.100922040,
    2.093024054,
    2.085963447,
    2.079613845,
    2.073873068,
    2.068657610,
    2.063898562,
    2.059538553,
    2.055529439,
    2.051830516,
    2.048407142,
    2.045229642,
    2.042272456,
];

/// The standard normal 0.975 quantile.
const Z975: f64 = 1.959963984540054;

/// Student's t 0.975 quantile for `df` degrees of freedom (`df` ≥ 1): the
/// half-width of a 95 % interval in standard errors.
pub fn t975(df: u64) -> f64 {
    if df == 0 {
        return f64::NAN;
    }
    if df <= 30 {
        return T975[df as usize - 1];
    }
    let (z, v) = (Z975, df as f64);
    let z2 = z * z;
    let g1 = (z2 + 1.0) * z / 4.0;
    let g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
    let g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
    let g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0;
    z + g1 / v + g2 / (v * v) + g3 / (v * v * v) + g4 / (v * v * v * v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Student's t cumulative distribution at `t`, by Simpson's rule on its
    /// density: an independent check of the table.
    fn t_cdf(t: f64, df: u64) -> f64 {
        let v = df as f64;
        let c = libm::exp(libm::lgamma((v + 1.0) / 2.0) - libm::lgamma(v / 2.0))
            / (v * std::f64::consts::PI).sqrt();
        let density = |x: f64| c * libm::pow(1.0 + x * x / v, -(v + 1.0) / 2.0);
        let steps = 40_000;
        let h = t / steps as f64;
        let mut s = density(0.0) + density(t);
        for k in 1..steps {
            s += density(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        0.5 + s * h / 3.0
    }

    #[test]
    fn the_t_quantiles_are_right() {
        for df in [2, 3, 5, 9, 19, 29, 30, 31, 40, 60, 120, 1000] {
            let p = t_cdf(t975(df), df);
            assert!((p - 0.975).abs() < 2e-7, "df {df}: cdf {p}");
        }
        // Known: t(0.975, 1) = tan(0.475 π) exactly.
        assert!((t975(1) - libm::tan(0.475 * std::f64::consts::PI)).abs() < 1e-8);
        assert!((t975(1_000_000) - Z975).abs() < 1e-5);
    }

    #[test]
    fn figures_of_known_samples() {
        let s = Stats::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_eq!(s.n, 8);
        assert_eq!(s.mean, 5.0);
        assert!((s.sd.unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        let half = 2.364624252 * s.sd.unwrap() / 8f64.sqrt();
        let (lo, hi) = s.ci95.unwrap();
        assert!((lo - (5.0 - half)).abs() < 1e-12 && (hi - (5.0 + half)).abs() < 1e-12);
        assert_eq!(
            (s.min, s.q1, s.median, s.q3, s.max),
            (2.0, 4.0, 4.5, 5.5, 9.0)
        );
        let one = Stats::of(&[3.0, f64::NAN]).unwrap();
        assert_eq!((one.n, one.mean, one.sd, one.ci95), (1, 3.0, None, None));
        assert!(Stats::of(&[]).is_none());
    }

    #[test]
    fn order_does_not_change_a_bit() {
        let a = [0.1, 0.7, 0.2, 1e-9, 0.3, 0.9999, 0.123456789];
        let mut b = a;
        b.reverse();
        assert_eq!(Stats::of(&a), Stats::of(&b));
    }
}
