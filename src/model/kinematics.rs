//! Positions, velocities and accelerations relative to the system CM
//! (thesis §3.1.2, §3.2, §4.2), all in link 0 components.
//!
//! For a point p on body k, ⁰ρ_p = Σ_i ⁰v_{ik,p} with
//! ⁰v_{ik,p} = ⁰T_i (ⁱv_ik + δ_ik ᵏr_{k,p}). Differentiating in the inertial
//! frame and projecting on link 0:
//!
//! * ρ̇_p = Σ_i ω_i ẑ × v_{ik,p}
//! * ρ̈_p = Σ_i (ω̇_i ẑ × v_{ik,p} − ω_i² v_{ik,p})
//!
//! and the inertial position is r_p = r_cm + T_0 ⁰ρ_p.

use super::{BodyPoint, Model, Workspace};
use crate::math::{Vec2, cross, perp, rotate_cs};

/// Position, velocity and acceleration of a point relative to the system CM,
/// link 0 components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointState {
    /// ⁰ρ_p (m).
    pub pos: Vec2,
    /// ⁰ρ̇_p (m/s).
    pub vel: Vec2,
    /// ⁰ρ̈_p (m/s²).
    pub acc: Vec2,
}

impl Workspace {
    /// ⁰v_{ik,p}: the barycentric vector of body i for `point`, in link 0.
    #[inline(always)]
    pub fn point_vector(&self, model: &Model, i: usize, point: &BodyPoint) -> Vec2 {
        let mut v = model.vstar[i][point.body];
        if i == point.body {
            v += point.from_cm;
        }
        rotate_cs(self.cos[i], self.sin[i], v)
    }

    /// ⁰ρ_p: the point relative to the system CM.
    #[inline]
    pub fn position(&self, model: &Model, point: &BodyPoint) -> Vec2 {
        (0..self.nb).map(|i| self.point_vector(model, i, point)).sum()
    }

    /// ⁰ρ̇_p (needs the rates set).
    #[inline]
    pub fn velocity(&self, model: &Model, point: &BodyPoint) -> Vec2 {
        (0..self.nb)
            .map(|i| perp(self.point_vector(model, i, point)) * self.omega[i])
            .sum()
    }

    /// ⁰ρ̈_p given (θ̈, q̈) (length n+1).
    #[inline]
    pub fn acceleration(&self, model: &Model, point: &BodyPoint, rot_acc: &[f64]) -> Vec2 {
        let mut wdot = 0.0;
        let mut a = Vec2::zeros();
        for i in 0..self.nb {
            wdot += rot_acc[i];
            let v = self.point_vector(model, i, point);
            a += perp(v) * wdot - v * (self.omega[i] * self.omega[i]);
        }
        a
    }

    /// Position, velocity and acceleration of `point` together.
    pub fn point_state(&self, model: &Model, point: &BodyPoint, rot_acc: &[f64]) -> PointState {
        PointState {
            pos: self.position(model, point),
            vel: self.velocity(model, point),
            acc: self.acceleration(model, point, rot_acc),
        }
    }

    /// ⁰ρ_k of every body CM: Σ_k m_k ρ_k = 0 by construction.
    pub fn body_positions(&self, model: &Model) -> [Vec2; super::MAX_BODIES] {
        let mut out = [Vec2::zeros(); super::MAX_BODIES];
        for (k, o) in out.iter_mut().enumerate().take(self.nb) {
            *o = self.position(model, &model.body_cm(k));
        }
        out
    }

    /// Angular momentum about the system CM (kg m²/s), computed directly as
    /// Σ_k [I_k ω_k + m_k ρ_k × ρ̇_k].
    pub fn angular_momentum(&self, model: &Model) -> f64 {
        let mut l = 0.0;
        for k in 0..self.nb {
            let p = model.body_cm(k);
            l += model.inertia[k] * self.omega[k]
                + model.mass[k] * cross(self.position(model, &p), self.velocity(model, &p));
        }
        l
    }

    /// Linear momentum (kg m/s) computed directly as Σ_k m_k (v_cm + ρ̇_k),
    /// with the system CM velocity `v_cm` and the result in the base frame
    /// (the frame of [`Workspace::velocity`]). The barycentric identity
    /// Σ_k m_k ρ̇_k = 0 makes it M v_cm; computing it body by body checks that.
    pub fn linear_momentum(&self, model: &Model, v_cm: Vec2) -> Vec2 {
        let mut p = Vec2::zeros();
        for k in 0..self.nb {
            let c = model.body_cm(k);
            p += model.mass[k] * (v_cm + self.velocity(model, &c));
        }
        p
    }

    /// Kinetic energy (J) with system CM velocity `v_cm` (any frame):
    /// ½ M |v_cm|² + ½ Σ_k [I_k ω_k² + m_k |ρ̇_k|²] (thesis §1.3).
    pub fn kinetic_energy(&self, model: &Model, v_cm: Vec2) -> f64 {
        let mut t = 0.5 * model.total_mass * v_cm.norm_squared();
        for k in 0..self.nb {
            let p = model.body_cm(k);
            t += 0.5
                * (model.inertia[k] * self.omega[k].powi(2) + model.mass[k] * self.velocity(model, &p).norm_squared());
        }
        t
    }
}
