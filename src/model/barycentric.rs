//! Mass distribution and barycentric vectors (thesis §3.1.1–3.1.2,
//! Papadopoulos's virtual-manipulator construction).
//!
//! Each link i is replaced by its *augmented body*: the link itself plus the
//! mass of everything before it as a point at its left joint and the mass of
//! everything after it as a point at its right joint. The augmented body's
//! CM is the link's *barycenter*; the barycentric vectors point from it to
//! the link's left joint (l*), CM (c*) and right joint (r*).

use super::chain::ChainBody;
use crate::math::Vec2;

/// Mass distribution and barycentric vectors of a chain of `n+1` bodies, all
/// body-fixed and in each body's own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Barycentric {
    /// Body masses m_k (kg).
    pub mass: Vec<f64>,
    /// Total mass M (kg).
    pub total_mass: f64,
    /// μ_i for i = 0..=n+1 (thesis eq. for μ_i, table 3.3):
    /// μ_0 = 0, μ_i = Σ_{j<i} m_j / M, μ_{n+1} = 1.
    pub mu: Vec<f64>,
    /// ᵏl_k = ᵏO_k − ᵏρ_k: CM → left joint (zero for the base, which has none).
    pub l: Vec<Vec2>,
    /// ᵏr_k = ᵏO_{k+1} − ᵏρ_k: CM → right joint (end point for the last link).
    pub r: Vec<Vec2>,
    /// ⁱc_i = ⁱl_i μ_i + ⁱr_i (1 − μ_{i+1}): CM → barycenter.
    pub c: Vec<Vec2>,
    /// l*_i = l_i − c_i.
    pub l_star: Vec<Vec2>,
    /// c*_i = −c_i.
    pub c_star: Vec<Vec2>,
    /// r*_i = r_i − c_i.
    pub r_star: Vec<Vec2>,
}

impl Barycentric {
    /// Derive everything from the chain bodies.
    pub fn from_bodies(bodies: &[ChainBody]) -> Barycentric {
        let nb = bodies.len();
        let mass: Vec<f64> = bodies.iter().map(|b| b.mass).collect();
        let total_mass: f64 = mass.iter().sum();
        let mut mu = vec![0.0; nb + 1];
        let mut acc = 0.0;
        for i in 0..nb {
            mu[i] = acc / total_mass;
            acc += mass[i];
        }
        mu[nb] = 1.0;
        let mut l = Vec::with_capacity(nb);
        let mut r = Vec::with_capacity(nb);
        for (k, b) in bodies.iter().enumerate() {
            // Link k's frame origin is its left joint (k ≥ 1); the base has none.
            l.push(if k == 0 { Vec2::zeros() } else { -b.cm });
            r.push(b.next - b.cm);
        }
        Self::from_vectors(mass, mu, l, r)
    }

    /// Build from given μ and CM→joint vectors (used by the audit to test
    /// published numbers).
    pub fn from_vectors(mass: Vec<f64>, mu: Vec<f64>, l: Vec<Vec2>, r: Vec<Vec2>) -> Barycentric {
        let nb = mass.len();
        let total_mass = mass.iter().sum();
        let c: Vec<Vec2> = (0..nb).map(|i| l[i] * mu[i] + r[i] * (1.0 - mu[i + 1])).collect();
        let l_star = (0..nb).map(|i| l[i] - c[i]).collect();
        let c_star = c.iter().map(|c| -c).collect();
        let r_star = (0..nb).map(|i| r[i] - c[i]).collect();
        Barycentric {
            mass,
            total_mass,
            mu,
            l,
            r,
            c,
            l_star,
            c_star,
            r_star,
        }
    }

    /// Build directly from barycentric vectors (no l, r, c behind them), for
    /// evaluating the published table 3.4 as printed.
    pub fn from_stars(
        mass: Vec<f64>,
        mu: Vec<f64>,
        l_star: Vec<Vec2>,
        c_star: Vec<Vec2>,
        r_star: Vec<Vec2>,
    ) -> Barycentric {
        let nb = mass.len();
        let total_mass = mass.iter().sum();
        let c: Vec<Vec2> = c_star.iter().map(|c| -c).collect();
        let l = (0..nb).map(|i| l_star[i] + c[i]).collect();
        let r = (0..nb).map(|i| r_star[i] + c[i]).collect();
        Barycentric {
            mass,
            total_mass,
            mu,
            l,
            r,
            c,
            l_star,
            c_star,
            r_star,
        }
    }

    /// Number of bodies n+1.
    pub fn n_bodies(&self) -> usize {
        self.mass.len()
    }

    /// ⁱv_ik (thesis eq. for v_ik): r*_i if i < k, c*_i if i = k, l*_i if i > k.
    #[inline]
    pub fn v(&self, i: usize, k: usize) -> Vec2 {
        use std::cmp::Ordering::*;
        match i.cmp(&k) {
            Less => self.r_star[i],
            Equal => self.c_star[i],
            Greater => self.l_star[i],
        }
    }

    /// The augmented-body condition Σ_k m_k v_ik for link i, which is zero when
    /// the barycenter is the augmented body's CM (kg m).
    pub fn barycenter_residual(&self, i: usize) -> Vec2 {
        (0..self.n_bodies()).map(|k| self.mass[k] * self.v(i, k)).sum()
    }
}
