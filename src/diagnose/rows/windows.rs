//! The weak-form rows: per window [a, b] and rotational coordinate, the
//! momentum balance; per window and Table axis, the accelerometer's.

use crate::diagnose::candidates::{Candidate, Kind};
use crate::math::{Vec2, rotate};
use crate::model::Model;

use super::samples::Samples;
use super::{Group, Row, RowForm, RunSignals, STALL_FACTOR, Window, local_slope};

/// What every row of one run reads.
pub(super) struct Frame<'a> {
    pub model: &'a Model,
    pub s: &'a RunSignals,
    pub cands: &'a [Candidate],
    /// First column of each candidate.
    pub offs: Vec<usize>,
    /// Columns in all.
    pub ncol: usize,
    pub form: &'a RowForm,
    pub smp: &'a Samples,
    /// Columns and scales are wanted (false: the measurements alone).
    pub columns: bool,
    /// The joints' speed for the friction's sign (empty without a Coulomb
    /// candidate).
    pub slow: Vec<Vec<f64>>,
}

impl<'a> Frame<'a> {
    pub fn new(
        model: &'a Model,
        s: &'a RunSignals,
        cands: &'a [Candidate],
        form: &'a RowForm,
        smp: &'a Samples,
        columns: bool,
    ) -> Frame<'a> {
        let (offs, ncol) = crate::diagnose::candidates::column_offsets(cands);
        // The joints' speed for the friction's sign: a local straight line
        // through each encoder, and where it is too slow to tell. Only a
        // Coulomb column reads it (the numerical columns' rebuilds, which
        // need the measurements alone, have none).
        let slow = if cands.iter().any(|c| matches!(c.kind, Kind::JointCoulomb(_))) {
            s.q.iter()
                .map(|q| local_slope(&s.t, q, form.sign_half_window))
                .collect()
        } else {
            Vec::new()
        };
        Frame {
            model,
            s,
            cands,
            offs,
            ncol,
            form,
            smp,
            columns,
            slow,
        }
    }
}

/// The windows' rows, appended to `rows`.
///
/// Test function φ on [a, b]: rising linearly over the ramp, flat, then
/// falling; zero at both ends. For dp/dt = F: −∫φ'p dt = ∫φF dt, so the
/// momentum enters only as ramp averages (its noise cut by √ramp) and never
/// differenced again. φ is linear in time on each ramp, so φ' is constant
/// there, and every integral is taken with Simpson's rule on the
/// (irregular) time stamps over even numbers of intervals: the ramps and
/// the flat part each span an even count, so the kinks of φ fall on nodes.
pub(super) fn window_rows(f: &Frame, rows: &mut Vec<Row>) {
    let s = f.s;
    let len = s.t.len();
    let cmd = s.align;
    let (window, ramp) = (f.form.window.max(4) & !1, f.form.ramp.max(2) & !1);
    // The windows' grid puts a window edge on the command line: a window
    // across it is left out, and the first windows of the motion (where
    // the joints accelerate through the friction's low-speed band, the
    // rows that tell viscous from Coulomb friction) are kept in every form.
    let mut a = cmd % window;
    // A logger stall far beyond the cycle (samples2 has 15–60 ms ones) makes
    // the quadrature and the five-point rates across it unreliable during
    // fast motion: such windows are left out.
    let median_dt = {
        let mut d: Vec<f64> = s.t.windows(2).map(|w| w[1] - w[0]).filter(|x| *x > 0.0).collect();
        let m = crate::stats::robust::upper_median_in_place(&mut d);
        if d.is_empty() { 0.01 } else { m }
    };
    while a + window < len {
        let b = a + window;
        let stalled = (a..b).any(|i| s.t[i + 1] - s.t[i] > STALL_FACTOR * median_dt);
        let valid = !stalled && (a..=b).all(|i| f.smp.ok[i]);
        // The drives switch on at line 101: the current jumps there and no
        // quadrature across the jump is right.
        let straddles = a < cmd && b >= cmd;
        if valid && !straddles {
            let w = Window::new(&s.t, a, b, ramp);
            for m in 0..=s.q.len() {
                rows.push(momentum_row(f, &w, m));
            }
            for c in 0..2 {
                rows.push(accel_row(f, &w, c));
            }
        }
        a = b;
    }
}

/// y = −∫φ'p − ∫φ(τ + Q_thr + ∂T/∂q) = ∫φ Q_effects (+ inertia, bias terms),
/// for rotational coordinate m.
fn momentum_row(f: &Frame, w: &Window, m: usize) -> Row {
    let (s, smp, model) = (f.s, f.smp, f.model);
    let known = |i: usize| {
        smp.q_thr[i][m]
            + smp.kg[i][m]
            + if m >= 1 {
                model.drives()[m - 1].torque_constant * s.current[m - 1][i]
            } else {
                0.0
            }
    };
    let (lhs, rhs) = (w.dphi_int(&|i| smp.p[i][m]), w.phi_int(&known));
    let y = -lhs - rhs;
    let mut x = vec![0.0; f.ncol];
    let mut unknown = Vec::new();
    // The momentum's parts cancel in the free-floating balance (angular
    // momentum stays near zero), so its scale is theirs.
    let scale = if f.columns {
        w.abs_dphi_int(&|i| smp.p_abs[i][m]) + w.phi_int(&|i| known(i).abs())
    } else {
        0.0
    };
    for (ci, c) in f.cands.iter().enumerate() {
        let col = f.offs[ci];
        match c.kind {
            // ∫φ(−q̇) = ∫φ'q: the encoder angle itself, no differencing.
            Kind::JointViscous(k) if m == k + 1 => x[col] = w.dphi_int(&|i| s.q[k][i]),
            // −f sgn(q̇) where the speed is known to be clear of zero;
            // inside the band, anywhere within ±f.
            Kind::JointCoulomb(k) if m == k + 1 => {
                let (slow, band) = (&f.slow[k], f.form.band);
                let sgn = |i: usize| {
                    let v = slow[i];
                    if v.abs() > band { -v.signum() } else { 0.0 }
                };
                x[col] = w.phi_int(&sgn);
                let inside = w.phi_int(&|i| if slow[i].abs() > band { 0.0 } else { 1.0 });
                if inside > 0.0 {
                    unknown.push((col, inside));
                }
            }
            Kind::TorqueConstant(k) if m == k + 1 => x[col] = w.phi_int(&|i| s.current[k][i]),
            Kind::PuckDrag => x[col] = w.phi_int(&|i| smp.q_drag[i][m]),
            Kind::ThrustScale => x[col] = w.phi_int(&|i| smp.q_thr[i][m]),
            // p_true = p_nom + ΔI [m ≤ body] ω_body.
            Kind::Inertia(body) if m <= body => x[col] = w.dphi_int(&|i| smp.omega[i][body]),
            // θ̇ read low by β: p_nom = p − βH_m0 and ∂T/∂q_nom = ∂T/∂q − β ∂(∂T/∂q)/∂θ̇.
            Kind::GyroBias => x[col] = w.dphi_int(&|i| smp.h0[i][m]) + w.phi_int(&|i| smp.kgs[i][m]),
            _ => {}
        }
    }
    // A censored current: its torque lies within ±k_τ h of the middle.
    let extra_var = if m >= 1 {
        let h = w.phi_int(&|i| model.drives()[m - 1].torque_constant * s.censor[m - 1][i]);
        h * h / 3.0
    } else {
        0.0
    };
    Row {
        imputed: m >= 1 && (w.first()..=w.last()).any(|i| s.imputed[m - 1][i]),
        group: Group::Momentum(m),
        t: (s.t[w.first()], s.t[w.last()]),
        y,
        x,
        scale,
        extra_var,
        unknown,
    }
}

/// Accelerometer row, Table axis c: f = F/M + d/dt(T₀ρ̇_IMU), gravity cancels.
/// y = −∫φ'T₀ρ̇ − ∫φ(T₀f − F_thr/M) = −∫φF_eff/M + ∫φ'T₀θ̇ perp(δ) + β∫φ'T₀ perp(ρ).
fn accel_row(f: &Frame, w: &Window, c: usize) -> Row {
    let (s, smp) = (f.s, f.smp);
    let m_total = f.model.total_mass();
    let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
    let (lhs, rhs) = (
        w.dphi_int(&|i| comp(smp.rho_dot_imu[i])),
        w.phi_int(&|i| comp(smp.spec_force[i]) - comp(smp.f_thr[i]) / m_total),
    );
    let y = -lhs - rhs;
    let scale = lhs.abs() + rhs.abs();
    let mut x = vec![0.0; f.ncol];
    for (ci, cand) in f.cands.iter().enumerate() {
        let col = f.offs[ci];
        match cand.kind {
            Kind::PuckDrag => x[col] = -w.phi_int(&|i| comp(smp.f_drag[i])) / m_total,
            Kind::ThrustScale => x[col] = -w.phi_int(&|i| comp(smp.f_thr[i])) / m_total,
            Kind::ImuOffset => {
                for (e, dir) in [Vec2::new(0.0, 1.0), Vec2::new(-1.0, 0.0)].into_iter().enumerate() {
                    x[col + e] = w.dphi_int(&|i| comp(rotate(smp.theta[i], dir) * s.gyro[i]));
                }
            }
            Kind::GyroBias => x[col] = w.dphi_int(&|i| comp(smp.perp_rho_imu[i])),
            _ => {}
        }
    }
    Row {
        group: Group::Accel(c),
        t: (s.t[w.first()], s.t[w.last()]),
        y,
        x,
        scale,
        imputed: false,
        extra_var: 0.0,
        unknown: Vec::new(),
    }
}
