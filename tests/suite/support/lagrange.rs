//! An independent derivation of H⁺ and C⁺: the kinetic energy is built from
//! link CM velocities by direct forward kinematics (chain of joint frames,
//! no barycentric vectors), and Lagrange's equations are differentiated
//! exactly with nested dual numbers.
//!
//! Coordinates u = (x_cm, y_cm, θ, q_1..q_n), with the CM inertial. Because
//! Σ m_k (p_k − r_cm) = 0, the translational block decouples and equals the
//! thesis's (⁰ẍ_cm, ⁰ÿ_cm) block M·I₂; the rotational block is the same.

use super::dual::{Dual, Scalar};
use spacearm::params::Params;

/// The chain as plain link data.
pub struct Direct {
    pub mass: Vec<f64>,
    pub inertia: Vec<f64>,
    pub cm: Vec<[f64; 2]>,
    pub next: Vec<[f64; 2]>,
    /// Each link's joint zero (0 for the base): link k is rotated by
    /// q_k + zero_k from link k−1.
    pub zero: Vec<f64>,
}

fn rot<S: Scalar>(c: S, s: S, v: [f64; 2]) -> [S; 2] {
    [c.scale(v[0]) - s.scale(v[1]), s.scale(v[0]) + c.scale(v[1])]
}

impl Direct {
    pub fn from_params(p: &Params) -> Direct {
        Direct {
            mass: p.file.links.iter().map(|l| l.mass).collect(),
            inertia: p.file.links.iter().map(|l| l.inertia).collect(),
            cm: p.file.links.iter().map(|l| l.cm).collect(),
            next: p.file.links.iter().map(|l| l.next).collect(),
            zero: std::iter::once(0.0)
                .chain(p.file.joints.iter().map(|j| j.zero))
                .collect(),
        }
    }

    pub fn n_dof(&self) -> usize {
        self.mass.len() + 2
    }

    /// Inertial CM position of every link and its absolute angle φ_k.
    pub fn kinematics<S: Scalar>(&self, u: &[S]) -> (Vec<[S; 2]>, Vec<S>) {
        let nb = self.mass.len();
        let total: f64 = self.mass.iter().sum();
        let mut phi = u[2];
        let mut origin = [S::cst(0.0), S::cst(0.0)]; // relative to the base origin
        let mut d = Vec::with_capacity(nb);
        let mut angles = Vec::with_capacity(nb);
        for k in 0..nb {
            if k > 0 {
                phi = phi + u[2 + k] + S::cst(self.zero[k]);
            }
            let (c, s) = (phi.cos(), phi.sin());
            let cmk = rot(c, s, self.cm[k]);
            d.push([origin[0] + cmk[0], origin[1] + cmk[1]]);
            angles.push(phi);
            let nx = rot(c, s, self.next[k]);
            origin = [origin[0] + nx[0], origin[1] + nx[1]];
        }
        // Base origin b from the CM: r_cm = b + Σ m_k d_k / M.
        let mut mean = [S::cst(0.0), S::cst(0.0)];
        for k in 0..nb {
            mean[0] = mean[0] + d[k][0].scale(self.mass[k] / total);
            mean[1] = mean[1] + d[k][1].scale(self.mass[k] / total);
        }
        let p = d
            .iter()
            .map(|dk| [u[0] + dk[0] - mean[0], u[1] + dk[1] - mean[1]])
            .collect();
        (p, angles)
    }

    /// H(u) and Ḣ(u, u̇) by nested duals.
    pub fn h_and_hdot(&self, u: &[f64], ud: &[f64]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let n = self.n_dof();
        // cols[i]: ∂p_k/∂u_i and ∂φ_k/∂u_i, each a Dual in the time direction.
        let mut cols_p = Vec::with_capacity(n);
        let mut cols_a = Vec::with_capacity(n);
        for i in 0..n {
            let x: Vec<Dual<Dual<f64>>> = (0..n)
                .map(|m| Dual::new(Dual::new(u[m], ud[m]), Dual::new(if m == i { 1.0 } else { 0.0 }, 0.0)))
                .collect();
            let (p, a) = self.kinematics(&x);
            cols_p.push(p.iter().map(|v| [v[0].eps, v[1].eps]).collect::<Vec<_>>());
            cols_a.push(a.iter().map(|v| v.eps).collect::<Vec<_>>());
        }
        let nb = self.mass.len();
        let mut h = vec![vec![0.0; n]; n];
        let mut hd = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in 0..n {
                let mut acc = Dual::new(0.0, 0.0);
                for k in 0..nb {
                    let (a, b) = (cols_p[i][k], cols_p[j][k]);
                    acc = acc + (a[0] * b[0] + a[1] * b[1]).scale(self.mass[k]);
                    acc = acc + (cols_a[i][k] * cols_a[j][k]).scale(self.inertia[k]);
                }
                h[i][j] = acc.re;
                hd[i][j] = acc.eps;
            }
        }
        (h, hd)
    }

    /// ∂T/∂u_i at (u, u̇).
    pub fn dt_du(&self, u: &[f64], ud: &[f64]) -> Vec<f64> {
        let n = self.n_dof();
        let nb = self.mass.len();
        (0..n)
            .map(|i| {
                let x: Vec<Dual<Dual<f64>>> = (0..n)
                    .map(|m| Dual::new(Dual::new(u[m], if m == i { 1.0 } else { 0.0 }), Dual::new(ud[m], 0.0)))
                    .collect();
                let (p, a) = self.kinematics(&x);
                let mut t = Dual::new(0.0, 0.0);
                for k in 0..nb {
                    let v = [p[k][0].eps, p[k][1].eps];
                    t = t + (v[0] * v[0] + v[1] * v[1]).scale(0.5 * self.mass[k]);
                    t = t + (a[k].eps * a[k].eps).scale(0.5 * self.inertia[k]);
                }
                t.eps
            })
            .collect()
    }

    /// C(u, u̇) = Ḣ u̇ − ∂T/∂u: the velocity terms of Lagrange's equations.
    pub fn c(&self, u: &[f64], ud: &[f64]) -> Vec<f64> {
        let (_, hd) = self.h_and_hdot(u, ud);
        let g = self.dt_du(u, ud);
        (0..self.n_dof())
            .map(|i| (0..self.n_dof()).map(|j| hd[i][j] * ud[j]).sum::<f64>() - g[i])
            .collect()
    }

    /// Inertial velocity of every link CM and absolute rates.
    pub fn velocities(&self, u: &[f64], ud: &[f64]) -> (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<f64>, Vec<f64>) {
        let x: Vec<Dual<f64>> = (0..self.n_dof()).map(|m| Dual::new(u[m], ud[m])).collect();
        let (p, a) = self.kinematics(&x);
        (
            p.iter().map(|v| [v[0].re, v[1].re]).collect(),
            p.iter().map(|v| [v[0].eps, v[1].eps]).collect(),
            a.iter().map(|v| v.re).collect(),
            a.iter().map(|v| v.eps).collect(),
        )
    }

    /// Linear momentum, angular momentum about the system CM and kinetic
    /// energy, straight from the link velocities.
    pub fn invariants(&self, u: &[f64], ud: &[f64]) -> ([f64; 2], f64, f64) {
        let (p, v, _a, w) = self.velocities(u, ud);
        let total: f64 = self.mass.iter().sum();
        let mut lin = [0.0; 2];
        let mut cm = [0.0; 2];
        for k in 0..self.mass.len() {
            lin[0] += self.mass[k] * v[k][0];
            lin[1] += self.mass[k] * v[k][1];
            cm[0] += self.mass[k] * p[k][0] / total;
            cm[1] += self.mass[k] * p[k][1] / total;
        }
        let vcm = [lin[0] / total, lin[1] / total];
        let mut ang = 0.0;
        let mut t = 0.0;
        for k in 0..self.mass.len() {
            let r = [p[k][0] - cm[0], p[k][1] - cm[1]];
            let vr = [v[k][0] - vcm[0], v[k][1] - vcm[1]];
            ang += self.inertia[k] * w[k] + self.mass[k] * (r[0] * vr[1] - r[1] * vr[0]);
            t += 0.5 * self.mass[k] * (v[k][0].powi(2) + v[k][1].powi(2)) + 0.5 * self.inertia[k] * w[k].powi(2);
        }
        (lin, ang, t)
    }
}
