//! The audit of one run: the quiet-line fit of the recorded/predicted
//! rotation and translation ratios with the run's initial state.

use super::{BasePath, ExternalModel, R, Response, Responses, Span, SpanData, find_span, origin_offsets};
use crate::math::Vec2;
use crate::model::{Model, Workspace};
use crate::stats::linfit::{LinFit, difference_noise, lstsq};
use serde::Serialize;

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
    pub(super) fn nothing(run: &str, reason: String, span: Option<Span>) -> RunAudit {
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
pub(super) struct Design {
    pub(super) span: Span,
    pub(super) q: Vec<Vec<f64>>,
    pub(super) t: Vec<f64>,
    pub(super) pose: [Vec<f64>; 3],
    pub(super) forced: Response,
    pub(super) resp_l: Response,
    pub(super) resp_vx: Response,
    pub(super) resp_vy: Response,
    m0: usize,
    m1: usize,
    pub(super) len: usize,
    pub(super) noise_theta: f64,
    pub(super) noise_position: f64,
    pub(super) predicted_rotation: f64,
    pub(super) predicted_translation: f64,
    pub(super) xs: Vec<Vec<f64>>,
    pub(super) ys: Vec<f64>,
    pub(super) brk: Vec<bool>,
    pub(super) n_theta: usize,
}

/// A run the audit cannot use: why, and its span when it has one.
fn nothing(p: &BasePath, reason: String, span: Option<Span>) -> Box<Fitted> {
    Box::new(Fitted {
        audit: RunAudit::nothing(&p.name, reason, span),
        fit: empty_fit(),
        n_theta: 0,
    })
}

/// Build the audit's problem. Unknowns θ0, L0, r0x, r0y, v0x, v0y, ρ, κ;
/// the quiet lines leave `margin` lines out on either side of the motion.
pub(super) fn design(
    model: &Model,
    ext: &ExternalModel,
    p: &BasePath,
    lines: Lines,
    margin: usize,
) -> Result<Design, Box<Fitted>> {
    let Some(span) = find_span(p) else {
        return Err(nothing(p, "no free-floating line with known joint angles".into(), None));
    };
    let SpanData { q, t, pose, thrust } = SpanData::of(p, &span);
    let len = t.len();
    if !SpanData::joints_known_in(&q) || len < 10 {
        return Err(nothing(p, format!("only {len} usable lines"), Some(span)));
    }
    let theta_ref = crate::integrate::fill_gaps(&pose[2]).0;
    if theta_ref.iter().any(|x| !x.is_finite()) {
        return Err(nothing(p, "the camera saw no attitude in the span".into(), Some(span)));
    }
    // The path and known forces from rest, and the responses to a unit
    // initial angular momentum and CM velocity.
    let Responses {
        forced,
        l: resp_l,
        vx: resp_vx,
        vy: resp_vy,
    } = Responses::of(model, ext, &t, &q, &thrust, &theta_ref);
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
        return Err(nothing(
            p,
            format!(
                "the arm's motion is too small to measure: it turns the base by {:.2} mrad under the model (at least {:.1} mrad is audited)",
                1e3 * predicted_rotation.abs(),
                1e3 * MIN_ROTATION
            ),
            Some(span),
        ));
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
    let rows = Rows::build(
        &pose,
        &offs,
        [&forced, &resp_l, &resp_vx, &resp_vy],
        (1.0 / noise_theta, 1.0 / noise_position),
        &use_line,
    );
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
        xs: rows.xs,
        ys: rows.ys,
        brk: rows.brk,
        n_theta: rows.n_theta,
    })
}

/// The audit's weighted rows: the attitude's, then the position's x and y,
/// on the lines `use_line` keeps where the camera saw the pose.
struct Rows {
    xs: Vec<Vec<f64>>,
    ys: Vec<f64>,
    /// A row starts a new stretch of consecutive lines.
    brk: Vec<bool>,
    /// Rows of the attitude.
    n_theta: usize,
}

impl Rows {
    /// Unknowns θ0, L0, r0x, r0y, v0x, v0y, ρ, κ; `resp` the forced and the
    /// unit responses (L, v_x, v_y), `w` the attitude's and the position's
    /// weights.
    fn build(
        pose: &[Vec<f64>; 3],
        offs: &[Vec2],
        resp: [&Response; 4],
        w: (f64, f64),
        use_line: &dyn Fn(usize) -> bool,
    ) -> Rows {
        let [forced, resp_l, resp_vx, resp_vy] = resp;
        let (wt, wp) = w;
        let len = pose[2].len();
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        let mut brk = Vec::new();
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
        Rows { xs, ys, brk, n_theta }
    }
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

fn empty_fit() -> LinFit {
    LinFit {
        beta: vec![],
        cov: nalgebra::DMatrix::zeros(0, 0),
        residual: vec![],
        rms: f64::NAN,
        inflation: 1.0,
    }
}
