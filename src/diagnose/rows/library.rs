//! A library of state functions for what the vocabulary cannot name.
//!
//! When a mismatch stays unexplained, its residual generalized force is
//! regressed on forces and torques that are simple functions of the state
//! (SINDy-style, sparse, with the same run-level evidence as the
//! vocabulary): a force on the base constant in the Table frame or in the
//! body frame, a force that grows with the base's position (a spring to a
//! fixed anchor), a torque on the base constant or turning with its
//! attitude, a torque on a joint constant or growing with its angle, and a
//! scale error of the accelerometer. Each term's columns are built in the
//! rows' own forms (weak-form windows, the accelerometer integrated once,
//! the camera's CM per line with the run's initial state projected out),
//! so the regression is the rows' own least squares.

use crate::diagnose::rows::{Group, Row, RunRows, RunSignals, Window};
use crate::math::{Vec2, cross, rotate};
use crate::model::{MAX_JOINTS, Model, Workspace};
use serde::Serialize;

/// A term of the library.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Term {
    /// A force on the base, constant in the Table frame (Fx, Fy).
    TableForce,
    /// A force on the base, constant in link 0 (fx, fy).
    BodyForce,
    /// A force on the base −k r₀, r₀ the base origin's Table position: with
    /// the constant forces, a spring from a fixed anchor to a base point.
    Spring,
    /// A torque on the base, constant.
    BaseTorque,
    /// A torque on the base turning with its attitude (cos θ, sin θ): the
    /// lever of a Table-frame force at an unknown base point.
    TurningTorque,
    /// The torque of the spring's force −k r₀ applied at a base point p
    /// off the origin: R(θ)p × (−k r₀) = Σ_j (k p_j) R(θ)e_j × (−r₀), two
    /// columns (with [`Term::Spring`], [`Term::TableForce`],
    /// [`Term::BodyForce`] and [`Term::TurningTorque`]: a tether to a
    /// fixed anchor from any base point, exactly).
    SpringLever,
    /// A torque on free joint k, constant.
    JointTorque(usize),
    /// A torque on free joint k, −κ q_k (with the constant: a spring about
    /// some angle).
    JointSpring(usize),
    /// The accelerometer reads (1 + ε) times the specific force.
    AccelScale,
}

impl Term {
    /// Columns (parameters).
    pub fn columns(&self) -> usize {
        match self {
            Term::TableForce | Term::BodyForce | Term::TurningTorque | Term::SpringLever => 2,
            _ => 1,
        }
    }

    /// The generalized coordinates it acts on.
    pub fn acts_on(&self, free: &[usize]) -> Vec<String> {
        match self {
            Term::TableForce | Term::BodyForce | Term::Spring => vec!["x_cm".into(), "y_cm".into()],
            Term::BaseTorque | Term::TurningTorque | Term::SpringLever => vec!["theta".into()],
            Term::JointTorque(k) | Term::JointSpring(k) => vec![format!("q{}", free[*k])],
            Term::AccelScale => vec![],
        }
    }

    /// What it depends on, in words.
    pub fn depends_on(&self, free: &[usize]) -> Vec<String> {
        match self {
            Term::TableForce => vec!["constant in the Table frame".into()],
            Term::BodyForce => vec!["constant in the body frame (link 0)".into()],
            Term::Spring => vec!["the base's position".into()],
            Term::BaseTorque => vec!["constant".into()],
            Term::TurningTorque => vec!["the base's attitude".into()],
            Term::SpringLever => vec!["the base's position and attitude".into()],
            Term::JointTorque(_) => vec!["constant".into()],
            Term::JointSpring(k) => vec![format!("the angle of joint {}", free[*k])],
            Term::AccelScale => vec!["the accelerometer's reading (a sensor error)".into()],
        }
    }

    /// Its name.
    pub fn name(&self, free: &[usize]) -> String {
        match self {
            Term::TableForce => "force constant in the Table frame".into(),
            Term::BodyForce => "force constant in link 0".into(),
            Term::Spring => "force growing with the base's position".into(),
            Term::BaseTorque => "constant torque on the base".into(),
            Term::TurningTorque => "torque on the base turning with its attitude".into(),
            Term::SpringLever => "torque of a force growing with the base's position, off its origin".into(),
            Term::JointTorque(k) => format!("constant torque on joint {}", free[*k]),
            Term::JointSpring(k) => format!("torque on joint {} growing with its angle", free[*k]),
            Term::AccelScale => "accelerometer scale error".into(),
        }
    }
}

/// The library for `n` free joints.
pub fn library(n: usize) -> Vec<Term> {
    let mut v = vec![
        Term::TableForce,
        Term::BodyForce,
        Term::Spring,
        Term::BaseTorque,
        Term::TurningTorque,
        Term::SpringLever,
        Term::AccelScale,
    ];
    for k in 0..n {
        v.push(Term::JointTorque(k));
        v.push(Term::JointSpring(k));
    }
    v
}

/// Per-line forces, torques and joint torques of one library column.
#[derive(Debug, Clone)]
pub(crate) struct LineTerm {
    /// Force on the base, Table frame (N per unit parameter).
    pub(crate) force: Vec<Vec2>,
    /// Its torque about the system CM, or a torque on the base.
    pub(crate) torque: Vec<f64>,
    /// Torques on the free joints.
    pub(crate) joint: Vec<[f64; MAX_JOINTS]>,
}

/// Each column's forces and torques per line, for free-joint angles `q`,
/// the attitude `theta` and the base origin's Table position (`bx`, `by`),
/// all filled across dropouts: a force on the base acts at its origin (its
/// torque about the system CM through the origin's lever), a spring's
/// force is −r₀ per unit stiffness.
pub(crate) fn line_terms(
    model: &Model,
    q: &[Vec<f64>],
    theta: &[f64],
    bx: &[f64],
    by: &[f64],
    terms: &[Term],
) -> Vec<LineTerm> {
    let len = theta.len();
    let n = q.len();
    let origin = model.base_origin();
    let mut ws = Workspace::new();
    let mut qq = [0.0; MAX_JOINTS];
    let mut rho_o = vec![Vec2::zeros(); len];
    for i in 0..len {
        if (0..n).all(|k| q[k][i].is_finite()) {
            for k in 0..n {
                qq[k] = q[k][i];
            }
            ws.set_configuration(model, &qq[..n]);
            rho_o[i] = ws.position(model, &origin);
        }
    }
    let ncol: usize = terms.iter().map(|t| t.columns()).sum();
    let mut lt: Vec<LineTerm> = Vec::with_capacity(ncol);
    for t in terms {
        for c in 0..t.columns() {
            let e = if c == 0 {
                Vec2::new(1.0, 0.0)
            } else {
                Vec2::new(0.0, 1.0)
            };
            let mut l = LineTerm {
                force: vec![Vec2::zeros(); len],
                torque: vec![0.0; len],
                joint: vec![[0.0; MAX_JOINTS]; len],
            };
            for i in 0..len {
                let th = theta[i];
                if !th.is_finite() {
                    continue;
                }
                let lever = rotate(th, rho_o[i]);
                match t {
                    Term::TableForce => {
                        l.force[i] = e;
                        l.torque[i] = cross(lever, e);
                    }
                    Term::BodyForce => {
                        l.force[i] = rotate(th, e);
                        l.torque[i] = cross(rho_o[i], e);
                    }
                    Term::Spring => {
                        let f = -Vec2::new(bx[i], by[i]);
                        if f.x.is_finite() && f.y.is_finite() {
                            l.force[i] = f;
                            l.torque[i] = cross(lever, f);
                        }
                    }
                    Term::BaseTorque => l.torque[i] = 1.0,
                    Term::TurningTorque => l.torque[i] = if c == 0 { th.cos() } else { th.sin() },
                    Term::SpringLever => {
                        let r = -Vec2::new(bx[i], by[i]);
                        if r.x.is_finite() && r.y.is_finite() {
                            l.torque[i] = cross(rotate(th, e), r);
                        }
                    }
                    Term::JointTorque(k) => l.joint[i][*k] = 1.0,
                    Term::JointSpring(k) => l.joint[i][*k] = -q[*k][i],
                    Term::AccelScale => {}
                }
            }
            lt.push(l);
        }
    }
    lt
}

/// The library's columns for the rows of one run: `out[row][column]`.
pub fn columns(model: &Model, s: &RunSignals, rows: &RunRows, terms: &[Term], ramp: usize) -> Vec<Vec<f64>> {
    let len = s.t.len();
    let m_total = model.total_mass();
    let (theta, _) = crate::integrate::fill_gaps(&s.base[2]);
    let (bx, _) = crate::integrate::fill_gaps(&s.base[0]);
    let (by, _) = crate::integrate::fill_gaps(&s.base[1]);
    let ncol: usize = terms.iter().map(|t| t.columns()).sum();
    let lt = line_terms(model, &s.q, &theta, &bx, &by, terms);
    // Offsets of the accelerometer-scale column.
    let mut accel_col = None;
    let mut o = 0;
    for t in terms {
        if *t == Term::AccelScale {
            accel_col = Some(o);
        }
        o += t.columns();
    }
    let spec: Vec<Vec2> = (0..len)
        .map(|i| {
            if theta[i].is_finite() {
                rotate(theta[i], Vec2::new(s.accel[0][i], s.accel[1][i]))
            } else {
                Vec2::zeros()
            }
        })
        .collect();
    // Double integrals of each column's force per unit mass (vision rows).
    let mut dd: Vec<Vec<Vec2>> = vec![vec![Vec2::zeros(); len]; ncol];
    for (c, l) in lt.iter().enumerate() {
        let mut v = Vec2::zeros();
        for i in 0..len.saturating_sub(1) {
            let dt = s.t[i + 1] - s.t[i];
            let vn = v + 0.5 * (l.force[i] + l.force[i + 1]) * dt / m_total;
            dd[c][i + 1] = dd[c][i] + 0.5 * (v + vn) * dt;
            v = vn;
        }
    }
    let index_of = |t: f64| s.t.partition_point(|x| *x < t);
    let mut out = vec![vec![0.0; ncol]; rows.rows.len()];
    for (ri, row) in rows.rows.iter().enumerate() {
        match row.group {
            Group::Momentum(m) | Group::Accel(m) => {
                let (a, b) = (index_of(row.t.0), index_of(row.t.1));
                if b >= len || a >= b {
                    continue;
                }
                let w = Window::new(&s.t, a, b, ramp);
                for (c, l) in lt.iter().enumerate() {
                    out[ri][c] = match row.group {
                        Group::Momentum(0) => w.phi_int(&|i| l.torque[i]),
                        Group::Momentum(_) => w.phi_int(&|i| l.joint[i][m - 1]),
                        _ => {
                            let comp = |v: Vec2| if m == 0 { v.x } else { v.y };
                            if Some(c) == accel_col {
                                -w.phi_int(&|i| comp(spec[i]))
                            } else {
                                -w.phi_int(&|i| comp(l.force[i])) / m_total
                            }
                        }
                    };
                }
            }
            Group::Vision(comp) => {
                let i = index_of(row.t.0);
                if i < len {
                    for c in 0..ncol {
                        out[ri][c] = if comp == 0 { dd[c][i].x } else { dd[c][i].y };
                    }
                }
            }
            Group::Attitude => {}
        }
    }
    project(&rows.rows, &mut out);
    out
}

/// The same projection as the rows' (the camera CM's initial position and
/// velocity per run: span{1, t} per component) applied to extra columns.
fn project(rows: &[Row], cols: &mut [Vec<f64>]) {
    let ncol = cols.first().map(|c| c.len()).unwrap_or(0);
    for g in [Group::Vision(0), Group::Vision(1)] {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].group == g).collect();
        if idx.len() < 3 {
            continue;
        }
        let ts: Vec<f64> = idx.iter().map(|&i| rows[i].t.0).collect();
        let nn = ts.len() as f64;
        let mt = ts.iter().sum::<f64>() / nn;
        let stt: f64 = ts.iter().map(|t| (t - mt).powi(2)).sum();
        for c in 0..ncol {
            let v: Vec<f64> = idx.iter().map(|&i| cols[i][c]).collect();
            let mv = v.iter().sum::<f64>() / nn;
            let slope = ts.iter().zip(&v).map(|(t, x)| (t - mt) * (x - mv)).sum::<f64>() / stt.max(1e-300);
            for (k, &i) in idx.iter().enumerate() {
                cols[i][c] = v[k] - mv - slope * (ts[k] - mt);
            }
        }
    }
}

/// The rows with the library's columns appended after the candidates'.
pub(crate) fn extended(
    rows: &[RunRows],
    signals: &[RunSignals],
    models: &[&Model],
    terms: &[Term],
    ramp: usize,
) -> Vec<RunRows> {
    use rayon::prelude::*;
    rows.par_iter()
        .zip(signals.par_iter())
        .zip(models.par_iter())
        .map(|((r, s), m)| {
            let cols = columns(m, s, r, terms, ramp);
            let mut r2 = r.clone();
            for (row, c) in r2.rows.iter_mut().zip(cols) {
                row.x.extend(c);
            }
            r2
        })
        .collect()
}
