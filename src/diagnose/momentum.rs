//! The momentum audit: what conservation predicts for the base along the
//! recorded joint path, against what the camera saw.
//!
//! With no external force, the angular momentum about the system CM,
//! L = H_θθ(q) θ̇ + Σ_k H_θk(q) q̇_k, and the CM's velocity are constant.
//! Along a recorded joint path the base's rotation therefore follows
//!
//!   dθ = −Σ_k (H_θk / H_θθ)(q) dq_k + (L / H_θθ(q)) dt,
//!
//! whose first term needs neither torques nor a clock: it is a path
//! integral over the encoder readings. The base origin follows
//! r₀ = r_cm + R(θ) ⁰ρ_o(q), with r_cm moving in a straight line. The audit
//! fits the few unknowns of a run (θ and L at the start, r_cm and v_cm)
//! together with two ratios, recorded to predicted: ρ for the rotation the
//! arm's motion causes and κ for the translation. On quiet lines only
//! (before and after the motion) these ratios are immune to a lag or a
//! time warp between the camera and the encoders; the clock enters only
//! through the slow drift.
//!
//! The same propagation, with external forces (puck drag, a tilt, a
//! thrust), is exact for the base: it integrates L and v_cm line by line
//! along the recorded joints, so it is linear in the run's initial state
//! and the audit with effects is as exact as the nominal one
//! ([`ExternalModel`]).

use super::linfit::{LinFit, difference_noise, lstsq};
use crate::math::{Vec2, rotate};
use crate::model::{MAX_BODIES, MAX_JOINTS, Model, Workspace};
use serde::Serialize;

/// The external forces on the base the propagation includes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalModel {
    /// Puck drag c (N s/m): −c v at every puck.
    pub drag: f64,
    /// In-plane gravity (m/s², Table frame).
    pub tilt: Vec2,
    /// Thrusters fired when the thrust field is non-zero.
    pub thrusters: Vec<u32>,
    /// Delivered over commanded thrust.
    pub thrust_scale: f64,
    /// Base friction on the table: (c N s/m, c_rot N m s/rad), a force
    /// −c v_cm and a torque −c_rot θ̇.
    pub base_friction: (f64, f64),
}

impl ExternalModel {
    /// The same drag (which couples the base's motion to itself) with no
    /// forcing: for the responses to the initial state.
    pub fn homogeneous(&self) -> ExternalModel {
        ExternalModel {
            drag: self.drag,
            tilt: Vec2::zeros(),
            thrusters: self.thrusters.clone(),
            thrust_scale: 0.0,
            base_friction: self.base_friction,
        }
    }
}

impl Default for ExternalModel {
    fn default() -> Self {
        ExternalModel {
            drag: 0.0,
            tilt: Vec2::zeros(),
            thrusters: Vec::new(),
            thrust_scale: 1.0,
            base_friction: (0.0, 0.0),
        }
    }
}

/// A run's signals for the audit: free joints, camera pose and the lines
/// that are free-floating.
#[derive(Debug, Clone)]
pub struct BasePath {
    /// Run name.
    pub name: String,
    /// Time stamps (s); only the drift depends on them.
    pub t: Vec<f64>,
    /// Free-joint angles (rad); NaN where unknown.
    pub q: Vec<Vec<f64>>,
    /// Camera pose: base origin x, y (Table frame, m) and unwrapped θ (rad); NaN in a dropout.
    pub pose: [Vec<f64>; 3],
    /// Thrust (N) of the configured thrusters, per line.
    pub thrust: Vec<f64>,
    /// Lines with no commanded input other than the configured thrusters.
    pub free: Vec<bool>,
}

/// The audited span of a run, and where its joints move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Span {
    /// First line.
    pub start: usize,
    /// One past the last line.
    pub end: usize,
    /// First line of the arm's motion.
    pub motion_start: usize,
    /// One past the last line of the arm's motion.
    pub motion_end: usize,
}

/// Why a run has nothing to audit.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum AuditStatus {
    /// Audited.
    Audited,
    /// Nothing to audit, with the reason.
    NothingToAudit {
        /// In words.
        reason: String,
    },
}

/// The momentum audit of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunAudit {
    /// Run.
    pub run: String,
    /// Audited or not, and why.
    #[serde(flatten)]
    pub status: AuditStatus,
    /// The span (lines).
    pub span: Option<Span>,
    /// Base rotation the arm's motion causes under the model (rad), quiet
    /// before to quiet after.
    pub predicted_rotation: f64,
    /// The same, as recorded: ratio × predicted.
    pub recorded_rotation: f64,
    /// Recorded over predicted rotation.
    pub ratio: f64,
    /// Its one-sigma uncertainty (residual scatter, correlated residuals counted once).
    pub ratio_sigma: f64,
    /// Base translation the arm's motion causes under the model (m).
    pub predicted_translation: f64,
    /// Recorded over predicted translation.
    pub translation_ratio: f64,
    /// Its one-sigma uncertainty.
    pub translation_sigma: f64,
    /// Base rate before the motion (rad/s, line fit of the quiet lines).
    pub rate_before: f64,
    /// Base rate after the motion (rad/s).
    pub rate_after: f64,
    /// The rate after the motion that conservation predicts from the rate before (rad/s).
    pub rate_after_predicted: f64,
    /// Camera attitude noise (rad), from the scatter of consecutive readings.
    pub noise_theta: f64,
    /// Camera position noise (m).
    pub noise_position: f64,
    /// RMS residual of the attitude on the quiet lines (rad).
    pub quiet_rms: f64,
    /// RMS residual of the attitude along the motion, with the fitted ratio (rad).
    pub motion_rms: f64,
    /// Whether the quiet lines' residual exceeds the camera noise (by more
    /// than [`QUIET_EXCESS`]): the drift is not what conservation predicts
    /// (an external torque or force acts before or after the motion).
    pub drift_mismatch: bool,
    /// |ratio − 1| / σ.
    pub z: f64,
    /// Whether the rotation mismatch exceeds the noise (z > 3).
    pub rotation_mismatch: bool,
    /// Whether the translation mismatch exceeds the noise.
    pub translation_mismatch: bool,
    /// Per line of the span: time, predicted and recorded rotation from the
    /// start (rad), both with the fitted drift and offset removed.
    #[serde(skip)]
    pub series: Vec<(f64, f64, f64)>,
}

impl RunAudit {
    fn nothing(run: &str, reason: String, span: Option<Span>) -> RunAudit {
        RunAudit {
            run: run.to_string(),
            status: AuditStatus::NothingToAudit { reason },
            span,
            predicted_rotation: 0.0,
            recorded_rotation: f64::NAN,
            ratio: f64::NAN,
            ratio_sigma: f64::NAN,
            predicted_translation: 0.0,
            translation_ratio: f64::NAN,
            translation_sigma: f64::NAN,
            rate_before: f64::NAN,
            rate_after: f64::NAN,
            rate_after_predicted: f64::NAN,
            noise_theta: f64::NAN,
            noise_position: f64::NAN,
            quiet_rms: f64::NAN,
            motion_rms: f64::NAN,
            drift_mismatch: false,
            z: f64::NAN,
            rotation_mismatch: false,
            translation_mismatch: false,
            series: Vec::new(),
        }
    }

    /// Whether the run was audited.
    pub fn audited(&self) -> bool {
        self.status == AuditStatus::Audited
    }
}

/// The base's response along a path: rotation and CM position per line.
#[derive(Debug, Clone)]
pub(crate) struct Response {
    pub(crate) theta: Vec<f64>,
    pub(crate) cm: Vec<Vec2>,
    pub(crate) v: Vec<Vec2>,
}

/// The smallest non-zero step of a series (an encoder's resolution).
fn resolution(v: &[f64]) -> f64 {
    let mut s = f64::INFINITY;
    for w in v.windows(2) {
        let d = (w[1] - w[0]).abs();
        if d.is_finite() && d > 1e-9 && d < s {
            s = d;
        }
    }
    if s.is_finite() { s } else { 1e-3 }
}

/// The free-floating span with the most arm motion, and the lines of the
/// motion within it. Lines whose joints are unknown (NaN) just before the
/// first known reading are joined to the span with the joints held at that
/// reading: an arm that is not powered yet does not move.
pub fn find_span(p: &BasePath) -> Option<Span> {
    let n = p.t.len();
    let joints_known = |i: usize| p.q.iter().all(|q| q[i].is_finite());
    // Candidate spans: maximal runs of free lines.
    let mut best: Option<(f64, Span)> = None;
    let mut i = 0;
    while i < n {
        if !p.free[i] {
            i += 1;
            continue;
        }
        let a = i;
        while i < n && p.free[i] {
            i += 1;
        }
        let b = i;
        let Some(first) = (a..b).find(|&k| joints_known(k)) else {
            continue;
        };
        let last = (a..b).rev().find(|&k| joints_known(k)).unwrap_or(first);
        // Motion: where any joint departs from its first or last value by
        // more than three encoder steps.
        let mut m0 = None;
        let mut m1 = None;
        for (j, q) in p.q.iter().enumerate() {
            let lsb = resolution(&q[first..=last]);
            let tol = 3.0 * lsb;
            let _ = j;
            if let Some(k) = (first..=last).find(|&k| q[k].is_finite() && (q[k] - q[first]).abs() > tol) {
                m0 = Some(m0.map_or(k, |m: usize| m.min(k)));
            }
            if let Some(k) = (first..=last)
                .rev()
                .find(|&k| q[k].is_finite() && (q[k] - q[last]).abs() > tol)
            {
                m1 = Some(m1.map_or(k + 1, |m: usize| m.max(k + 1)));
            }
        }
        let (Some(m0), Some(m1)) = (m0, m1) else {
            if best.is_none() {
                best = Some((
                    0.0,
                    Span {
                        start: a,
                        end: b,
                        motion_start: first,
                        motion_end: first,
                    },
                ));
            }
            continue;
        };
        let travel: f64 =
            p.q.iter()
                .map(|q| {
                    (first + 1..=last)
                        .filter(|&k| q[k].is_finite() && q[k - 1].is_finite())
                        .map(|k| (q[k] - q[k - 1]).abs())
                        .sum::<f64>()
                })
                .sum();
        let s = Span {
            start: a,
            end: b,
            motion_start: m0.saturating_sub(1).max(a),
            motion_end: m1.min(b),
        };
        if best.as_ref().is_none_or(|(t, _)| travel > *t) {
            best = Some((travel, s));
        }
    }
    best.map(|(_, s)| s)
}

/// Joint angles with unknown lines before the first known one held at it.
pub(crate) fn held_joints(p: &BasePath, span: &Span) -> Vec<Vec<f64>> {
    p.q.iter()
        .map(|q| {
            let mut v = q[span.start..span.end].to_vec();
            if let Some(f) = v.iter().position(|x| x.is_finite()) {
                let first = v[f];
                for x in v.iter_mut().take(f) {
                    *x = first;
                }
                // Interior gaps: hold the previous value.
                for k in 1..v.len() {
                    if !v[k].is_finite() {
                        v[k] = v[k - 1];
                    }
                }
            }
            v
        })
        .collect()
}

/// Propagate the base along the span's joint path from the initial state
/// (θ, L, r_cm, v_cm), with the external model's forces. `path` false
/// leaves the joints' velocities out. The system is linear in the initial
/// state, the joint velocities and the forcing (tilt, thrust), so
/// responses to each add up; [`ExternalModel::homogeneous`] has no forcing.
#[allow(clippy::too_many_arguments)]
pub(crate) fn propagate(
    model: &Model,
    ext: &ExternalModel,
    t: &[f64],
    q: &[Vec<f64>],
    thrust: &[f64],
    theta_ref: &[f64],
    init: (f64, f64, Vec2, Vec2),
    path: bool,
) -> Response {
    let n = q.len();
    let len = t.len();
    let mut ws = Workspace::new();
    let m_total = model.total_mass();
    let (mut th, mut l, mut r, mut v) = init;
    let mut out = Response {
        theta: Vec::with_capacity(len),
        cm: Vec::with_capacity(len),
        v: Vec::with_capacity(len),
    };
    out.theta.push(th);
    out.cm.push(r);
    out.v.push(v);
    let mut qm = [0.0; MAX_JOINTS];
    let mut rates = [0.0; MAX_BODIES];
    let n_thr = ext.thrusters.len().max(1) as f64;
    for i in 1..len {
        let dt = t[i] - t[i - 1];
        for k in 0..n {
            qm[k] = 0.5 * (q[k][i] + q[k][i - 1]);
        }
        ws.set_configuration(model, &qm[..n]);
        let a_th = ws.h_rot(0, 0);
        // Path term: −Σ H_θk dq_k, exact in the increments.
        let mut dpath = 0.0;
        for k in 0..n {
            let dq = q[k][i] - q[k][i - 1];
            if path {
                dpath -= ws.h_rot(0, k + 1) * dq;
            }
            rates[k + 1] = if path && dt > 0.0 { dq / dt } else { 0.0 };
        }
        // External forces on the base, from the state at the start of the
        // step; link-0 vectors turn into the Table frame with the recorded
        // attitude, so that the response stays linear in the initial state.
        let mut f_ext = m_total * ext.tilt;
        let mut n_ext = 0.0;
        let thr_rot = theta_ref[i - 1];
        if thrust[i - 1] != 0.0 && !ext.thrusters.is_empty() && ext.thrust_scale != 0.0 {
            let mut g = model.zero_force();
            ws.add_thrusters(model, &ext.thrusters, ext.thrust_scale * thrust[i - 1] / n_thr, &mut g);
            f_ext += rotate(thr_rot, Vec2::new(g.v[0], g.v[1]));
            n_ext += g.v[2];
        }
        if ext.drag != 0.0 && dt > 0.0 {
            rates[0] = (l + dpath / dt) / a_th;
            ws.set_rates(model, &rates[..=n]);
            let mut g = model.zero_force();
            for pk in model.pucks() {
                let vp = v + rotate(thr_rot, ws.velocity(model, pk));
                ws.add_point_force(model, pk, rotate(-thr_rot, -ext.drag * vp), &mut g);
            }
            f_ext += rotate(thr_rot, Vec2::new(g.v[0], g.v[1]));
            n_ext += g.v[2];
        }
        if ext.base_friction != (0.0, 0.0) && dt > 0.0 {
            // The CM's own velocity and the base's rate at the start of the
            // step: linear in the state, as the propagation must be.
            f_ext -= ext.base_friction.0 * v;
            n_ext -= ext.base_friction.1 * (l + dpath / dt) / a_th;
        }
        let dth = (l * dt + dpath) / a_th;
        th += dth;
        l += n_ext * dt;
        let v_new = v + f_ext / m_total * dt;
        r += 0.5 * (v + v_new) * dt;
        v = v_new;
        out.theta.push(th);
        out.cm.push(r);
        out.v.push(v);
    }
    out
}

/// The base origin relative to the system CM, link 0 components, at each
/// line of the span.
pub(crate) fn origin_offsets(model: &Model, q: &[Vec<f64>]) -> Vec<Vec2> {
    let n = q.len();
    let len = q.first().map(|v| v.len()).unwrap_or(0);
    let mut ws = Workspace::new();
    let mut qq = [0.0; MAX_JOINTS];
    let origin = model.base_origin();
    (0..len)
        .map(|i| {
            for k in 0..n {
                qq[k] = q[k][i];
            }
            ws.set_configuration(model, &qq[..n]);
            ws.position(model, &origin)
        })
        .collect()
}

/// The fitted audit of a run, with its parts for reuse (the diagnosis
/// refits external effects through [`residuals`]).
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The audit.
    pub audit: RunAudit,
    /// The least-squares fit of the quiet lines.
    pub fit: LinFit,
    /// Rows of the fit that are attitudes (the first ones); the others are positions.
    pub n_theta: usize,
}

/// Which lines of the span enter the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lines {
    /// Before and after the motion (immune to a lag between camera and encoders).
    Quiet,
    /// Every line of the span.
    All,
}

/// Quiet-line residual over camera noise above which the drift is said not
/// to be what conservation predicts.
pub const QUIET_EXCESS: f64 = 1.5;

/// Relative precision of the line-by-line propagation: on noise-free runs
/// of both simulators the quiet residual is 2.5e-6 of the predicted
/// rotation and the ratio within 8e-5 of 1.
pub const PROPAGATION_PRECISION: f64 = 2e-5;

/// Least predicted rotation (rad) worth auditing: below this, a run's
/// motion is "too small to measure" whatever the camera's noise.
pub const MIN_ROTATION: f64 = 2e-3;

/// The audit's least-squares problem of one run, or why it has none.
struct Design {
    span: Span,
    q: Vec<Vec<f64>>,
    t: Vec<f64>,
    pose: [Vec<f64>; 3],
    forced: Response,
    resp_l: Response,
    resp_vx: Response,
    resp_vy: Response,
    m0: usize,
    m1: usize,
    len: usize,
    noise_theta: f64,
    noise_position: f64,
    predicted_rotation: f64,
    predicted_translation: f64,
    xs: Vec<Vec<f64>>,
    ys: Vec<f64>,
    brk: Vec<bool>,
    n_theta: usize,
}

/// Build the audit's problem. Unknowns θ0, L0, r0x, r0y, v0x, v0y, ρ, κ;
/// the quiet lines leave `margin` lines out on either side of the motion.
fn design(
    model: &Model,
    ext: &ExternalModel,
    p: &BasePath,
    lines: Lines,
    margin: usize,
) -> Result<Design, Box<Fitted>> {
    let Some(span) = find_span(p) else {
        return Err(Box::new(Fitted {
            audit: RunAudit::nothing(&p.name, "no free-floating line with known joint angles".into(), None),
            fit: empty_fit(),
            n_theta: 0,
        }));
    };
    let q = held_joints(p, &span);
    let t: Vec<f64> = p.t[span.start..span.end].to_vec();
    let len = t.len();
    if q.iter().any(|v| v.iter().any(|x| !x.is_finite())) || len < 10 {
        return Err(Box::new(Fitted {
            audit: RunAudit::nothing(&p.name, format!("only {len} usable lines"), Some(span)),
            fit: empty_fit(),
            n_theta: 0,
        }));
    }
    let pose: [Vec<f64>; 3] = [0, 1, 2].map(|c| p.pose[c][span.start..span.end].to_vec());
    let thrust = p.thrust[span.start..span.end].to_vec();
    let theta_ref = crate::integrate::fill_gaps(&pose[2]).0;
    if theta_ref.iter().any(|x| !x.is_finite()) {
        return Err(Box::new(Fitted {
            audit: RunAudit::nothing(&p.name, "the camera saw no attitude in the span".into(), Some(span)),
            fit: empty_fit(),
            n_theta: 0,
        }));
    }
    let zero = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
    // The path and known forces from rest, and the responses to a unit
    // initial angular momentum and CM velocity.
    let forced = propagate(model, ext, &t, &q, &thrust, &theta_ref, zero, true);
    let resp_l = propagate(
        model,
        ext,
        &t,
        &q,
        &thrust,
        &theta_ref,
        (0.0, 1.0, Vec2::zeros(), Vec2::zeros()),
        false,
    );
    let resp_vx = propagate(
        model,
        ext,
        &t,
        &q,
        &thrust,
        &theta_ref,
        (0.0, 0.0, Vec2::zeros(), Vec2::new(1.0, 0.0)),
        false,
    );
    let resp_vy = propagate(
        model,
        ext,
        &t,
        &q,
        &thrust,
        &theta_ref,
        (0.0, 0.0, Vec2::zeros(), Vec2::new(0.0, 1.0)),
        false,
    );
    let offs = origin_offsets(model, &q);
    let m0 = span.motion_start - span.start;
    let m1 = span.motion_end - span.start;
    let predicted_rotation = forced.theta[m1.min(len - 1)] - forced.theta[m0.min(len - 1)];
    let moved = |i: usize| {
        R(
            if pose[2][i].is_finite() {
                pose[2][i]
            } else {
                forced.theta[i]
            },
            offs[i],
        )
    };
    let predicted_translation = (moved(m1.min(len - 1)) - moved(m0.min(len - 1))).norm();
    if predicted_rotation.abs() < MIN_ROTATION || m1 <= m0 {
        return Err(Box::new(Fitted {
            audit: RunAudit::nothing(
                &p.name,
                format!(
                    "the arm's motion is too small to measure: it turns the base by {:.2} mrad under the model (at least {:.1} mrad is audited)",
                    1e3 * predicted_rotation.abs(),
                    1e3 * MIN_ROTATION
                ),
                Some(span),
            ),
            fit: empty_fit(),
            n_theta: 0,
        }));
    }
    // The camera's noise from the scatter of consecutive readings on the
    // quiet lines (the base moves slowly there; in motion it does not).
    let quiet_only = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .enumerate()
            .map(|(i, x)| if i < m0 || i >= m1 { *x } else { f64::NAN })
            .collect()
    };
    let noise_theta = difference_noise(&quiet_only(&pose[2])).max(1e-7);
    let noise_position =
        (0.5 * (difference_noise(&quiet_only(&pose[0])) + difference_noise(&quiet_only(&pose[1])))).max(1e-7);
    let use_line = |i: usize| match lines {
        Lines::Quiet => i + margin < m0 || i >= m1 + margin,
        Lines::All => true,
    };
    // Unknowns: θ0, L0, r0x, r0y, v0x, v0y, ρ, κ.
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    let mut brk = Vec::new();
    let (wt, wp) = (1.0 / noise_theta, 1.0 / noise_position);
    let mut last = usize::MAX;
    for i in 0..len {
        if !use_line(i) || !pose[2][i].is_finite() {
            continue;
        }
        xs.push(vec![
            wt,
            wt * resp_l.theta[i],
            0.0,
            0.0,
            wt * resp_vx.theta[i],
            wt * resp_vy.theta[i],
            wt * forced.theta[i],
            0.0,
        ]);
        ys.push(wt * pose[2][i]);
        brk.push(last == usize::MAX || i != last + 1);
        last = i;
    }
    let n_theta = ys.len();
    for c in 0..2 {
        let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
        let mut last = usize::MAX;
        for i in 0..len {
            if !use_line(i) || !pose[c][i].is_finite() || !pose[2][i].is_finite() {
                continue;
            }
            let arm = comp(R(pose[2][i], offs[i]));
            let mut x = vec![0.0; 8];
            x[2 + c] = wp;
            x[1] = wp * comp(resp_l.cm[i]);
            x[4] = wp * comp(resp_vx.cm[i]);
            x[5] = wp * comp(resp_vy.cm[i]);
            x[7] = wp * arm;
            xs.push(x);
            ys.push(wp * (pose[c][i] - comp(forced.cm[i])));
            brk.push(last == usize::MAX || i != last + 1);
            last = i;
        }
    }
    let before = (0..m0.saturating_sub(margin))
        .filter(|&i| pose[2][i].is_finite())
        .count();
    let after = ((m1 + margin).min(len)..len)
        .filter(|&i| pose[2][i].is_finite())
        .count();
    if lines == Lines::Quiet && (before < 3 || after < 3) {
        // No quiet line on one side: the whole span is fitted instead.
        return design(model, ext, p, Lines::All, 0);
    }
    Ok(Design {
        span,
        q,
        t,
        pose,
        forced,
        resp_l,
        resp_vx,
        resp_vy,
        m0,
        m1,
        len,
        noise_theta,
        noise_position,
        predicted_rotation,
        predicted_translation,
        xs,
        ys,
        brk,
        n_theta,
    })
}

/// Audit one run with the model and the external forces `ext`.
pub fn audit_run(model: &Model, ext: &ExternalModel, p: &BasePath, lines: Lines) -> Option<Fitted> {
    let d = match design(model, ext, p, lines, 0) {
        Ok(d) => d,
        Err(f) => return Some(*f),
    };
    let Design {
        span,
        q,
        t,
        pose,
        forced,
        resp_l,
        resp_vx,
        resp_vy,
        m0,
        m1,
        len,
        noise_theta,
        noise_position,
        predicted_rotation,
        predicted_translation,
        xs,
        ys,
        brk,
        n_theta,
    } = d;
    let Some(fit) = lstsq(&xs, &ys, &brk) else {
        return Some(Fitted {
            audit: RunAudit::nothing(
                &p.name,
                "the camera saw too few lines to fit the drift".into(),
                Some(span),
            ),
            fit: empty_fit(),
            n_theta: 0,
        });
    };
    let b = &fit.beta;
    // The propagation's own precision is the least uncertainty a ratio has.
    let (ratio, ratio_sigma) = (b[6], fit.sigma(6).max(5.0 * PROPAGATION_PRECISION));
    let (kappa, kappa_sigma) = (b[7], fit.sigma(7));
    let quiet_rms = {
        let r: Vec<f64> = fit.residual[..n_theta].iter().map(|e| e * noise_theta).collect();
        (r.iter().map(|e| e * e).sum::<f64>() / r.len().max(1) as f64).sqrt()
    };
    // Along the motion, with the fitted unknowns.
    let model_theta = |i: usize| b[0] + b[1] * resp_l.theta[i] + b[4] * resp_vx.theta[i] + b[5] * resp_vy.theta[i];
    let motion: Vec<f64> = (m0..m1)
        .filter(|&i| pose[2][i].is_finite())
        .map(|i| pose[2][i] - model_theta(i) - ratio * forced.theta[i])
        .collect();
    let motion_rms = (motion.iter().map(|e| e * e).sum::<f64>() / motion.len().max(1) as f64).sqrt();
    let series = (0..len)
        .map(|i| {
            (
                t[i] - t[0],
                forced.theta[i] - forced.theta[0],
                pose[2][i] - model_theta(i) - forced.theta[0] * ratio,
            )
        })
        .collect();
    // Rates before and after, each from its own line fit.
    let rate = |r: std::ops::Range<usize>| -> f64 {
        let pts: Vec<(f64, f64)> = r
            .filter(|&i| pose[2][i].is_finite())
            .map(|i| (t[i], pose[2][i]))
            .collect();
        if pts.len() < 3 {
            return f64::NAN;
        }
        let n = pts.len() as f64;
        let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
        let mv = pts.iter().map(|p| p.1).sum::<f64>() / n;
        let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
        if stt <= 0.0 {
            return f64::NAN;
        }
        pts.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum::<f64>() / stt
    };
    let rate_before = rate(0..m0);
    let rate_after = rate(m1..len);
    let h = |i: usize| {
        let mut ws = Workspace::new();
        let qq: Vec<f64> = q.iter().map(|v| v[i]).collect();
        ws.set_configuration(model, &qq);
        ws.h_rot(0, 0)
    };
    let rate_after_predicted = rate_before * h(0) / h(len - 1);
    let z = (ratio - 1.0).abs() / ratio_sigma.max(1e-300);
    let zk = (kappa - 1.0).abs() / kappa_sigma.max(1e-300);
    let audit = RunAudit {
        run: p.name.clone(),
        status: AuditStatus::Audited,
        span: Some(span),
        predicted_rotation,
        recorded_rotation: ratio * predicted_rotation,
        ratio,
        ratio_sigma,
        predicted_translation,
        translation_ratio: kappa,
        translation_sigma: kappa_sigma,
        rate_before,
        rate_after,
        rate_after_predicted,
        noise_theta,
        noise_position,
        quiet_rms,
        motion_rms,
        drift_mismatch: quiet_rms > QUIET_EXCESS * noise_theta.max(PROPAGATION_PRECISION * predicted_rotation.abs()),
        z,
        rotation_mismatch: z > 3.0,
        translation_mismatch: zk > 3.0 && predicted_translation > 3.0 * noise_position,
        series,
    };
    Some(Fitted { audit, fit, n_theta })
}

/// How far a run's quiet lines are from the model with the ratios held at
/// the model's (ρ = κ = 1): the likelihood of the audit-only diagnosis.
#[derive(Debug, Clone)]
pub struct Misfit {
    /// Residuals over the camera noise, attitude rows first.
    pub residual: Vec<f64>,
    /// Attitude rows.
    pub n_theta: usize,
    /// Camera attitude noise (rad) of the run.
    pub noise_theta: f64,
    /// Camera position noise (m).
    pub noise_position: f64,
}

impl Misfit {
    /// Sum of squares.
    pub fn chi2(&self) -> f64 {
        self.residual.iter().map(|e| e * e).sum()
    }
    /// RMS attitude residual (rad).
    pub fn rms_theta(&self) -> f64 {
        let r = &self.residual[..self.n_theta];
        self.noise_theta * (r.iter().map(|e| e * e).sum::<f64>() / r.len().max(1) as f64).sqrt()
    }
    /// RMS position residual (m).
    pub fn rms_position(&self) -> f64 {
        let r = &self.residual[self.n_theta..];
        self.noise_position * (r.iter().map(|e| e * e).sum::<f64>() / r.len().max(1) as f64).sqrt()
    }
}

/// The quiet-line misfit of a run with the model's ratios (ρ = κ = 1): the
/// run's initial attitude, angular momentum, CM position and velocity are
/// fitted; what the model says about the arm's effect on the base is not.
/// `noise` fixes the weights (attitude, position) so that misfits of
/// different models of the same run compare; `None` uses the run's own.
/// `None` when the run has nothing to audit.
pub fn misfit(
    model: &Model,
    ext: &ExternalModel,
    p: &BasePath,
    margin: usize,
    noise: Option<(f64, f64)>,
) -> Option<Misfit> {
    let d = design(model, ext, p, Lines::Quiet, margin).ok()?;
    let (nt, np) = noise.unwrap_or((d.noise_theta, d.noise_position));
    let (ft, fp) = (d.noise_theta / nt, d.noise_position / np);
    let mut xs = Vec::with_capacity(d.xs.len());
    let mut ys = Vec::with_capacity(d.ys.len());
    for (k, (x, y)) in d.xs.iter().zip(&d.ys).enumerate() {
        let f = if k < d.n_theta { ft } else { fp };
        xs.push(x[..6].iter().map(|v| v * f).collect::<Vec<f64>>());
        ys.push((y - x[6] - x[7]) * f);
    }
    let fit = lstsq(&xs, &ys, &d.brk)?;
    Some(Misfit {
        residual: fit.residual,
        n_theta: d.n_theta,
        noise_theta: nt,
        noise_position: np,
    })
}

#[allow(non_snake_case)]
pub(crate) fn R(theta: f64, v: Vec2) -> Vec2 {
    rotate(theta, v)
}

fn empty_fit() -> LinFit {
    LinFit {
        beta: vec![],
        cov: nalgebra::DMatrix::zeros(0, 0),
        residual: vec![],
        rms: f64::NAN,
        inflation: 1.0,
    }
}

/// A folder's audit: every run, and the ratio pooled over the audited runs.
#[derive(Debug, Clone, Serialize)]
pub struct FolderAudit {
    /// Per run.
    pub runs: Vec<RunAudit>,
    /// Weighted mean ratio of the audited runs.
    pub ratio: f64,
    /// Its uncertainty: the larger of the weighted-mean error and the
    /// scatter between runs (a jackknife over runs).
    pub ratio_sigma: f64,
    /// The same for the translation.
    pub translation_ratio: f64,
    /// Its uncertainty.
    pub translation_sigma: f64,
    /// Runs audited.
    pub audited: usize,
}

/// Pool the runs' ratios: the inverse-variance mean, with an uncertainty
/// that is at least the jackknife over runs (runs are the independent
/// draws; a model-form error common to the lines of a run is not noise).
pub fn pool(v: &[(f64, f64)]) -> (f64, f64) {
    let v: Vec<(f64, f64)> = v
        .iter()
        .copied()
        .filter(|(r, s)| r.is_finite() && s.is_finite() && *s > 0.0)
        .collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = |w: &[(f64, f64)]| {
        let sw: f64 = w.iter().map(|(_, s)| 1.0 / (s * s)).sum();
        (w.iter().map(|(r, s)| r / (s * s)).sum::<f64>() / sw, (1.0 / sw).sqrt())
    };
    let (m, s) = mean(&v);
    if v.len() < 3 {
        return (m, s);
    }
    let n = v.len() as f64;
    let loo: Vec<f64> = (0..v.len())
        .map(|k| {
            let w: Vec<(f64, f64)> = v.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, x)| *x).collect();
            mean(&w).0
        })
        .collect();
    let lm = loo.iter().sum::<f64>() / n;
    let jack = ((n - 1.0) / n * loo.iter().map(|x| (x - lm).powi(2)).sum::<f64>()).sqrt();
    (m, s.max(jack))
}

/// Audit every run of a folder.
pub fn audit_folder(
    model_of: &(dyn Fn(usize) -> Model + Sync),
    ext: &ExternalModel,
    paths: &[BasePath],
) -> FolderAudit {
    use rayon::prelude::*;
    let runs: Vec<RunAudit> = paths
        .par_iter()
        .enumerate()
        .map(|(k, p)| {
            audit_run(&model_of(k), ext, p, Lines::Quiet)
                .map(|f| f.audit)
                .unwrap_or_else(|| RunAudit::nothing(&p.name, "could not be audited".into(), None))
        })
        .collect();
    let audited: Vec<&RunAudit> = runs.iter().filter(|r| r.audited()).collect();
    let (ratio, ratio_sigma) = pool(&audited.iter().map(|r| (r.ratio, r.ratio_sigma)).collect::<Vec<_>>());
    let (translation_ratio, translation_sigma) = pool(
        &audited
            .iter()
            .map(|r| (r.translation_ratio, r.translation_sigma))
            .collect::<Vec<_>>(),
    );
    FolderAudit {
        audited: audited.len(),
        runs,
        ratio,
        ratio_sigma,
        translation_ratio,
        translation_sigma,
    }
}

impl BasePath {
    /// The audit's signals of a recording: its free joints, the camera
    /// pose, and its thrust. With `thrusters` configured the thrust is a
    /// known input the propagation includes; without, a line that records
    /// thrust is not free-floating.
    pub fn from_recording(model: &Model, rec: &crate::recording::Recording, thrusters: bool) -> BasePath {
        let free_joints = model.free_joints();
        let thrust: Vec<f64> = rec
            .thrust
            .iter()
            .map(|f| if f.is_finite() { *f } else { 0.0 })
            .collect();
        BasePath {
            name: rec.name.clone(),
            t: rec.t.clone(),
            q: free_joints.iter().map(|&j| rec.q[j - 1].clone()).collect(),
            pose: [
                rec.base_x.clone(),
                rec.base_y.clone(),
                crate::math::unwrap_angles(&rec.theta),
            ],
            // A commanded base wrench (SPOT's thrusters) is an input the
            // propagation does not know: those lines are not free-floating.
            free: thrust
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    (thrusters || *f == 0.0)
                        && rec.wrench.as_ref().is_none_or(|w| {
                            [&w.fx, &w.fy, &w.tz]
                                .iter()
                                .all(|c| c.get(i).is_none_or(|x| *x == 0.0 || !x.is_finite()))
                        })
                })
                .collect(),
            thrust: if thrusters { thrust } else { vec![0.0; rec.len()] },
        }
    }
}

/// The system CM's velocity (Table frame) at every line of a run, as the
/// model with the external forces `ext` implies it: the base propagated
/// along the recorded joints, with the run's initial attitude, angular
/// momentum, CM position and velocity fitted to every camera reading.
/// This is the state the drag's regressors need: with drag the CM's
/// velocity changes during the swing, so no single drift velocity per run
/// is right. `None` when the camera saw too little.
pub fn cm_velocity(model: &Model, ext: &ExternalModel, p: &BasePath) -> Option<Vec<Vec2>> {
    let len = p.t.len();
    let span = Span {
        start: 0,
        end: len,
        motion_start: 0,
        motion_end: len,
    };
    let q = held_joints(p, &span);
    if q.iter().any(|v| v.iter().any(|x| !x.is_finite())) {
        return None;
    }
    let theta_ref = crate::integrate::fill_gaps(&p.pose[2]).0;
    if theta_ref.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let t = &p.t;
    let zero = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
    let forced = propagate(model, ext, t, &q, &p.thrust, &theta_ref, zero, true);
    let hom = ext.homogeneous();
    let unit = |l: f64, v: Vec2| {
        propagate(
            model,
            &hom,
            t,
            &q,
            &p.thrust,
            &theta_ref,
            (0.0, l, Vec2::zeros(), v),
            false,
        )
    };
    let (rl, rx, ry) = (
        unit(1.0, Vec2::zeros()),
        unit(0.0, Vec2::new(1.0, 0.0)),
        unit(0.0, Vec2::new(0.0, 1.0)),
    );
    let offs = origin_offsets(model, &q);
    // Unknowns θ0, L0, r0x, r0y, v0x, v0y; the ratios are the model's (1).
    let nt = difference_noise(&p.pose[2]).max(1e-7);
    let np = (0.5 * (difference_noise(&p.pose[0]) + difference_noise(&p.pose[1]))).max(1e-7);
    let (mut xs, mut ys, mut brk) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..len {
        if !p.pose[2][i].is_finite() {
            continue;
        }
        xs.push(vec![
            1.0 / nt,
            rl.theta[i] / nt,
            0.0,
            0.0,
            rx.theta[i] / nt,
            ry.theta[i] / nt,
        ]);
        ys.push((p.pose[2][i] - forced.theta[i]) / nt);
        brk.push(xs.len() == 1);
        for c in 0..2 {
            if !p.pose[c][i].is_finite() {
                continue;
            }
            let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
            let mut x = vec![0.0; 6];
            x[1] = comp(rl.cm[i]) / np;
            x[2 + c] = 1.0 / np;
            x[4] = comp(rx.cm[i]) / np;
            x[5] = comp(ry.cm[i]) / np;
            xs.push(x);
            ys.push((p.pose[c][i] - comp(forced.cm[i]) - comp(R(p.pose[2][i], offs[i]))) / np);
            brk.push(true);
        }
    }
    let fit = lstsq(&xs, &ys, &brk)?;
    let b = &fit.beta;
    Some(
        (0..len)
            .map(|i| forced.v[i] + b[1] * rl.v[i] + b[4] * rx.v[i] + b[5] * ry.v[i])
            .collect(),
    )
}

/// The folder's audit with effects in the model: the external ones (drag,
/// tilt, thrust scale) in the propagation, the parameter ones (inertias,
/// masses) in each run's model, and the sensor ones that move the joint
/// path (a zero offset, an encoder delay) undone in the readings. Joint
/// friction, torque constants and current readings do not enter: they are
/// internal, and the audit needs no torque.
pub fn audit_with_effects(
    runs: &[(crate::recording::Recording, Model)],
    params: &crate::params::Params,
    experiment: &crate::recording::Experiment,
    effects: &[crate::effects::Effect],
) -> FolderAudit {
    use crate::effects::Effect;
    let (p, ext) = effect_model(params, experiment, effects);
    let mut offsets: Vec<(usize, f64)> = Vec::new();
    let mut delay = 0usize;
    for e in effects {
        match *e {
            Effect::JointOffset { joint, angle } => offsets.push((joint, angle)),
            Effect::EncoderDelay { samples } => delay = samples as usize,
            _ => {}
        }
    }
    let models: Vec<Option<Model>> = runs
        .iter()
        .map(|(r, m)| {
            if p == *params {
                Some(m.clone())
            } else {
                crate::analysis::run_model(&p, experiment, r).ok().map(|x| x.0)
            }
        })
        .collect();
    let paths: Vec<BasePath> = runs
        .iter()
        .zip(&models)
        .map(|((r, m), m1)| {
            let m1 = m1.as_ref().unwrap_or(m);
            let mut bp = BasePath::from_recording(m1, r, !experiment.thrusters.is_empty());
            let free = m1.free_joints();
            for (k, &j) in free.iter().enumerate() {
                if delay > 0 {
                    let q = &mut bp.q[k];
                    let n = q.len();
                    for i in 0..n {
                        q[i] = if i + delay < n { q[i + delay] } else { f64::NAN };
                    }
                }
                for &(jj, a) in &offsets {
                    if jj == j {
                        for x in bp.q[k].iter_mut() {
                            *x += a;
                        }
                    }
                }
            }
            bp
        })
        .collect();
    let model_of = |k: usize| models[k].clone().unwrap_or_else(|| runs[k].1.clone());
    audit_folder(&model_of, &ext, &paths)
}

/// The vehicle and the external forces with the effects that change them
/// (the sensor effects aside).
pub fn effect_model(
    params: &crate::params::Params,
    experiment: &crate::recording::Experiment,
    effects: &[crate::effects::Effect],
) -> (crate::params::Params, ExternalModel) {
    use crate::effects::Effect;
    let mut p = params.clone();
    let mut ext = ExternalModel {
        thrusters: experiment.thrusters.clone(),
        ..Default::default()
    };
    for e in effects {
        match *e {
            Effect::PuckDrag { c } => ext.drag += c,
            Effect::TableTilt { gx, gy } => ext.tilt += Vec2::new(gx, gy),
            Effect::ThrustScale { k } => ext.thrust_scale = k,
            Effect::InertiaError { link, inertia } => p.file.links[link].inertia = inertia,
            Effect::MassError { link, mass } => p.file.links[link].mass = mass,
            Effect::JointPosition { joint, x, y } => p.file.links[joint - 1].next = [x, y],
            Effect::BaseFriction { c, c_rot } => {
                ext.base_friction.0 += c;
                ext.base_friction.1 += c_rot;
            }
            // A slope with no gradient is a tilt.
            Effect::TableSlope {
                gx,
                gy,
                gxx: 0.0,
                gxy: 0.0,
                gyx: 0.0,
                gyy: 0.0,
            } => ext.tilt += Vec2::new(gx, gy),
            // Not in this model: see `not_modelled`.
            Effect::TableSlope { .. }
            | Effect::ThrusterScale { .. }
            | Effect::ThrustAxisScale { .. }
            | Effect::ThrustValveDecay { .. }
            | Effect::TrackedPoint { .. } => {}
            // Sensor-side (handled by the audit's readings) or internal.
            Effect::JointViscous { .. }
            | Effect::JointCoulomb { .. }
            | Effect::TorqueConstant { .. }
            | Effect::CurrentClip { .. }
            | Effect::ImuOffset { .. }
            | Effect::GyroBias { .. }
            | Effect::EncoderDelay { .. }
            | Effect::JointOffset { .. } => {}
        }
    }
    (p, ext)
}

/// The effects that change the motion the momentum audit predicts but that
/// its model ([`effect_model`], [`ExternalModel`]) cannot represent: a
/// table slope with a gradient, the thrusters' own effects (the audit
/// scales the logged wrench as a whole), a tracked point off the base CM
/// (the audit reads the pose as the CM's). An audit "with the effects" is
/// without these; a caller says so.
pub fn not_modelled(effects: &[crate::effects::Effect]) -> Vec<crate::effects::Effect> {
    use crate::effects::Effect;
    effects
        .iter()
        .filter(|e| match e {
            Effect::TableSlope { gxx, gxy, gyx, gyy, .. } => [gxx, gxy, gyx, gyy].iter().any(|v| **v != 0.0),
            Effect::ThrusterScale { .. }
            | Effect::ThrustAxisScale { .. }
            | Effect::ThrustValveDecay { .. }
            | Effect::TrackedPoint { .. } => true,
            _ => false,
        })
        .copied()
        .collect()
}

/// Whether an effect changes the momentum audit (external forces, masses,
/// inertias, the joint path).
pub fn moves_audit(e: &crate::effects::Effect) -> bool {
    use crate::effects::Effect;
    matches!(
        e,
        Effect::PuckDrag { .. }
            | Effect::TableTilt { .. }
            | Effect::ThrustScale { .. }
            | Effect::InertiaError { .. }
            | Effect::MassError { .. }
            | Effect::JointOffset { .. }
            | Effect::EncoderDelay { .. }
            | Effect::JointPosition { .. }
            | Effect::BaseFriction { .. }
    ) || (matches!(e, Effect::TableSlope { .. }) && not_modelled(std::slice::from_ref(e)).is_empty())
}
