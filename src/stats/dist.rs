//! Quantiles of the normal, χ² and Student's t distributions, for the
//! tests of the diagnoses' model forms and the σ of few runs.

/// The standard normal quantile Φ⁻¹(p) for 0 < p < 1 (Acklam's rational
/// approximation, relative error below 1.2e-9), NaN outside (0, 1).
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.383_577_518_672_69e2,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The χ² quantile with `dof` degrees of freedom at probability `p`
/// (Wilson–Hilferty: within 1 % of the exact value for dof ≥ 3 at the
/// tails used here, and 3 % high for dof = 1 at p = 0.999).
pub fn chi2_quantile(p: f64, dof: f64) -> f64 {
    if dof <= 0.0 {
        return f64::NAN;
    }
    let z = normal_quantile(p);
    let h = 2.0 / (9.0 * dof);
    dof * (1.0 - h + z * h.sqrt()).powi(3)
}

/// Student's t two-sided 95 % quantile for `dof` degrees of freedom: the
/// table's values to 10, a straight line to 2.04 at 30, then the normal's
/// 1.96 (within 2.5 % of the exact quantile, and above it between 10 and
/// 30, where it is 2.135 against 2.086 at 20); infinite for none.
pub fn student_t95(dof: usize) -> f64 {
    const T: [f64; 10] = [12.71, 4.30, 3.18, 2.78, 2.57, 2.45, 2.36, 2.31, 2.26, 2.23];
    match dof {
        0 => f64::INFINITY,
        d if d <= 10 => T[d - 1],
        d if d <= 30 => 2.23 - (d - 10) as f64 * (2.23 - 2.04) / 20.0,
        _ => 1.96,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tabulated values: Φ⁻¹(0.975) = 1.959964, Φ⁻¹(0.999) = 3.090232, Φ⁻¹(1e-6) = −4.753424.
    #[test]
    fn normal_quantiles_match_the_tables() {
        assert!((normal_quantile(0.975) - 1.959964).abs() < 1e-6);
        assert!((normal_quantile(0.999) - 3.090232).abs() < 1e-6);
        assert!((normal_quantile(1e-6) + 4.753424).abs() < 1e-5);
        assert!((normal_quantile(0.5)).abs() < 1e-12);
        assert!(normal_quantile(0.0).is_nan() && normal_quantile(1.0).is_nan());
    }

    /// Tabulated χ² quantiles: χ²(0.999; 10) = 29.588, χ²(0.999; 40) = 73.402, χ²(0.95; 3) = 7.815.
    /// Tabulated t₀.₉₇₅: 12.706 (1), 2.571 (5), 2.228 (10), 2.086 (20), 2.042 (30), 2.000 (60).
    #[test]
    fn student_t_quantiles_match_the_tables() {
        for (dof, exact) in [
            (1, 12.706),
            (5, 2.571),
            (10, 2.228),
            (20, 2.086),
            (30, 2.042),
            (60, 2.000),
        ] {
            let t = student_t95(dof);
            assert!((t / exact - 1.0).abs() < 0.025, "t({dof}) = {t}, table {exact}");
        }
        assert!(student_t95(0).is_infinite());
    }

    #[test]
    fn chi2_quantiles_match_the_tables() {
        assert!((chi2_quantile(0.999, 10.0) / 29.588 - 1.0).abs() < 1e-2);
        assert!((chi2_quantile(0.999, 40.0) / 73.402 - 1.0).abs() < 2e-3);
        assert!((chi2_quantile(0.95, 3.0) / 7.815 - 1.0).abs() < 1e-2);
        assert!((chi2_quantile(0.999, 1.0) / 10.828 - 1.0).abs() < 4e-2);
    }
}
