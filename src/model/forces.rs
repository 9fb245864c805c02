//! Generalized forces (thesis §3.2.3, §3.3.1).
//!
//! A force F at a point p of body k does virtual work F·δr_p, and
//! ṙ_p = ṙ_cm + Σ_i ω_i ẑ × v_{ik,p} (thesis §3.1.2, with
//! v_{ik,p} = v_ik + δ_ik r_{k,p}). Hence its generalized force is
//! Q_xy = F and Q_ω,i = v_{ik,p} × F, mapped to (θ, q) by Sᵀ. For a point on
//! the base this is exactly J_S⁺ᵀ [f; n] of thesis §3.3.3.

use super::{BodyPoint, MAX_DOF, Model, Workspace};
use crate::math::{Vec2, cross, perp};

/// A generalized force over u = (x, y, θ, q_1..q_n): Q_x, Q_y along link 0's
/// axes (N), then Q_θ and Q_q (N m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenForce {
    /// Entries; only the first `len` are meaningful.
    pub v: [f64; MAX_DOF],
    /// n+3.
    pub len: usize,
}

impl GenForce {
    /// Zero force over `len` coordinates.
    pub fn zero(len: usize) -> Self {
        GenForce { v: [0.0; MAX_DOF], len }
    }
    /// The entries as a slice.
    pub fn as_slice(&self) -> &[f64] {
        &self.v[..self.len]
    }
    /// Add another generalized force.
    pub fn add(&mut self, other: &GenForce) {
        for i in 0..self.len {
            self.v[i] += other.v[i];
        }
    }
}

impl Workspace {
    /// Add the generalized force of a force `f0` (link 0 components, N)
    /// acting at `point`.
    #[inline]
    pub fn add_point_force(&self, model: &Model, point: &BodyPoint, f0: Vec2, out: &mut GenForce) {
        out.v[0] += f0.x;
        out.v[1] += f0.y;
        with_nb!(self.nb, NB => {
            // Q_ω,i = v_{ik,p} × F, then Q_u,m = Σ_{i≥m} Q_ω,i.
            let mut acc = 0.0;
            for i in (0..NB).rev() {
                acc += cross(self.point_vector(model, i, point), f0);
                out.v[i + 2] += acc;
            }
        })
    }

    /// Add the generalized force of a pure torque `n` (N m, about +z) on body `body`.
    #[inline]
    pub fn add_body_torque(&self, body: usize, n: f64, out: &mut GenForce) {
        // Q_ω = n e_body → Q_u,m = n for m ≤ body.
        for m in 0..=body {
            out.v[m + 2] += n;
        }
    }

    /// Add a joint torque τ on free joint `j` (1-based in the reduced chain):
    /// +τ on body j and −τ on body j−1, whose generalized force is τ on q_j alone.
    #[inline]
    pub fn add_joint_torque(&self, j: usize, tau: f64, out: &mut GenForce) {
        out.v[j + 2] += tau;
    }

    /// J_S⁺ (thesis §3.2.3): the 3×(n+3) map from u̇ = (⁰ṙ_cm, θ̇, q̇) to the
    /// velocity of the base CM and ω_0, all in link 0 components.
    pub fn jacobian_s(&self, model: &Model) -> nalgebra::DMatrix<f64> {
        self.point_jacobian_full(model, &model.body_cm(0))
    }

    /// The 3×(n+3) Jacobian of a point: rows ẋ_p, ẏ_p (link 0 components of
    /// the inertial velocity) and the rate of the point's body.
    pub fn point_jacobian_full(&self, model: &Model, point: &BodyPoint) -> nalgebra::DMatrix<f64> {
        let nb = self.nb;
        let mut j = nalgebra::DMatrix::zeros(3, nb + 2);
        j[(0, 0)] = 1.0;
        j[(1, 1)] = 1.0;
        let mut acc = Vec2::zeros();
        for i in (0..nb).rev() {
            acc += perp(self.point_vector(model, i, point));
            j[(0, i + 2)] = acc.x;
            j[(1, i + 2)] = acc.y;
        }
        for m in 0..=point.body {
            j[(2, m + 2)] = 1.0;
        }
        j
    }

    /// Generalized force of a force and torque on the base CM through the
    /// transpose Jacobian, J_S⁺ᵀ [f; n] (thesis §3.3.3). Same result as
    /// [`add_point_force`](Self::add_point_force) at the base CM plus
    /// [`add_body_torque`](Self::add_body_torque) on body 0.
    pub fn base_wrench(&self, model: &Model, f0: Vec2, n: f64) -> GenForce {
        let j = self.jacobian_s(model);
        let w = nalgebra::DVector::from_vec(vec![f0.x, f0.y, n]);
        let q = j.transpose() * w;
        let mut g = GenForce::zero(self.nb + 2);
        for i in 0..self.nb + 2 {
            g.v[i] = q[i];
        }
        g
    }

    /// Add the thrusters `ids`, each pushing with `force_each` (N) along its
    /// direction, fixed in link 0. Unknown ids are skipped (callers check
    /// ids when they read the experiment).
    pub fn add_thrusters(&self, model: &Model, ids: &[u32], force_each: f64, out: &mut GenForce) {
        for id in ids {
            if let Some(t) = model.thruster(*id) {
                self.add_point_force(model, &t.point, t.direction * force_each, out);
            }
        }
    }
}
