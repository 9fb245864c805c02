//! The alternate analysis (thesis §4.6): integrate the equations of motion
//! from the state just before the maneuver and compare the integrated
//! positions with the recorded ones.
//!
//! * **Initial state**: a least-squares line through each coordinate over a
//!   span before line 101 (default 0.3 s), evaluated at t = 0: the average
//!   position carried to the command, with the average velocity. The system
//!   CM comes from ARToolkit's base pose and the joint angles; the base rate
//!   from the gyro, which is far less noisy than differenced vision.
//! * **Integration**: the simulator's Dormand–Prince 5(4), one segment per
//!   recorded interval, so that the recorded inputs (currents interpolated
//!   linearly, the thrust of field 8 held) are smooth inside each segment.
//! * **Joint torques** ([`TorqueLaw`]): the measured currents × k_τ; the
//!   thesis's PD law; or a PD law with a torque limit fitted to the run
//!   ([`fit`]).
//! * **Outputs**: the base origin's inertial position r_O0 = r_cm + T₀ ⁰ρ_O0,
//!   the attitude and the joint angles at every recorded line.

pub mod fit;
pub mod folder;
pub mod output;

use crate::math::{Vec2, rotate, unwrap_angles};
use crate::model::{MAX_DOF, MAX_JOINTS, Model, Workspace};
use crate::ode::{IntegrationError, Stats, Tolerances, integrate_from};
use crate::recording::Recording;
use serde::Serialize;

/// Which torques drive the joints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum TorqueLaw {
    /// τ = k_τ × recorded current, linearly interpolated between lines, times `scale`.
    Measured {
        /// Multiplier on the recorded torques (1 = as recorded).
        scale: f64,
    },
    /// τ_j = clip(k_p,j (q_ss,j − q_j) − k_d,j q̇_{rate_of\[j\]}, ±limit_j).
    Pd(PdLaw),
}

/// A PD law per free joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PdLaw {
    /// Proportional gains (N m/rad).
    pub kp: Vec<f64>,
    /// Derivative gains (N m s/rad).
    pub kd: Vec<f64>,
    /// Targets: the recording's steady-state angles (rad).
    pub q_ss: Vec<f64>,
    /// Which joint's rate the derivative term uses (index among the free
    /// joints); the thesis's printed τ₂ uses q̇₁.
    pub rate_of: Vec<usize>,
    /// Torque limits (N m); infinite for none.
    pub limit: Vec<f64>,
    /// The DC motor's voltage limit per joint, (stall torque k_τ i_s (N m),
    /// no-load speed ω₀ (rad/s)): torque ∈ [−τ_s(1 + q̇/ω₀), τ_s(1 − q̇/ω₀)].
    /// `None` for a law without it (the thesis's).
    pub motor: Vec<Option<(f64, f64)>>,
}

impl PdLaw {
    /// The torques at (q, q̇).
    #[inline]
    pub fn torque(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        for j in 0..self.kp.len() {
            let t = self.kp[j] * (self.q_ss[j] - q[j]) - self.kd[j] * qd[self.rate_of[j]];
            let mut t = t.clamp(-self.limit[j], self.limit[j]);
            if let Some((ts, w0)) = self.motor[j] {
                let back = ts * qd[j] / w0;
                t = t.clamp(-ts - back, ts - back);
            }
            out[j] = t;
        }
    }
}

/// The thesis's printed τ₂ uses q̇₁ (`Printed`), probably a typo for q̇₂
/// (`Corrected`, the default: a derivative term on its own joint, as every
/// PD joint controller has).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum)]
pub enum PdVariant {
    /// τ₂ = −8 q̇₂ − 80 (q₂ − q₂ss).
    Corrected,
    /// τ₂ = −8 q̇₁ − 80 (q₂ − q₂ss), as printed.
    Printed,
}

/// The thesis's PD law (§4.6): τ₁ = −7 q̇₁ − 125 (q₁ − q₁ss),
/// τ₂ = −8 q̇₂ (or q̇₁) − 80 (q₂ − q₂ss). `gains` = [(k_d, k_p) per joint].
pub fn thesis_pd(gains: &[(f64, f64)], q_ss: &[f64], variant: PdVariant) -> PdLaw {
    let n = q_ss.len();
    PdLaw {
        kp: (0..n).map(|j| gains[j.min(gains.len() - 1)].1).collect(),
        kd: (0..n).map(|j| gains[j.min(gains.len() - 1)].0).collect(),
        q_ss: q_ss.to_vec(),
        rate_of: (0..n)
            .map(|j| if variant == PdVariant::Printed && j == 1 { 0 } else { j })
            .collect(),
        limit: vec![f64::INFINITY; n],
        motor: vec![None; n],
    }
}

/// The thesis's gains: (k_d, k_p) for joints 1 and 2.
pub const THESIS_GAINS: [(f64, f64); 2] = [(7.0, 125.0), (8.0, 80.0)];

/// Settings of the alternate analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IntegrateOptions {
    /// Span before line 101 averaged for the initial state (s).
    pub span: f64,
    /// Span at the end of the run averaged for the steady-state angles (s).
    pub steady_span: f64,
    /// Integrator tolerances.
    pub rtol: f64,
    /// Integrator tolerances.
    pub atol: f64,
}

impl Default for IntegrateOptions {
    fn default() -> Self {
        IntegrateOptions {
            span: 0.3,
            steady_span: 0.5,
            rtol: 1e-8,
            atol: 1e-10,
        }
    }
}

impl IntegrateOptions {
    /// The integrator tolerances.
    pub fn tolerances(&self) -> Tolerances {
        Tolerances {
            rtol: self.rtol,
            atol: self.atol,
            ..Default::default()
        }
    }
}

/// What the integration needs from a recording, prepared once.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// 0-based index of the alignment line (the recording's `align`), where
    /// the integration starts.
    pub align: usize,
    /// Time from the alignment line (line 101 of `Data.txt`) (s).
    pub t: Vec<f64>,
    /// Free-joint angles, `q[k][i]` (rad).
    pub q: Vec<Vec<f64>>,
    /// Recorded joint torques k_τ·i of the free joints (N m).
    pub torque: Vec<Vec<f64>>,
    /// Thrust (N) and the thrusters it is split over.
    pub thrust: Vec<f64>,
    /// Thruster ids.
    pub thrusters: Vec<u32>,
    /// Base origin x, y in the Table frame, attitude (unwrapped); NaN in dropouts.
    pub base: [Vec<f64>; 3],
    /// The initial state at t = 0: (x_cm, y_cm, θ, q…, ẋ_cm, ẏ_cm, θ̇, q̇…).
    pub y0: Vec<f64>,
    /// Steady-state angles of the free joints (rad).
    pub q_ss: Vec<f64>,
}

/// Least-squares line through (t, v) for t in [a, b), finite v only:
/// the value at t = `at` and the slope.
fn line_fit(t: &[f64], v: &[f64], a: f64, b: f64, at: f64) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(v)
        .filter(|(t, v)| **t >= a && **t < b && v.is_finite())
        .map(|(t, v)| (*t, *v))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let mv = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let stt = pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    let stv = pts.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum::<f64>();
    let slope = if stt > 0.0 { stv / stt } else { 0.0 };
    Some((mv + slope * (at - mt), slope))
}

/// Errors of the alternate analysis.
#[derive(Debug, thiserror::Error)]
pub enum IntegrateError {
    /// Too few samples before the maneuver.
    #[error(
        "{path}: fewer than 3 usable samples in the {span} s before t = 0 (the run's alignment line: line 101 of a Data.txt run) for the initial state ({what}){why}"
    )]
    NoInitialState {
        /// File.
        path: String,
        /// The span.
        span: f64,
        /// Which coordinate.
        what: String,
        /// Why there are none, when it is known (starting with ": ").
        why: String,
    },
    /// The integrator failed.
    #[error("{path}: {source}")]
    Integration {
        /// File.
        path: String,
        /// Cause.
        source: IntegrationError,
    },
}

/// Prepare a recording: initial state, steady state, inputs.
pub fn prepare(
    model: &Model,
    thrusters: &[u32],
    rec: &Recording,
    opt: &IntegrateOptions,
) -> Result<Prepared, IntegrateError> {
    let t = rec.realigned_time();
    let free = model.free_joints().to_vec();
    let n = free.len();
    let q: Vec<Vec<f64>> = free.iter().map(|&j| rec.q[j - 1].clone()).collect();
    // A run aligned on the arm's power-on has no joint angle before it:
    // the state before the maneuver (the vision CM needs the angles too)
    // is not known.
    if rec.align > 0
        && let Some(k) = (0..n).find(|&k| q[k][..rec.align].iter().all(|v| v.is_nan()))
    {
        return Err(IntegrateError::NoInitialState {
            path: rec.source.display().to_string(),
            span: opt.span,
            what: format!("angle of joint {}", free[k]),
            why: ": the joint angles before the alignment line are not measurements (NaN: the run is aligned on the arm's power-on, before which the servos report no angle), so the state before the maneuver is not known and the equations of motion cannot be integrated from it".into(),
        });
    }
    // A current left out as a glitch (NaN, `recording::glitch`) is an
    // input the integrator cannot skip: it is interpolated from the lines
    // either side, over at most a few lines of one run.
    let torque: Vec<Vec<f64>> = free
        .iter()
        .enumerate()
        .map(|(k, &j)| {
            let tau: Vec<f64> = rec.current[j - 1]
                .iter()
                .map(|i| i * model.drives()[k].torque_constant)
                .collect();
            if tau.iter().all(|v| v.is_finite()) {
                tau
            } else {
                fill_gaps(&tau).0
            }
        })
        .collect();
    let theta = unwrap_angles(&rec.theta);
    // The system CM from vision at every line.
    let origin = model.base_origin();
    let mut ws = Workspace::new();
    let mut cm = [vec![f64::NAN; rec.len()], vec![f64::NAN; rec.len()]];
    let mut qq = [0.0; MAX_JOINTS];
    for i in 0..rec.len() {
        if !rec.vision_ok(i) {
            continue;
        }
        for k in 0..n {
            qq[k] = q[k][i];
        }
        ws.set_configuration(model, &qq[..n]);
        let rho = rotate(theta[i], ws.position(model, &origin));
        cm[0][i] = rec.base_x[i] - rho.x;
        cm[1][i] = rec.base_y[i] - rho.y;
    }
    let (a, b) = (-opt.span, 0.0);
    let err = |what: &str| IntegrateError::NoInitialState {
        path: rec.source.display().to_string(),
        span: opt.span,
        what: what.into(),
        why: String::new(),
    };
    let mut y0 = vec![0.0; 2 * (n + 3)];
    let d = n + 3;
    let (x, vx) = line_fit(&t, &cm[0], a, b, 0.0).ok_or_else(|| err("CM x from vision"))?;
    let (y, vy) = line_fit(&t, &cm[1], a, b, 0.0).ok_or_else(|| err("CM y from vision"))?;
    let (th, _) = line_fit(&t, &theta, a, b, 0.0).ok_or_else(|| err("attitude from vision"))?;
    let (thd, _) = line_fit(&t, &rec.gyro_rate, a, b, 0.0).ok_or_else(|| err("gyro rate"))?;
    y0[0] = x;
    y0[1] = y;
    y0[2] = th;
    y0[d] = vx;
    y0[d + 1] = vy;
    y0[d + 2] = thd;
    for k in 0..n {
        let (qk, qdk) = line_fit(&t, &q[k], a, b, 0.0).ok_or_else(|| err("joint angle"))?;
        y0[3 + k] = qk;
        y0[d + 3 + k] = qdk;
    }
    let t_end = *t.last().unwrap_or(&0.0);
    let q_ss = (0..n)
        .map(|k| {
            let v: Vec<f64> = t
                .iter()
                .zip(&q[k])
                .filter(|(t, v)| **t >= t_end - opt.steady_span && v.is_finite())
                .map(|(_, v)| *v)
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        })
        .collect();
    Ok(Prepared {
        align: rec.align,
        t,
        q,
        torque,
        thrust: rec.thrust.clone(),
        thrusters: thrusters.to_vec(),
        base: [rec.base_x.clone(), rec.base_y.clone(), theta],
        y0,
        q_ss,
    })
}

/// Most integrator steps per recorded line, over a whole run, before an
/// integration gives up (a smooth run takes about one).
pub const STEPS_PER_LINE: usize = 200;

/// An integrated trajectory at the recorded lines from line 101 on.
#[derive(Debug, Clone, Serialize)]
pub struct Trajectory {
    /// Index of the first line (101, 0-based 100).
    pub first: usize,
    /// Base origin x, y (m, Table frame) and attitude (rad), per line from `first`.
    pub base: [Vec<f64>; 3],
    /// Free joint angles (rad).
    pub q: Vec<Vec<f64>>,
    /// Full state at each line (for momentum checks).
    #[serde(skip)]
    pub states: Vec<Vec<f64>>,
    /// Right-hand-side evaluations.
    pub evals: usize,
}

/// Integrate from t = 0 to the end of the recording under `law`.
pub fn integrate_run(
    model: &Model,
    p: &Prepared,
    law: &TorqueLaw,
    tol: &Tolerances,
) -> Result<Trajectory, IntegrationError> {
    integrate_run_with(model, p, law, tol, None)
}

/// Generalized forces beyond the nominal model during an integration:
/// `(model, workspace at the state, state y (CM inertial), force to add to)`.
pub type ExtraForces<'a> = &'a (dyn Fn(&Model, &Workspace, &[f64], &mut crate::model::GenForce) + Sync);

/// [`integrate_run`] with extra generalized forces (the diagnosis's effects).
pub fn integrate_run_with(
    model: &Model,
    p: &Prepared,
    law: &TorqueLaw,
    tol: &Tolerances,
    extra: Option<ExtraForces>,
) -> Result<Trajectory, IntegrationError> {
    let first = p.align.min(p.t.len() - 1);
    integrate_span_with(model, p, law, tol, extra, first, p.t.len(), &p.y0)
}

/// [`integrate_run_with`] over lines `first..stop` only, from the state
/// `y0` at line `first` (short-horizon integrations, "multiple shooting",
/// whose drift from the torques' noise stays small).
#[allow(clippy::too_many_arguments)]
pub fn integrate_span_with(
    model: &Model,
    p: &Prepared,
    law: &TorqueLaw,
    tol: &Tolerances,
    extra: Option<ExtraForces>,
    first: usize,
    stop: usize,
    y0: &[f64],
) -> Result<Trajectory, IntegrationError> {
    let n = p.q.len();
    let d = n + 3;
    let stop = stop.min(p.t.len());
    let mut y = y0.to_vec();
    let mut ws = Workspace::new();
    let origin = model.base_origin();
    let mut traj = Trajectory {
        first,
        base: [Vec::new(), Vec::new(), Vec::new()],
        q: vec![Vec::new(); n],
        states: Vec::new(),
        evals: 0,
    };
    let push = |ws: &mut Workspace, y: &[f64], traj: &mut Trajectory| {
        ws.set_configuration(model, &y[3..d]);
        let r = Vec2::new(y[0], y[1]) + rotate(y[2], ws.position(model, &origin));
        traj.base[0].push(r.x);
        traj.base[1].push(r.y);
        traj.base[2].push(y[2]);
        for k in 0..n {
            traj.q[k].push(y[3 + k]);
        }
        traj.states.push(y.to_vec());
    };
    let mut ws_out = Workspace::new();
    push(&mut ws_out, &y, &mut traj);
    let mut stats = Stats::default();
    let mut h: Option<f64> = None;
    // A step budget for the whole run: a smooth run takes about one step per
    // line; a law that makes the equations stiff (a fit wandering to huge
    // gains, say) fails fast instead of crawling for minutes.
    let budget = STEPS_PER_LINE * p.t.len();
    let mut used = 0usize;
    for i in first..stop.saturating_sub(1) {
        let (t0, t1) = (p.t[i], p.t[i + 1]);
        let seg_tol = Tolerances {
            max_steps: budget.saturating_sub(used).clamp(1, tol.max_steps),
            ..*tol
        };
        let tol = &seg_tol;
        let thrust = p.thrust[i] / p.thrusters.len().max(1) as f64;
        let (st, hn) = integrate_from(
            |t, y, dy| {
                let mut tau = [0.0; MAX_JOINTS];
                match law {
                    TorqueLaw::Measured { scale } => {
                        let s = (t - t0) / (t1 - t0);
                        for k in 0..n {
                            tau[k] = scale * (p.torque[k][i] + s * (p.torque[k][i + 1] - p.torque[k][i]));
                        }
                    }
                    TorqueLaw::Pd(pd) => pd.torque(&y[3..d], &y[d + 3..2 * d], &mut tau[..n]),
                }
                rhs(model, &mut ws, y, &tau[..n], &p.thrusters, thrust, extra, dy);
            },
            t0,
            &mut y,
            t1,
            tol,
            h,
            |_| {},
        )?;
        h = Some(hn);
        used += st.accepted + st.rejected;
        stats.evals += st.evals;
        push(&mut ws_out, &y, &mut traj);
    }
    traj.evals = stats.evals;
    Ok(traj)
}

/// The free-floating equations of motion with joint torques and thrusters.
#[inline]
#[allow(clippy::too_many_arguments)]
fn rhs(
    model: &Model,
    ws: &mut Workspace,
    y: &[f64],
    tau: &[f64],
    thrusters: &[u32],
    thrust_each: f64,
    extra: Option<ExtraForces>,
    dy: &mut [f64],
) {
    let d = model.n_dof();
    ws.update(model, &y[3..d], &y[d + 2..2 * d]);
    let mut g = model.zero_force();
    if thrust_each != 0.0 {
        ws.add_thrusters(model, thrusters, thrust_each, &mut g);
    }
    if let Some(f) = extra {
        f(model, ws, y, &mut g);
    }
    let a = ws.forward(model, tau, &g);
    dy[..d].copy_from_slice(&y[d..2 * d]);
    let acc = rotate(y[2], a.cm);
    dy[d] = acc.x;
    dy[d + 1] = acc.y;
    dy[d + 2..2 * d].copy_from_slice(a.rot());
}

/// Linear interpolation over NaN gaps (for plotting and comparison only,
/// as the thesis did); returns the filled series and which entries were filled.
pub fn fill_gaps(v: &[f64]) -> (Vec<f64>, Vec<bool>) {
    let mut out = v.to_vec();
    let mut filled = vec![false; v.len()];
    let mut i = 0;
    while i < v.len() {
        if v[i].is_finite() {
            i += 1;
            continue;
        }
        let start = i;
        while i < v.len() && !v[i].is_finite() {
            i += 1;
        }
        let before = start.checked_sub(1).map(|k| v[k]);
        let after = v.get(i).copied();
        for k in start..i {
            out[k] = match (before, after) {
                (Some(a), Some(b)) => a + (b - a) * (k + 1 - start) as f64 / (i + 1 - start) as f64,
                (Some(a), None) => a,
                (None, Some(b)) => b,
                (None, None) => f64::NAN,
            };
            filled[k] = out[k].is_finite();
        }
    }
    (out, filled)
}

const _: () = assert!(MAX_DOF >= 3);
