//! χ² quantiles, for innovation gates and NEES consistency bounds.
//!
//! Two degrees of freedom have a closed form, `−2·ln(1 − p)`; other degrees
//! use the Wilson–Hilferty approximation (Wilson & Hilferty 1931): χ²_k(p)
//! ≈ k·(1 − 2/(9k) + z_p·√(2/(9k)))³, with z_p the standard normal quantile
//! from Acklam's rational approximation (relative error below 1.2·10⁻⁹).
//! Wilson–Hilferty is within 1 % of the exact quantile for k ≥ 3 at
//! p ≥ 0.5 and within 0.1 % for k ≥ 100 at p ∈ [0.01, 0.99] (the test checks
//! tabulated values); it is poor in the lower tail of small k (16 % off at
//! χ²₃(0.025)), where it is not used.

use crate::error::EstimationError;

/// The standard normal quantile Φ⁻¹(p), for p in (0, 1) (P. J. Acklam's
/// algorithm, 2003).
pub fn normal_quantile(p: f64) -> Result<f64, EstimationError> {
    if !(p > 0.0 && p < 1.0) {
        return Err(EstimationError::BadParameter {
            what: "probability",
            rule: "inside (0, 1)",
        });
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    const LOW: f64 = 0.02425;
    Ok(if p < LOW {
        tail(libm::sqrt(-2.0 * libm::log(p)))
    } else if p > 1.0 - LOW {
        -tail(libm::sqrt(-2.0 * libm::log(1.0 - p)))
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    })
}

/// The p-quantile of χ² with `dof` degrees of freedom (exact for 2, else
/// Wilson–Hilferty).
pub fn quantile(dof: usize, p: f64) -> Result<f64, EstimationError> {
    if dof == 0 {
        return Err(EstimationError::BadParameter {
            what: "degrees of freedom",
            rule: "at least 1",
        });
    }
    let z = normal_quantile(p)?;
    if dof == 2 {
        return Ok(-2.0 * libm::log(1.0 - p));
    }
    let k = dof as f64;
    let h = 2.0 / (9.0 * k);
    let t = 1.0 - h + z * libm::sqrt(h);
    Ok(k * t * t * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_tabulated_quantiles() {
        assert!((normal_quantile(0.975).unwrap() - 1.959964).abs() < 1e-6);
        assert!((normal_quantile(0.001).unwrap() + 3.090232).abs() < 1e-6);
        // (dof, p, exact value from tables)
        for (k, p, exact) in [
            (2, 0.95, 5.991465),
            (3, 0.95, 7.814728),
            (10, 0.99, 23.209251),
            (150, 0.025, 117.98451),
            (150, 0.975, 185.80044),
            (100, 0.5, 99.334129),
        ] {
            let q = quantile(k, p).unwrap();
            let tol = if k < 100 { 1e-2 } else { 1e-3 };
            assert!(
                (q - exact).abs() / exact < tol,
                "χ²_{k}({p}) = {q}, not {exact}"
            );
        }
        assert!(quantile(0, 0.5).is_err() && quantile(3, 1.0).is_err());
    }
}
