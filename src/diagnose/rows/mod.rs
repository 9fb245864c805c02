//! The equations the diagnosis fits, in forms that do not amplify noise.
//!
//! * **Momentum rows** (one per window and rotational coordinate): Lagrange's
//!   equations integrated over a window [a, b],
//!   p(b) − p(a) = ∫ (Q + ∂T/∂q) dt with p = H⁺u̇ and ∂T/∂q from q, θ̇, q̇
//!   only: once-differenced angles and the gyro rate, never q̈. The θ row is
//!   the angular momentum about the system CM.
//! * **Accelerometer rows** (per window, Table frame): the specific force
//!   integrated, minus the IMU point's velocity relative to the CM,
//!   ∫ T₀f dt − [T₀ ⁰ρ̇_IMU] = Δv_cm − g Δt: again once-differenced angles.
//! * **Vision rows** (per line): the system CM from ARToolkit's base pose,
//!   r_cm(t) = r₀ + v₀t + ½gt² + (1/M)∫∫F dt, with r₀, v₀ eliminated per run.
//! * **Attitude rows** (per line): ARToolkit's θ minus the integrated gyro,
//!   θ_vis − ∫θ̇_gyro = const + β t for a gyro bias β.
//!
//! Under the nominal model every row is zero plus noise. Each candidate
//! effect contributes columns, linear in its parameters and exact for the
//! physics of the vocabulary (conventions.md), so the fit is a weighted
//! linear least-squares problem.

pub mod library;
pub mod numeric;

use crate::diagnose::candidates::{Candidate, Kind};
use crate::math::{Vec2, perp, rotate};
use crate::model::{BodyPoint, MAX_BODIES, Model, Workspace};

/// How the rows are built: the window of the weak form, and how the
/// Coulomb friction's sign is read at low speed. The diagnosis builds the
/// rows in the default form and refits its effects in others, so that an
/// estimate that depends on these choices is seen to.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RowForm {
    /// Lines per window of the momentum and accelerometer rows (~0.2 s; even).
    pub window: usize,
    /// Lines of each ramp of the windows' test function (even: see the quadrature).
    pub ramp: usize,
    /// Half-width (lines) of the local straight-line fit of each encoder
    /// that reads the joint's speed for the friction's sign: a five-point
    /// difference of a quantised encoder is 0 or ±1 count per step at low
    /// speed, a longer fit is not.
    pub sign_half_window: usize,
    /// Speed (rad/s) below which the Coulomb friction's sign is not known:
    /// there the friction is anywhere within ±f (stiction, settling, and a
    /// smoothing width that the conventions leave open), and the row says so
    /// by its `unknown` part instead of by a guessed value (weighed as a
    /// uniform unknown in the fit, profiled out in the adequacy checks).
    pub band: f64,
    /// Use the model's CM velocity for the drag (true), or one straight line
    /// through the camera's CM per run (the approximate form).
    pub model_cm_velocity: bool,
}

impl Default for RowForm {
    fn default() -> Self {
        RowForm {
            window: 20,
            ramp: 4,
            sign_half_window: 6,
            band: 0.06,
            model_cm_velocity: true,
        }
    }
}

/// One window [a, b] of the weak form, with its test function φ: rising
/// linearly over `ramp` lines, flat, then falling; zero at both ends.
/// φ is linear in time on each ramp, so φ' is constant there, and every
/// integral is taken with Simpson's rule on the (irregular) time stamps
/// over even numbers of intervals: the ramps and the flat part each span
/// an even count, so the kinks of φ fall on nodes.
#[derive(Debug, Clone, Copy)]
pub struct Window<'a> {
    t: &'a [f64],
    a: usize,
    b: usize,
    up: usize,
    down: usize,
    t_up: f64,
    t_down: f64,
}

impl<'a> Window<'a> {
    /// The window of lines a..=b of stamps `t` (b − a and `ramp` even).
    pub fn new(t: &'a [f64], a: usize, b: usize, ramp: usize) -> Window<'a> {
        let (up, down) = (a + ramp, b - ramp);
        Window {
            t,
            a,
            b,
            up,
            down,
            t_up: t[up] - t[a],
            t_down: t[b] - t[down],
        }
    }

    /// φ at line i.
    pub fn phi(&self, i: usize) -> f64 {
        if i <= self.up {
            (self.t[i] - self.t[self.a]) / self.t_up
        } else if i >= self.down {
            (self.t[self.b] - self.t[i]) / self.t_down
        } else {
            1.0
        }
    }

    fn simpson(&self, i0: usize, i1: usize, f: &dyn Fn(usize) -> f64) -> f64 {
        let t = self.t;
        let mut acc = 0.0;
        let mut i = i0;
        while i + 2 <= i1 {
            let (h0, h1) = (t[i + 1] - t[i], t[i + 2] - t[i + 1]);
            let (f0, f1, f2) = (f(i), f(i + 1), f(i + 2));
            acc += (h0 + h1) / 6.0 * ((2.0 - h1 / h0) * f0 + (h0 + h1).powi(2) / (h0 * h1) * f1 + (2.0 - h0 / h1) * f2);
            i += 2;
        }
        acc
    }

    /// ∫φ' g dt.
    pub fn dphi_int(&self, g: &dyn Fn(usize) -> f64) -> f64 {
        self.simpson(self.a, self.up, g) / self.t_up - self.simpson(self.down, self.b, g) / self.t_down
    }

    /// ∫|φ'| g dt.
    pub fn abs_dphi_int(&self, g: &dyn Fn(usize) -> f64) -> f64 {
        self.simpson(self.a, self.up, g) / self.t_up + self.simpson(self.down, self.b, g) / self.t_down
    }

    /// ∫φ g dt.
    pub fn phi_int(&self, g: &dyn Fn(usize) -> f64) -> f64 {
        self.simpson(self.a, self.b, &|i| self.phi(i) * g(i))
    }
}

/// A step longer than this many times the median makes a window unusable.
pub const STALL_FACTOR: f64 = 2.5;

/// The row groups, each with its own noise level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Group {
    /// Momentum of rotational coordinate m (0 = θ, k = q_k of the free joints).
    Momentum(usize),
    /// Accelerometer-integrated CM velocity, Table x (0) or y (1).
    Accel(usize),
    /// CM position from vision, Table x or y.
    Vision(usize),
    /// Vision attitude minus integrated gyro.
    Attitude,
}

impl Group {
    /// Readable name.
    pub fn name(&self, free: &[usize]) -> String {
        match *self {
            Group::Momentum(0) => "angular momentum about the CM".into(),
            Group::Momentum(m) => format!("joint {} momentum", free.get(m - 1).copied().unwrap_or(m)),
            Group::Accel(c) => format!("accelerometer CM velocity {}", ["x", "y"][c]),
            Group::Vision(c) => format!("vision CM position {}", ["x", "y"][c]),
            Group::Attitude => "vision attitude − integrated gyro".into(),
        }
    }

    /// Unit of the rows.
    pub fn unit(&self) -> &'static str {
        match self {
            Group::Momentum(_) => "kg m²/s",
            Group::Accel(_) => "m/s",
            Group::Vision(_) => "m",
            Group::Attitude => "rad",
        }
    }
}

/// One row: its group, time span, measurement and one value per candidate column.
#[derive(Debug, Clone)]
pub struct Row {
    /// Group.
    pub group: Group,
    /// Start and end time (s from line 101).
    pub t: (f64, f64),
    /// Measurement (nominal model: zero plus noise).
    pub y: f64,
    /// Signature: one entry per column of the candidate list.
    pub x: Vec<f64>,
    /// Size of the terms whose balance `y` is (same unit), for a relative
    /// noise floor on recordings without sensor noise; zero when the row has
    /// no such scale.
    pub scale: f64,
    /// The row's window holds an imputed current (a momentum row only).
    pub imputed: bool,
    /// Variance the row has beyond its group's noise, known in advance: a
    /// censored (clipped) current's torque, uniform within its interval.
    pub extra_var: f64,
    /// Parts of the row known only to within ±β_col·w: the Coulomb friction
    /// inside the low-speed band, (column, w); see
    /// [`crate::diagnose::select::row_unknown_bound`].
    pub unknown: Vec<(usize, f64)>,
}

/// All rows of one run.
#[derive(Debug, Clone)]
pub struct RunRows {
    /// Run name.
    pub run: String,
    /// Rows.
    pub rows: Vec<Row>,
}

/// The signals of one run that the rows need, in SI, free joints only.
#[derive(Debug, Clone)]
pub struct RunSignals {
    /// Run name.
    pub name: String,
    /// 0-based index of the alignment line (the recording's `align`).
    pub align: usize,
    /// Time from line 101 (s).
    pub t: Vec<f64>,
    /// Free-joint angles.
    pub q: Vec<Vec<f64>>,
    /// Free-joint rates (exact five-point differences).
    pub qd: Vec<Vec<f64>>,
    /// Gyro rate θ̇.
    pub gyro: Vec<f64>,
    /// Free-joint currents (A).
    pub current: Vec<Vec<f64>>,
    /// Thrust (N).
    pub thrust: Vec<f64>,
    /// Accelerometer, link 0 frame (m/s²).
    pub accel: [Vec<f64>; 2],
    /// ARToolkit base origin (Table frame) and unwrapped attitude; NaN in dropouts.
    pub base: [Vec<f64>; 3],
    /// Per free joint, the lines whose current reading was imputed (a
    /// clipped reading replaced by the drive's saturated current): the
    /// torque there is a model's guess, not a measurement.
    pub imputed: Vec<Vec<bool>>,
    /// Per free joint and line, the half-width (A) of the interval a
    /// censored current reading is known to lie in (0: a measurement);
    /// `current` holds the interval's middle there.
    pub censor: Vec<Vec<f64>>,
    /// The system CM's velocity (Table frame) per line as the model with
    /// the current estimates of the external forces implies it
    /// ([`crate::momentum::cm_velocity`]); `None`: a straight line through
    /// the camera's CM.
    pub v_cm: Option<Vec<Vec2>>,
}

/// Build the rows of one run for the candidate list.
pub fn build(model: &Model, thrusters: &[u32], s: &RunSignals, cands: &[Candidate], form: &RowForm) -> RunRows {
    let n = s.q.len();
    let nb = n + 1;
    let len = s.t.len();
    let ncol: usize = cands.iter().map(|c| c.columns()).sum();
    let m_total = model.total_mass();
    let imu = model.imu();
    let origin = model.base_origin();
    let pucks: Vec<BodyPoint> = model.pucks().to_vec();
    let n_thr = thrusters.len().max(1) as f64;

    // Attitude for rotating link-0 vectors into the Table frame: vision,
    // filled across dropouts.
    let (theta, _) = crate::integrate::fill_gaps(&s.base[2]);

    // Per-sample quantities.
    let mut ok = vec![false; len];
    let mut p = vec![[0.0; MAX_BODIES]; len];
    let mut kg = vec![[0.0; MAX_BODIES]; len];
    let mut kgs = vec![[0.0; MAX_BODIES]; len];
    let mut h0 = vec![[0.0; MAX_BODIES]; len];
    let mut p_abs = vec![[0.0; MAX_BODIES]; len]; // Σ_k |H_mk u̇_k|: the momentum's parts

    let mut omega = vec![[0.0; MAX_BODIES]; len];
    let mut q_thr = vec![[0.0; MAX_BODIES]; len];
    let mut f_thr = vec![Vec2::zeros(); len]; // Table frame
    let mut q_drag = vec![[0.0; MAX_BODIES]; len]; // c = 1
    let mut f_drag = vec![Vec2::zeros(); len]; // Table frame, c = 1
    let mut rho_dot_imu = vec![Vec2::zeros(); len]; // Table frame
    let mut perp_rho_imu = vec![Vec2::zeros(); len]; // Table frame
    let mut spec_force = vec![Vec2::zeros(); len]; // Table frame
    let mut cm_vis = vec![Vec2::new(f64::NAN, f64::NAN); len];

    // CM velocity estimate (for the drag signature): a line through the
    // vision CM positions, refined below.
    let mut ws = Workspace::new();
    let mut qq = [0.0; crate::model::MAX_JOINTS];
    let mut rates = [0.0; MAX_BODIES];
    for i in 0..len {
        for k in 0..n {
            qq[k] = s.q[k][i];
        }
        ws.set_configuration(model, &qq[..n]);
        if s.base[0][i].is_finite() && s.base[1][i].is_finite() && s.base[2][i].is_finite() {
            let r = rotate(s.base[2][i], ws.position(model, &origin));
            cm_vis[i] = Vec2::new(s.base[0][i] - r.x, s.base[1][i] - r.y);
        }
    }
    // The thrust's own contribution to the CM velocity and position (known),
    // so that the line through the vision CM is the free drift.
    let mut vthr_pre = vec![Vec2::zeros(); len];
    let mut dthr_pre = vec![Vec2::zeros(); len];
    if !thrusters.is_empty() {
        let mut f_pre = vec![Vec2::zeros(); len];
        for i in 0..len {
            if s.thrust[i] != 0.0 && theta[i].is_finite() && (0..n).all(|k| s.q[k][i].is_finite()) {
                for k in 0..n {
                    qq[k] = s.q[k][i];
                }
                ws.set_configuration(model, &qq[..n]);
                let mut g = model.zero_force();
                ws.add_thrusters(model, thrusters, s.thrust[i] / n_thr, &mut g);
                f_pre[i] = rotate(theta[i], Vec2::new(g.v[0], g.v[1])) / m_total;
            }
        }
        for i in 0..len.saturating_sub(1) {
            let dt = s.t[i + 1] - s.t[i];
            vthr_pre[i + 1] = vthr_pre[i] + 0.5 * (f_pre[i] + f_pre[i + 1]) * dt;
            dthr_pre[i + 1] = dthr_pre[i] + 0.5 * (vthr_pre[i] + vthr_pre[i + 1]) * dt;
        }
    }
    let v_drift = {
        let pts: Vec<(f64, Vec2)> = (0..len)
            .filter(|&i| cm_vis[i].x.is_finite())
            .map(|i| (s.t[i], cm_vis[i] - dthr_pre[i]))
            .collect();
        if pts.len() > 2 {
            let nn = pts.len() as f64;
            let mt = pts.iter().map(|p| p.0).sum::<f64>() / nn;
            let mv: Vec2 = pts.iter().map(|p| p.1).sum::<Vec2>() / nn;
            let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
            pts.iter().map(|p| (p.1 - mv) * (p.0 - mt)).sum::<Vec2>() / stt.max(1e-12)
        } else {
            Vec2::zeros()
        }
    };

    for i in 0..len {
        rates[0] = s.gyro[i];
        for k in 0..n {
            qq[k] = s.q[k][i];
            rates[k + 1] = s.qd[k][i];
        }
        // A line with an unknown reading (a glitch taken out as NaN,
        // `recording::glitch`) is left out with every window over it.
        let readings =
            s.accel[0][i].is_finite() && s.accel[1][i].is_finite() && s.current.iter().all(|c| c[i].is_finite());
        if !(rates[..nb].iter().all(|v| v.is_finite())
            && qq[..n].iter().all(|v| v.is_finite())
            && theta[i].is_finite()
            && readings)
        {
            continue;
        }
        ok[i] = true;
        ws.update(model, &qq[..n], &rates[..nb]);
        p[i] = ws.generalized_momentum();
        kg[i] = ws.kinetic_gradient();
        kgs[i] = ws.kinetic_gradient_rate_sensitivity();
        for m in 0..nb {
            h0[i][m] = ws.h_rot(m, 0);
            p_abs[i][m] = (0..nb).map(|k| (ws.h_rot(m, k) * rates[k]).abs()).sum();
        }
        omega[i][..nb].copy_from_slice(ws.omega());
        let th = theta[i];
        // Thrusters (known input).
        if s.thrust[i] != 0.0 && !thrusters.is_empty() {
            let mut g = model.zero_force();
            ws.add_thrusters(model, thrusters, s.thrust[i] / n_thr, &mut g);
            for m in 0..nb {
                q_thr[i][m] = g.v[m + 2];
            }
            f_thr[i] = rotate(th, Vec2::new(g.v[0], g.v[1]));
        }
        // Puck drag with c = 1: F_p = −v_p at each puck.
        let mut g = model.zero_force();
        let mut ft = Vec2::zeros();
        let vc = match (&s.v_cm, form.model_cm_velocity) {
            (Some(v), true) => v[i],
            _ => v_drift + vthr_pre[i],
        };
        for pk in &pucks {
            let v = vc + rotate(th, ws.velocity(model, pk));
            ft -= v;
            ws.add_point_force(model, pk, rotate(-th, -v), &mut g);
        }
        for m in 0..nb {
            q_drag[i][m] = g.v[m + 2];
        }
        f_drag[i] = ft;
        rho_dot_imu[i] = rotate(th, ws.velocity(model, &imu));
        perp_rho_imu[i] = rotate(th, perp(ws.position(model, &imu)));

        spec_force[i] = rotate(th, Vec2::new(s.accel[0][i], s.accel[1][i]));
    }

    // Column offsets.
    let mut offs = Vec::with_capacity(cands.len());
    let mut o = 0;
    for c in cands {
        offs.push(o);
        o += c.columns();
    }
    let mut rows = Vec::new();

    // ---------------------------------------------------------------- weak-form windows
    // Test function φ on [a, b]: rising linearly over RAMP lines, flat, then
    // falling; zero at both ends. For dp/dt = F: −∫φ'p dt = ∫φF dt, so the
    // momentum enters only as ramp averages (its noise cut by √RAMP) and
    // never differenced again.
    let cmd = s.align;
    // φ is linear in time on each ramp, so φ' is constant there, and every
    // integral is taken with Simpson's rule on the (irregular) time stamps
    // over even numbers of intervals: the ramps and the flat part each span
    // an even count, so the kinks of φ fall on nodes.
    // The joints' speed for the friction's sign: a local straight line
    // through each encoder, and where it is too slow to tell.
    let slow: Vec<Vec<f64>> =
        s.q.iter()
            .map(|q| local_slope(&s.t, q, form.sign_half_window))
            .collect();
    let (window, ramp) = (form.window.max(4) & !1, form.ramp.max(2) & !1);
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
        d.sort_by(|a, b| a.total_cmp(b));
        d.get(d.len() / 2).copied().unwrap_or(0.01)
    };
    while a + window < len {
        let b = a + window;
        let stalled = (a..b).any(|i| s.t[i + 1] - s.t[i] > STALL_FACTOR * median_dt);
        let valid = !stalled && (a..=b).all(|i| ok[i]);
        // The drives switch on at line 101: the current jumps there and no
        // quadrature across the jump is right.
        let straddles = a < cmd && b >= cmd;
        if valid && !straddles {
            let w = Window::new(&s.t, a, b, ramp);
            let dphi_int = |g: &dyn Fn(usize) -> f64| w.dphi_int(g);
            let phi_int = |g: &dyn Fn(usize) -> f64| w.phi_int(g);
            let abs_dphi_int = |g: &dyn Fn(usize) -> f64| w.abs_dphi_int(g);
            // Momentum rows: y = −∫φ'p − ∫φ(τ + Q_thr + ∂T/∂q) = ∫φ Q_effects (+ inertia, bias terms).
            for m in 0..nb {
                let known = |i: usize| {
                    q_thr[i][m]
                        + kg[i][m]
                        + if m >= 1 {
                            model.drives()[m - 1].torque_constant * s.current[m - 1][i]
                        } else {
                            0.0
                        }
                };
                let (lhs, rhs) = (dphi_int(&|i| p[i][m]), phi_int(&known));
                let y = -lhs - rhs;
                // The momentum's parts cancel in the free-floating balance
                // (angular momentum stays near zero), so its scale is theirs.
                let scale = abs_dphi_int(&|i| p_abs[i][m]) + phi_int(&|i| known(i).abs());
                let mut x = vec![0.0; ncol];
                let mut unknown = Vec::new();
                for (ci, c) in cands.iter().enumerate() {
                    let col = offs[ci];
                    match c.kind {
                        // ∫φ(−q̇) = ∫φ'q: the encoder angle itself, no differencing.
                        Kind::JointViscous(k) if m == k + 1 => x[col] = dphi_int(&|i| s.q[k][i]),
                        // −f sgn(q̇) where the speed is known to be clear of
                        // zero; inside the band, anywhere within ±f.
                        Kind::JointCoulomb(k) if m == k + 1 => {
                            let sgn = |i: usize| {
                                let v = slow[k][i];
                                if v.abs() > form.band { -v.signum() } else { 0.0 }
                            };
                            x[col] = phi_int(&sgn);
                            let inside = phi_int(&|i| if slow[k][i].abs() > form.band { 0.0 } else { 1.0 });
                            if inside > 0.0 {
                                unknown.push((col, inside));
                            }
                        }
                        Kind::TorqueConstant(k) if m == k + 1 => x[col] = phi_int(&|i| s.current[k][i]),
                        Kind::PuckDrag => x[col] = phi_int(&|i| q_drag[i][m]),
                        Kind::ThrustScale => x[col] = phi_int(&|i| q_thr[i][m]),
                        // p_true = p_nom + ΔI [m ≤ body] ω_body.
                        Kind::Inertia(body) if m <= body => x[col] = dphi_int(&|i| omega[i][body]),
                        // θ̇ read low by β: p_nom = p − βH_m0 and ∂T/∂q_nom = ∂T/∂q − β ∂(∂T/∂q)/∂θ̇.
                        Kind::GyroBias => x[col] = dphi_int(&|i| h0[i][m]) + phi_int(&|i| kgs[i][m]),
                        _ => {}
                    }
                }
                // A censored current: its torque lies within ±k_τ h of the middle.
                let extra_var = if m >= 1 {
                    let h = phi_int(&|i| model.drives()[m - 1].torque_constant * s.censor[m - 1][i]);
                    h * h / 3.0
                } else {
                    0.0
                };
                rows.push(Row {
                    imputed: m >= 1 && (a..=b).any(|i| s.imputed[m - 1][i]),
                    group: Group::Momentum(m),
                    t: (s.t[a], s.t[b]),
                    y,
                    x,
                    scale,
                    extra_var,
                    unknown,
                });
            }
            // Accelerometer rows (Table frame): f = F/M + d/dt(T₀ρ̇_IMU), gravity cancels.
            // y = −∫φ'T₀ρ̇ − ∫φ(T₀f − F_thr/M) = −∫φF_eff/M + ∫φ'T₀θ̇ perp(δ) + β∫φ'T₀ perp(ρ).
            for c in 0..2 {
                let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
                let (lhs, rhs) = (
                    dphi_int(&|i| comp(rho_dot_imu[i])),
                    phi_int(&|i| comp(spec_force[i]) - comp(f_thr[i]) / m_total),
                );
                let y = -lhs - rhs;
                let scale = lhs.abs() + rhs.abs();
                let mut x = vec![0.0; ncol];
                for (ci, cand) in cands.iter().enumerate() {
                    let col = offs[ci];
                    match cand.kind {
                        Kind::PuckDrag => x[col] = -phi_int(&|i| comp(f_drag[i])) / m_total,
                        Kind::ThrustScale => x[col] = -phi_int(&|i| comp(f_thr[i])) / m_total,
                        Kind::ImuOffset => {
                            for (e, dir) in [Vec2::new(0.0, 1.0), Vec2::new(-1.0, 0.0)].into_iter().enumerate() {
                                x[col + e] = dphi_int(&|i| comp(rotate(theta[i], dir) * s.gyro[i]));
                            }
                        }
                        Kind::GyroBias => x[col] = dphi_int(&|i| comp(perp_rho_imu[i])),
                        _ => {}
                    }
                }
                rows.push(Row {
                    group: Group::Accel(c),
                    t: (s.t[a], s.t[b]),
                    y,
                    x,
                    scale,
                    imputed: false,
                    extra_var: 0.0,
                    unknown: Vec::new(),
                });
            }
        }
        a = b;
    }

    // ---------------------------------------------------------------- per-line vision rows
    // Double integrals of the thrust and of the drag (c = 1) force per unit mass.
    let mut dthr = vec![Vec2::zeros(); len];
    let mut ddrag = vec![Vec2::zeros(); len];
    let (mut vthr, mut vdrag) = (Vec2::zeros(), Vec2::zeros());
    let mut gyro_int = vec![0.0; len];
    for i in 0..len.saturating_sub(1) {
        let dt = s.t[i + 1] - s.t[i];
        let (ft0, ft1) = (
            if ok[i] { f_thr[i] } else { Vec2::zeros() },
            if ok[i + 1] { f_thr[i + 1] } else { Vec2::zeros() },
        );
        let (fd0, fd1) = (
            if ok[i] { f_drag[i] } else { Vec2::zeros() },
            if ok[i + 1] { f_drag[i + 1] } else { Vec2::zeros() },
        );
        let vthr_new = vthr + 0.5 * (ft0 + ft1) * dt / m_total;
        let vdrag_new = vdrag + 0.5 * (fd0 + fd1) * dt / m_total;
        dthr[i + 1] = dthr[i] + 0.5 * (vthr + vthr_new) * dt;
        ddrag[i + 1] = ddrag[i] + 0.5 * (vdrag + vdrag_new) * dt;
        vthr = vthr_new;
        vdrag = vdrag_new;
        gyro_int[i + 1] = gyro_int[i] + 0.5 * (s.gyro[i] + s.gyro[i + 1]) * dt;
    }
    let vis: Vec<usize> = (0..len).filter(|&i| cm_vis[i].x.is_finite()).collect();
    for c in 0..2 {
        let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
        for &i in &vis {
            let mut x = vec![0.0; ncol];
            for (ci, cand) in cands.iter().enumerate() {
                let col = offs[ci];
                match cand.kind {
                    Kind::PuckDrag => x[col] = comp(ddrag[i]),
                    Kind::ThrustScale => x[col] = comp(dthr[i]),
                    Kind::TableTilt => x[col + c] = 0.5 * (s.t[i] - s.t[0]).powi(2),
                    _ => {}
                }
            }
            rows.push(Row {
                group: Group::Vision(c),
                t: (s.t[i], s.t[i]),
                y: comp(cm_vis[i]) - comp(dthr[i]),
                x,
                scale: 0.0,
                imputed: false,
                extra_var: 0.0,
                unknown: Vec::new(),
            });
        }
    }
    for &i in &vis {
        let mut x = vec![0.0; ncol];
        for (ci, cand) in cands.iter().enumerate() {
            if cand.kind == Kind::GyroBias {
                x[offs[ci]] = s.t[i] - s.t[0];
            }
        }
        // The integrated gyro's own quadrature error grows with the rotation.
        rows.push(Row {
            group: Group::Attitude,
            t: (s.t[i], s.t[i]),
            y: s.base[2][i] - gyro_int[i],
            x,
            scale: gyro_int[i].abs(),
            imputed: false,
            extra_var: 0.0,
            unknown: Vec::new(),
        });
    }
    project_nuisance(&mut rows);
    RunRows {
        run: s.name.clone(),
        rows,
    }
}

/// Remove the per-run unknowns of the per-line rows by projection
/// (Frisch–Waugh): the CM's initial position and velocity from the vision
/// rows (span{1, t} per component) and the attitude offset from the attitude
/// rows (span{1}).
fn project_nuisance(rows: &mut [Row]) {
    for g in [Group::Vision(0), Group::Vision(1), Group::Attitude] {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].group == g).collect();
        if idx.len() < 3 {
            continue;
        }
        let ts: Vec<f64> = idx.iter().map(|&i| rows[i].t.0).collect();
        let n = ts.len() as f64;
        let mt = ts.iter().sum::<f64>() / n;
        let stt: f64 = ts.iter().map(|t| (t - mt).powi(2)).sum();
        let with_slope = g != Group::Attitude;
        let project = |v: &[f64]| -> Vec<f64> {
            let mv = v.iter().sum::<f64>() / n;
            let slope = if with_slope {
                ts.iter().zip(v).map(|(t, x)| (t - mt) * (x - mv)).sum::<f64>() / stt.max(1e-300)
            } else {
                0.0
            };
            ts.iter().zip(v).map(|(t, x)| x - mv - slope * (t - mt)).collect()
        };
        let y: Vec<f64> = idx.iter().map(|&i| rows[i].y).collect();
        let yp = project(&y);
        let ncol = rows[idx[0]].x.len();
        for (k, &i) in idx.iter().enumerate() {
            rows[i].y = yp[k];
        }
        for c in 0..ncol {
            let col: Vec<f64> = idx.iter().map(|&i| rows[i].x[c]).collect();
            if col.iter().all(|v| *v == 0.0) {
                continue;
            }
            let cp = project(&col);
            for (k, &i) in idx.iter().enumerate() {
                rows[i].x[c] = cp[k];
            }
        }
    }
}

/// The slope of a local straight line through `v` at each line (±`half`
/// lines, unweighted, on the actual time stamps): a joint's speed read well
/// below one encoder count per line. NaN where fewer than three finite
/// values are near.
pub fn local_slope(t: &[f64], v: &[f64], half: usize) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            let pts: Vec<(f64, f64)> = (a..b).filter(|&k| v[k].is_finite()).map(|k| (t[k], v[k])).collect();
            if pts.len() < 3 {
                return f64::NAN;
            }
            let m = pts.len() as f64;
            let mt = pts.iter().map(|p| p.0).sum::<f64>() / m;
            let mv = pts.iter().map(|p| p.1).sum::<f64>() / m;
            let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
            if stt <= 0.0 {
                return f64::NAN;
            }
            pts.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum::<f64>() / stt
        })
        .collect()
}
