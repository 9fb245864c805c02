//! Least squares from normal equations: a 3×3 inverse for local
//! polynomial fits, and a solve of XᵀX θ = Xᵀy with a vanishing ridge
//! toward a prior value, so that a direction the data do not constrain
//! stays at its prior instead of making the system singular.

use nalgebra::{DMatrix, DVector};

/// Inverse of a symmetric positive definite 3×3 matrix (None when singular).
pub fn invert3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let a = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    let inv = a.try_inverse()?;
    if !inv.iter().all(|x| x.is_finite()) {
        return None;
    }
    Some(std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)])))
}

/// θ minimising ‖y − Xθ‖² + λ‖θ − prior‖² from XᵀX (`n`) and Xᵀy (`b`),
/// with λ = `ridge` × the mean diagonal of XᵀX (a vanishing 1e-10 keeps
/// unconstrained directions at the prior and moves nothing else).
pub fn solve_ridged(n: &DMatrix<f64>, b: &DVector<f64>, prior: &DVector<f64>, ridge: f64) -> Option<DVector<f64>> {
    let p = n.nrows();
    if p == 0 {
        return Some(DVector::zeros(0));
    }
    let mean_diag = (0..p).map(|i| n[(i, i)].abs()).sum::<f64>() / p as f64;
    let lambda = ridge * mean_diag.max(1e-300);
    let mut a = n.clone();
    for i in 0..p {
        a[(i, i)] += lambda;
    }
    let rhs = b + prior * lambda;
    let th = a.cholesky()?.solve(&rhs);
    th.iter().all(|x| x.is_finite()).then_some(th)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A known answer: y = 2 x₀ − x₁ exactly, one column never seen stays
    /// at its prior.
    #[test]
    fn ridged_solve_recovers_and_keeps_the_unseen_at_the_prior() {
        let rows = [[1.0, 0.5, 0.0], [0.3, 1.0, 0.0], [2.0, -1.0, 0.0], [0.7, 0.2, 0.0]];
        let mut n = DMatrix::zeros(3, 3);
        let mut b = DVector::zeros(3);
        for r in rows {
            let y = 2.0 * r[0] - r[1];
            for i in 0..3 {
                for j in 0..3 {
                    n[(i, j)] += r[i] * r[j];
                }
                b[i] += r[i] * y;
            }
        }
        let th = solve_ridged(&n, &b, &DVector::from_vec(vec![1.0, 1.0, 1.0]), 1e-10).unwrap();
        assert!((th[0] - 2.0).abs() < 1e-8 && (th[1] + 1.0).abs() < 1e-8, "{th}");
        assert!((th[2] - 1.0).abs() < 1e-12);
        let inv = invert3(&[[2.0, 0.0, 0.0], [0.0, 4.0, 1.0], [0.0, 1.0, 1.0]]).unwrap();
        assert!((inv[0][0] - 0.5).abs() < 1e-15 && (inv[1][1] - 1.0 / 3.0).abs() < 1e-12);
    }
}
