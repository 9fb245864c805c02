//! Per-sample evaluation of the equations of motion (thesis §3.1.4, §3.3).
//!
//! With absolute link rates ω_i = θ̇ + Σ_{m≤i} q̇_m (thesis §3.2.2) the
//! rotational kinetic energy is T = ½ Σ_ij D_ij ω_i ω_j, where
//! D_ij = Σ_k m_k (v_ik · v_jk) + δ_ij I_i. Because D_ij depends only on
//! Δ = ψ_j − ψ_i, Lagrange's equations in the absolute angles give
//!
//!   Σ_j D_ij ω̇_j + Σ_j d̂_ij ω_j² = Q_ω,i,   d̂_ij = ∂D_ij/∂(ψ_j − ψ_i),
//!
//! the planar form of Papadopoulos's (2-48); d̂ is antisymmetric
//! (d̂_ji = −d̂_ij), as the thesis's cross-product terms are. Mapping ω = S u̇ with S the
//! lower-triangular matrix of ones gives the rotational block of H⁺ = SᵀDS
//! (D, D_q, D_qq of §3.1.4.2) and C⁺ = Sᵀ(d̂ ω²) (C_1⁺, C_2⁺ of §3.3.2).
//! The translational block is M·I₂ and decouples.

use super::{GenForce, MAX_BODIES, MAX_DOF, MAX_JOINTS, Model};
use crate::math::Vec2;

/// Generalized accelerations ü = (⁰ẍ_cm, ⁰ÿ_cm, θ̈, q̈).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accel {
    /// System CM acceleration, link 0 frame components (m/s²).
    pub cm: Vec2,
    /// θ̈ then q̈_1..q̈_n (rad/s²); entries past n+1 are zero.
    pub rot: [f64; MAX_BODIES],
    /// Number of free joints n.
    pub n: usize,
}

impl Accel {
    /// Zero acceleration for `n` joints.
    pub fn zero(n: usize) -> Self {
        Accel {
            cm: Vec2::zeros(),
            rot: [0.0; MAX_BODIES],
            n,
        }
    }
    /// Base angular acceleration θ̈.
    pub fn theta(&self) -> f64 {
        self.rot[0]
    }
    /// Joint accelerations q̈ (length n).
    pub fn q(&self) -> &[f64] {
        &self.rot[1..=self.n]
    }
    /// (θ̈, q̈) as one slice (length n+1).
    pub fn rot(&self) -> &[f64] {
        &self.rot[..=self.n]
    }
}

/// Reusable scratch space for one model evaluation. Create one per thread and
/// call [`Workspace::update`] for every sample; nothing here allocates.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub(crate) nb: usize,
    /// cos ψ_i, sin ψ_i: body i's rotation relative to link 0.
    pub(crate) cos: [f64; MAX_BODIES],
    pub(crate) sin: [f64; MAX_BODIES],
    /// D_ij (symmetric).
    pub(crate) d: [[f64; MAX_BODIES]; MAX_BODIES],
    /// d̂_ij (antisymmetric).
    pub(crate) dh: [[f64; MAX_BODIES]; MAX_BODIES],
    /// Rotational block of H⁺ over (θ, q).
    pub(crate) h: [[f64; MAX_BODIES]; MAX_BODIES],
    /// Its Cholesky factor (lower).
    pub(crate) chol: [[f64; MAX_BODIES]; MAX_BODIES],
    /// 1 / diagonal of the factor.
    pub(crate) inv_diag: [f64; MAX_BODIES],
    /// ω_i.
    pub(crate) omega: [f64; MAX_BODIES],
    /// Rotational part of C⁺ over (θ, q).
    pub(crate) crot: [f64; MAX_BODIES],
}

impl Default for Workspace {
    fn default() -> Self {
        Self::new()
    }
}

impl Workspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Workspace {
            nb: 0,
            cos: [1.0; MAX_BODIES],
            sin: [0.0; MAX_BODIES],
            d: [[0.0; MAX_BODIES]; MAX_BODIES],
            dh: [[0.0; MAX_BODIES]; MAX_BODIES],
            h: [[0.0; MAX_BODIES]; MAX_BODIES],
            chol: [[0.0; MAX_BODIES]; MAX_BODIES],
            inv_diag: [0.0; MAX_BODIES],
            omega: [0.0; MAX_BODIES],
            crot: [0.0; MAX_BODIES],
        }
    }

    /// Evaluate D, d̂, H⁺ (factorised) and C⁺ at joint angles `q` (length n)
    /// and rates `rates` = (θ̇, q̇_1..q̇_n) (length n+1).
    ///
    /// Panics if the lengths do not match the model.
    #[inline]
    pub fn update(&mut self, model: &Model, q: &[f64], rates: &[f64]) {
        assert_eq!(
            q.len(),
            model.nb - 1,
            "q has {} entries, the model has {} joints",
            q.len(),
            model.nb - 1
        );
        assert_eq!(
            rates.len(),
            model.nb,
            "rates has {} entries, expected θ̇ and {} joint rates",
            rates.len(),
            model.nb - 1
        );
        self.nb = model.nb;
        with_nb!(model.nb, NB => {
            self.set_configuration_n::<NB>(model, q);
            self.set_rates_n::<NB>(rates)
        })
    }

    /// The configuration-dependent part: trigonometry, D, d̂, H⁺ and its factor.
    #[inline]
    pub fn set_configuration(&mut self, model: &Model, q: &[f64]) {
        assert_eq!(
            q.len(),
            model.nb - 1,
            "q has {} entries, the model has {} joints",
            q.len(),
            model.nb - 1
        );
        self.nb = model.nb;
        with_nb!(model.nb, NB => self.set_configuration_n::<NB>(model, q))
    }

    #[inline(always)]
    fn set_configuration_n<const NB: usize>(&mut self, model: &Model, q: &[f64]) {
        self.cos[0] = 1.0;
        self.sin[0] = 0.0;
        for i in 1..NB {
            let (s, c) = crate::math::sin_cos(q[i - 1] + model.offset[i]);
            let (cp, sp) = (self.cos[i - 1], self.sin[i - 1]);
            self.cos[i] = cp * c - sp * s;
            self.sin[i] = sp * c + cp * s;
        }
        for i in 0..NB {
            self.d[i][i] = model.d_diag[i];
            self.dh[i][i] = 0.0;
            for j in i + 1..NB {
                // Δ = ψ_j − ψ_i
                let cd = self.cos[j] * self.cos[i] + self.sin[j] * self.sin[i];
                let sd = self.sin[j] * self.cos[i] - self.cos[j] * self.sin[i];
                let (a, b) = (model.alpha[i][j], model.beta[i][j]);
                let dij = a * cd + b * sd;
                let dhij = b * cd - a * sd;
                self.d[i][j] = dij;
                self.d[j][i] = dij;
                self.dh[i][j] = dhij;
                self.dh[j][i] = -dhij;
            }
        }
        // H_rot = Sᵀ D S: H_mn = Σ_{i≥m} Σ_{j≥n} D_ij, by suffix sums.
        let mut g = [[0.0; NB]; NB];
        for i in 0..NB {
            let mut acc = 0.0;
            for n in (0..NB).rev() {
                acc += self.d[i][n];
                g[i][n] = acc;
            }
        }
        for n in 0..NB {
            let mut acc = 0.0;
            for m in (0..NB).rev() {
                acc += g[m][n];
                self.h[m][n] = acc;
            }
        }
        self.factor_n::<NB>();
    }

    /// The velocity-dependent part: ω and C⁺. Needs [`set_configuration`](Self::set_configuration) first.
    #[inline]
    pub fn set_rates(&mut self, model: &Model, rates: &[f64]) {
        assert_eq!(
            rates.len(),
            model.nb,
            "rates has {} entries, expected θ̇ and {} joint rates",
            rates.len(),
            model.nb - 1
        );
        with_nb!(model.nb, NB => self.set_rates_n::<NB>(rates))
    }

    #[inline(always)]
    fn set_rates_n<const NB: usize>(&mut self, rates: &[f64]) {
        let mut w = 0.0;
        let mut w2 = [0.0; NB];
        for i in 0..NB {
            w += rates[i];
            self.omega[i] = w;
            w2[i] = w * w;
        }
        let mut acc = 0.0;
        for i in (0..NB).rev() {
            let mut ci = 0.0;
            for j in 0..NB {
                ci += self.dh[i][j] * w2[j];
            }
            acc += ci;
            self.crot[i] = acc;
        }
    }

    #[inline(always)]
    fn factor_n<const NB: usize>(&mut self) {
        for j in 0..NB {
            let mut s = self.h[j][j];
            for k in 0..j {
                s -= self.chol[j][k] * self.chol[j][k];
            }
            // H⁺ is positive definite for positive masses and inertias; a
            // non-positive pivot can only come from non-physical input.
            let djj = s.max(f64::MIN_POSITIVE).sqrt();
            self.chol[j][j] = djj;
            let inv = 1.0 / djj;
            self.inv_diag[j] = inv;
            for i in j + 1..NB {
                let mut s = self.h[i][j];
                for k in 0..j {
                    s -= self.chol[i][k] * self.chol[j][k];
                }
                self.chol[i][j] = s * inv;
            }
        }
    }

    #[inline(always)]
    fn solve_rot_n<const NB: usize>(&self, b: &mut [f64; MAX_BODIES]) {
        for i in 0..NB {
            let mut s = b[i];
            for k in 0..i {
                s -= self.chol[i][k] * b[k];
            }
            b[i] = s * self.inv_diag[i];
        }
        for i in (0..NB).rev() {
            let mut s = b[i];
            for k in i + 1..NB {
                s -= self.chol[k][i] * b[k];
            }
            b[i] = s * self.inv_diag[i];
        }
    }

    /// Forward dynamics, thesis §4.2:
    /// ü = H⁺⁻¹ ([0; τ] + Q − C⁺), with joint torques `tau` (length n, N m)
    /// and external generalized force `q_ext` (from thrusters, drag, …).
    #[inline]
    pub fn forward(&self, model: &Model, tau: &[f64], q_ext: &GenForce) -> Accel {
        let nb = self.nb;
        assert_eq!(
            tau.len(),
            nb - 1,
            "tau has {} entries, the model has {} joints",
            tau.len(),
            nb - 1
        );
        let mut b = [0.0; MAX_BODIES];
        with_nb!(nb, NB => {
            b[0] = q_ext.v[2] - self.crot[0];
            for j in 1..NB {
                b[j] = q_ext.v[j + 2] - self.crot[j] + tau[j - 1];
            }
            self.solve_rot_n::<NB>(&mut b);
        });
        Accel {
            cm: Vec2::new(q_ext.v[0], q_ext.v[1]) / model.total_mass,
            rot: b,
            n: nb - 1,
        }
    }

    /// Inverse dynamics: the generalized force H⁺ü + C⁺ that produces the
    /// accelerations `acc`. Its joint entries are the joint torques needed
    /// when no other force acts.
    pub fn inverse(&self, model: &Model, acc: &Accel) -> GenForce {
        let nb = self.nb;
        let mut g = GenForce::zero(nb + 2);
        g.v[0] = model.total_mass * acc.cm.x;
        g.v[1] = model.total_mass * acc.cm.y;
        for m in 0..nb {
            let mut s = self.crot[m];
            for n in 0..nb {
                s += self.h[m][n] * acc.rot[n];
            }
            g.v[m + 2] = s;
        }
        g
    }

    /// The full (n+3)×(n+3) system inertia matrix H⁺ (thesis §3.1.4.2).
    pub fn h_plus(&self, model: &Model) -> nalgebra::DMatrix<f64> {
        let nb = self.nb;
        let mut h = nalgebra::DMatrix::zeros(nb + 2, nb + 2);
        h[(0, 0)] = model.total_mass;
        h[(1, 1)] = model.total_mass;
        for m in 0..nb {
            for n in 0..nb {
                h[(m + 2, n + 2)] = self.h[m][n];
            }
        }
        h
    }

    /// The full C⁺ vector (thesis §3.3.2): zeros for x, y, then C_1⁺, C_2⁺.
    pub fn c_plus(&self) -> nalgebra::DVector<f64> {
        let nb = self.nb;
        let mut c = nalgebra::DVector::zeros(nb + 2);
        for m in 0..nb {
            c[m + 2] = self.crot[m];
        }
        c
    }

    /// Generalized momentum of the rotational coordinates, p = ∂T/∂u̇ =
    /// H_rot (θ̇, q̇) (entries 0..=n: the angular momentum about the system CM,
    /// then one per free joint). Needs the rates set.
    pub fn generalized_momentum(&self) -> [f64; MAX_BODIES] {
        let nb = self.nb;
        let mut u = [0.0; MAX_BODIES];
        u[0] = self.omega[0];
        for i in 1..nb {
            u[i] = self.omega[i] - self.omega[i - 1];
        }
        let mut p = [0.0; MAX_BODIES];
        for m in 0..nb {
            for n in 0..nb {
                p[m] += self.h[m][n] * u[n];
            }
        }
        p
    }

    /// ∂T/∂q_m for m = 1..=n (entry 0, for θ, is zero: T does not depend on
    /// θ). With D_ij a function of ψ_j − ψ_i only,
    /// ∂T/∂q_m = Σ_{i<j, i<m≤j} ω_i ω_j d̂_ij. Lagrange's equations in
    /// momentum form are then dp/dt = Q + ∂T/∂q, with no acceleration in them.
    pub fn kinetic_gradient(&self) -> [f64; MAX_BODIES] {
        let nb = self.nb;
        let mut g = [0.0; MAX_BODIES];
        for i in 0..nb {
            for j in i + 1..nb {
                let w = self.omega[i] * self.omega[j] * self.dh[i][j];
                for gm in g.iter_mut().take(j + 1).skip(i + 1) {
                    *gm += w;
                }
            }
        }
        g
    }

    /// ∂/∂θ̇ of [`kinetic_gradient`](Self::kinetic_gradient):
    /// Σ_{i<j, i<m≤j} (ω_i + ω_j) d̂_ij (every ω_i contains θ̇ once).
    pub fn kinetic_gradient_rate_sensitivity(&self) -> [f64; MAX_BODIES] {
        let nb = self.nb;
        let mut g = [0.0; MAX_BODIES];
        for i in 0..nb {
            for j in i + 1..nb {
                let w = (self.omega[i] + self.omega[j]) * self.dh[i][j];
                for gm in g.iter_mut().take(j + 1).skip(i + 1) {
                    *gm += w;
                }
            }
        }
        g
    }

    /// Entry (m, n) of the rotational block of H⁺ (0 = θ, k = q_k).
    pub fn h_rot(&self, m: usize, n: usize) -> f64 {
        self.h[m][n]
    }

    /// D_ij at the current configuration.
    pub fn dyadic(&self, i: usize, j: usize) -> f64 {
        self.d[i][j]
    }

    /// d̂_ij at the current configuration.
    pub fn dhat(&self, i: usize, j: usize) -> f64 {
        self.dh[i][j]
    }

    /// ⁰D_j = Σ_i ⁰D_ij (thesis §3.1.4.2).
    pub fn dyadic_sum(&self, j: usize) -> f64 {
        (0..self.nb).map(|i| self.d[i][j]).sum()
    }

    /// Absolute rates ω_i of every body (rad/s).
    pub fn omega(&self) -> &[f64] {
        &self.omega[..self.nb]
    }

    /// cos ψ_i, sin ψ_i of body i relative to link 0.
    #[inline]
    pub fn rotation(&self, i: usize) -> (f64, f64) {
        (self.cos[i], self.sin[i])
    }
}

// Keep the constants used so that rustdoc links and asserts agree.
const _: () = assert!(MAX_DOF == MAX_BODIES + 2 && MAX_JOINTS + 1 == MAX_BODIES);
