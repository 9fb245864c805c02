//! The two-state audit of one run: the least-squares problem of its quiet
//! lines.
//!
//! While no thruster fires, the base follows the recorded joint path
//! ([`crate::momentum`]): its attitude turns by the path integral and the
//! tracked point moves with the arm's CM. Real runs break this in two ways
//! that no vehicle parameter explains, and the audit allows for both:
//!
//! - **the state jumps across the arm's power-on.** The base is at rest
//!   before (it usually sits on the table), and after the motion it often
//!   keeps turning at a few mrad/s and drifting at a few mm/s: the angular
//!   and linear momentum changed during the motion. The state after the
//!   motion therefore has unknowns of its own: an angular momentum step
//!   ΔL and a velocity step Δv, both counted from the motion's start;
//! - **something keeps acting after it.** A slope of the table pulls the
//!   floating base (a constant acceleration a of the CM), and the attitude
//!   may accelerate (a torque, as an angular acceleration α).
//!
//! Which of these terms a folder needs is decided on its runs
//! ([`super::folder::drift_form`]); the run's initial attitude, angular
//! momentum, CM position and velocity are always unknowns. The lines during
//! the motion never enter: the camera lags the encoders (0.05–0.45 s on
//! SPOT, and not uniformly), so the after-window starts a settling time
//! after the encoders stop ([`Form`]).

use crate::math::{Vec2, rotate};
use crate::model::{MAX_JOINTS, Model, Workspace};
use crate::momentum::{BasePath, ExternalModel, Responses, Span, SpanData, find_span, origin_offsets};
use crate::stats::linfit::difference_noise;

/// The model form of the audit: where the quiet windows lie and which
/// state changes the runs are allowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Form {
    /// Seconds after the encoders stop before the after-window starts: the
    /// camera's lag (up to 0.45 s on SPOT's power-on) and the servos'
    /// overshoot settling (0.3 s) with a margin.
    pub settle: f64,
    /// Seconds before the encoders start that the before-window leaves out.
    pub lead: f64,
    /// Which state changes across the motion the runs are allowed.
    pub drift: Drift,
}

/// The primary form's settling time (s).
pub const SETTLE: f64 = 1.0;

/// The second model form moves both windows this much farther from the
/// motion (s): the model-form floor of every σ.
pub const ALT_SHIFT: f64 = 0.5;

impl Form {
    /// The primary form with `drift`.
    pub fn primary(drift: Drift) -> Form {
        Form {
            settle: SETTLE,
            lead: 0.0,
            drift,
        }
    }
    /// The second form: both windows [`ALT_SHIFT`] farther from the motion.
    pub fn alternate(drift: Drift) -> Form {
        Form {
            settle: SETTLE + ALT_SHIFT,
            lead: ALT_SHIFT,
            drift,
        }
    }
}

/// The state changes across the motion a run may have (the nuisance terms
/// of the after-window).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Drift {
    /// An angular momentum step ΔL during the motion.
    pub impulse: bool,
    /// An angular acceleration α after it (a torque on the floating base).
    pub torque: bool,
    /// A CM velocity step Δv during the motion (a linear impulse).
    pub push: bool,
    /// A constant CM acceleration a after it (a slope of the table).
    pub slope: bool,
}

impl Drift {
    /// Every term.
    pub const ALL: Drift = Drift {
        impulse: true,
        torque: true,
        push: true,
        slope: true,
    };
}

/// Columns of the design, in order. The first [`NUISANCE`] are the run's
/// nuisance; [`RHO`] and [`KAPPA`] are the audit's ratios.
pub mod col {
    /// Attitude before the motion (rad).
    pub const THETA0: usize = 0;
    /// Angular momentum before (N m s).
    pub const L0: usize = 1;
    /// CM position, x and y (m).
    pub const R0X: usize = 2;
    /// CM position y.
    pub const R0Y: usize = 3;
    /// CM velocity before, x (m/s).
    pub const V0X: usize = 4;
    /// CM velocity before, y.
    pub const V0Y: usize = 5;
    /// Angular momentum step ΔL (N m s).
    pub const DL: usize = 6;
    /// Angular acceleration after the motion α (rad/s²).
    pub const ALPHA: usize = 7;
    /// CM velocity step, x (m/s).
    pub const DVX: usize = 8;
    /// CM velocity step, y.
    pub const DVY: usize = 9;
    /// CM acceleration after the motion, x (m/s²).
    pub const AX: usize = 10;
    /// CM acceleration, y.
    pub const AY: usize = 11;
    /// Number of nuisance columns.
    pub const NUISANCE: usize = 12;
    /// Recorded over predicted rotation.
    pub const RHO: usize = 12;
    /// Recorded over predicted translation.
    pub const KAPPA: usize = 13;
    /// All columns.
    pub const ALL: usize = 14;
}

/// One run's two-state problem: rows (already divided by their noise) and
/// what the audit reports beside them.
#[derive(Debug, Clone)]
pub struct Design {
    /// The span audited.
    pub span: Span,
    /// Rows: every column, `col::ALL` wide; attitude rows first.
    pub xs: Vec<[f64; col::ALL]>,
    /// Observations with the model's path and translation taken out.
    pub ys: Vec<f64>,
    /// The path and translation terms of each row (the ratios' columns at 1).
    pub model_part: Vec<f64>,
    /// Where a new independent segment starts (for the AR(1) inflation).
    pub breaks: Vec<bool>,
    /// Attitude rows.
    pub n_theta: usize,
    /// Which nuisance columns are in use.
    pub used: [bool; col::NUISANCE],
    /// Camera noise of attitude (rad) and position (m), from the quiet lines.
    pub noise: (f64, f64),
    /// Rotation the model predicts over the motion (rad).
    pub predicted_rotation: f64,
    /// Translation of the tracked point the model predicts over the motion (m).
    pub predicted_translation: f64,
    /// Duration of the arm's motion (s).
    pub motion_duration: f64,
    /// H_θθ at the end of the motion (kg m²): the base's rate is L / H_θθ.
    pub h_end: f64,
    /// Lines in the before- and after-windows with an attitude.
    pub lines: (usize, usize),
    /// The system CM's Table-frame position at the motion's start (m) and
    /// the time the state changes are counted from (s): the motion's start.
    pub midpoint: (Vec2, f64),
}

/// Least lines with an attitude each quiet window must hold.
pub const MIN_WINDOW_LINES: usize = 5;

/// Why a run has no two-state problem.
#[derive(Debug, Clone, PartialEq)]
pub enum NoDesign {
    /// No free-floating span with known joints.
    NoSpan,
    /// Too few usable lines.
    TooShort(Span, usize),
    /// The arm's motion turns the base too little to audit (rad predicted).
    TooSmall(Span, f64),
    /// A quiet window holds too few lines (before, after).
    Windows(Span, usize, usize),
    /// No attitude seen in the span.
    NoAttitude(Span),
}

impl NoDesign {
    /// In words.
    pub fn reason(&self) -> String {
        match self {
            NoDesign::NoSpan => "no free-floating line with known joint angles".into(),
            NoDesign::TooShort(_, n) => format!("only {n} usable lines"),
            NoDesign::TooSmall(_, r) => format!(
                "the arm's motion is too small to measure: it turns the base by {:.2} mrad under the model (at least {:.1} mrad is audited)",
                1e3 * r.abs(),
                1e3 * crate::momentum::MIN_ROTATION
            ),
            NoDesign::Windows(_, b, a) => format!(
                "the quiet windows hold too few lines: {b} before the motion and {a} from {SETTLE:.1} s after it (at least {MIN_WINDOW_LINES} each)"
            ),
            NoDesign::NoAttitude(_) => "the camera saw no attitude in the span".into(),
        }
    }
    /// The span, when there is one.
    pub fn span(&self) -> Option<Span> {
        match self {
            NoDesign::NoSpan => None,
            NoDesign::TooShort(s, _)
            | NoDesign::TooSmall(s, _)
            | NoDesign::Windows(s, ..)
            | NoDesign::NoAttitude(s) => Some(*s),
        }
    }
}

/// Build the two-state problem of a run. `tracked` is the tracked point's
/// offset from the base CM in link 0 (m): the camera reports that point.
pub fn design(
    model: &Model,
    ext: &ExternalModel,
    p: &BasePath,
    form: &Form,
    tracked: Vec2,
) -> Result<Design, NoDesign> {
    let span = find_span(p).ok_or(NoDesign::NoSpan)?;
    let SpanData { q, t, pose, thrust } = SpanData::of(p, &span);
    let len = t.len();
    if !SpanData::joints_known_in(&q) || len < 2 * MIN_WINDOW_LINES {
        return Err(NoDesign::TooShort(span, len));
    }
    let theta_ref = crate::integrate::fill_gaps(&pose[2]).0;
    if theta_ref.iter().any(|x| !x.is_finite()) {
        return Err(NoDesign::NoAttitude(span));
    }
    let resp = Responses::of(model, ext, &t, &q, &thrust, &theta_ref);
    let Responses {
        forced,
        l: resp_l,
        vx: resp_vx,
        vy: resp_vy,
    } = &resp;
    let offs: Vec<Vec2> = origin_offsets(model, &q).into_iter().map(|o| o + tracked).collect();
    let m0 = span.motion_start - span.start;
    let m1 = (span.motion_end - span.start).min(len - 1);
    let predicted_rotation = forced.theta[m1] - forced.theta[m0];
    if predicted_rotation.abs() < crate::momentum::MIN_ROTATION || m1 <= m0 {
        return Err(NoDesign::TooSmall(span, predicted_rotation));
    }
    // The state changes are counted from the motion's start: the air
    // bearings' kick and a power-on impulse come with it (the real logs
    // switch the air and the servos on together). Where in the motion a
    // change really happens is the timing σ of the audit ([`super::run::timing_sigma`]).
    let t_mid = t[m0];
    let before = |i: usize| t[i] < t[m0] - form.lead && i < m0;
    let after = |i: usize| t[i] >= t[m1] + form.settle;
    let quiet = |i: usize| before(i) || after(i);
    let lines = (
        (0..len).filter(|&i| before(i) && pose[2][i].is_finite()).count(),
        (0..len).filter(|&i| after(i) && pose[2][i].is_finite()).count(),
    );
    if lines.0 < MIN_WINDOW_LINES || lines.1 < MIN_WINDOW_LINES {
        return Err(NoDesign::Windows(span, lines.0, lines.1));
    }
    let masked = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .enumerate()
            .map(|(i, x)| if quiet(i) { *x } else { f64::NAN })
            .collect()
    };
    let noise_theta = difference_noise(&masked(&pose[2])).max(1e-7);
    let noise_position = (0.5 * (difference_noise(&masked(&pose[0])) + difference_noise(&masked(&pose[1])))).max(1e-7);
    // The step responses from the midpoint: the unit responses less their
    // value there (exact without drag; the drift terms are nuisance).
    let at_mid = |v: &dyn Fn(usize) -> f64| -> f64 {
        let k = t.partition_point(|&x| x < t_mid).clamp(1, len - 1);
        let (a, b) = (t[k - 1], t[k]);
        let w = if b > a { (t_mid - a) / (b - a) } else { 0.0 };
        v(k - 1) * (1.0 - w) + v(k) * w
    };
    let l_mid = at_mid(&|i| resp_l.theta[i]);
    let vx_mid = [at_mid(&|i| resp_vx.cm[i].x), at_mid(&|i| resp_vx.cm[i].y)];
    let vy_mid = [at_mid(&|i| resp_vy.cm[i].x), at_mid(&|i| resp_vy.cm[i].y)];
    let d = form.drift;
    let used = {
        let mut u = [true; col::NUISANCE];
        u[col::DL] = d.impulse;
        u[col::ALPHA] = d.torque;
        u[col::DVX] = d.push;
        u[col::DVY] = d.push;
        u[col::AX] = d.slope;
        u[col::AY] = d.slope;
        u
    };
    let w = (1.0 / noise_theta, 1.0 / noise_position);
    let mids = Midpoint {
        t: t_mid,
        l: l_mid,
        vx: vx_mid,
        vy: vy_mid,
    };
    let rows = quiet_rows(&t, &pose, &offs, &resp, &mids, w, &quiet, &after);
    let moved = |i: usize| rotate(theta_ref[i], offs[i]);
    let predicted_translation = (moved(m1) - moved(m0)).norm();
    let h_end = {
        let mut ws = Workspace::new();
        let mut qq = [0.0; MAX_JOINTS];
        for (k, v) in q.iter().enumerate() {
            qq[k] = v[len - 1];
        }
        ws.set_configuration(model, &qq[..q.len()]);
        ws.h_rot(0, 0)
    };
    Ok(Design {
        span,
        xs: rows.xs,
        ys: rows.ys,
        model_part: rows.model_part,
        breaks: rows.breaks,
        n_theta: rows.n_theta,
        used,
        noise: (noise_theta, noise_position),
        predicted_rotation,
        predicted_translation,
        motion_duration: t[m1] - t[m0],
        h_end,
        lines,
        midpoint: (table_position(&pose, &offs, m0), t_mid),
    })
}

/// The unit responses' values at the motion's start, the time the state
/// changes are counted from.
struct Midpoint {
    t: f64,
    l: f64,
    vx: [f64; 2],
    vy: [f64; 2],
}

/// The two-state problem's weighted rows on the quiet lines: the
/// attitude's, then the position's x and y.
struct QuietRows {
    xs: Vec<[f64; col::ALL]>,
    ys: Vec<f64>,
    model_part: Vec<f64>,
    breaks: Vec<bool>,
    n_theta: usize,
}

/// The rows of the quiet lines (`quiet`), the state changes on those
/// `after` the motion as step responses from the midpoint `mid`; `w` the
/// attitude's and the position's weights.
#[allow(clippy::too_many_arguments)]
fn quiet_rows(
    t: &[f64],
    pose: &[Vec<f64>; 3],
    offs: &[Vec2],
    resp: &Responses,
    mid: &Midpoint,
    w: (f64, f64),
    quiet: &dyn Fn(usize) -> bool,
    after: &dyn Fn(usize) -> bool,
) -> QuietRows {
    let (wt, wp) = w;
    let len = t.len();
    let Responses {
        forced,
        l: resp_l,
        vx: resp_vx,
        vy: resp_vy,
    } = resp;
    let (t_mid, l_mid, vx_mid, vy_mid) = (mid.t, mid.l, mid.vx, mid.vy);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    let mut model_part = Vec::new();
    let mut breaks = Vec::new();
    let mut last = usize::MAX;
    for i in 0..len {
        if !quiet(i) || !pose[2][i].is_finite() {
            continue;
        }
        let mut x = [0.0; col::ALL];
        x[col::THETA0] = 1.0;
        x[col::L0] = resp_l.theta[i];
        x[col::V0X] = resp_vx.theta[i];
        x[col::V0Y] = resp_vy.theta[i];
        if after(i) {
            let dt = t[i] - t_mid;
            x[col::DL] = resp_l.theta[i] - l_mid;
            x[col::ALPHA] = 0.5 * dt * dt;
        }
        x[col::RHO] = forced.theta[i];
        for v in x.iter_mut() {
            *v *= wt;
        }
        xs.push(x);
        ys.push(wt * (pose[2][i] - forced.theta[i]));
        model_part.push(wt * forced.theta[i]);
        breaks.push(last == usize::MAX || i != last + 1);
        last = i;
    }
    let n_theta = ys.len();
    for c in 0..2 {
        let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
        let mut last = usize::MAX;
        for i in 0..len {
            if !quiet(i) || !pose[c][i].is_finite() || !pose[2][i].is_finite() {
                continue;
            }
            let arm = comp(rotate(pose[2][i], offs[i]));
            let mut x = [0.0; col::ALL];
            x[col::R0X + c] = 1.0;
            x[col::L0] = comp(resp_l.cm[i]);
            x[col::V0X] = comp(resp_vx.cm[i]);
            x[col::V0Y] = comp(resp_vy.cm[i]);
            if after(i) {
                let dt = t[i] - t_mid;
                x[col::DVX] = comp(resp_vx.cm[i]) - vx_mid[c];
                x[col::DVY] = comp(resp_vy.cm[i]) - vy_mid[c];
                x[col::AX + c] = 0.5 * dt * dt;
            }
            x[col::KAPPA] = arm;
            for v in x.iter_mut() {
                *v *= wp;
            }
            xs.push(x);
            ys.push(wp * (pose[c][i] - comp(forced.cm[i]) - arm));
            model_part.push(wp * arm);
            breaks.push(last == usize::MAX || i != last + 1);
            last = i;
        }
    }
    QuietRows {
        xs,
        ys,
        model_part,
        breaks,
        n_theta,
    }
}

/// The system CM's Table-frame position at line `i` or the nearest line
/// with a pose: the tracked point less its offset from the CM.
fn table_position(pose: &[Vec<f64>; 3], offs: &[Vec2], i: usize) -> Vec2 {
    let ok = |k: usize| pose[0][k].is_finite() && pose[1][k].is_finite() && pose[2][k].is_finite();
    let len = pose[0].len();
    let k = (0..len).filter(|&k| ok(k)).min_by_key(|&k| k.abs_diff(i));
    k.map_or(Vec2::new(f64::NAN, f64::NAN), |k| {
        Vec2::new(pose[0][k], pose[1][k]) - rotate(pose[2][k], offs[k])
    })
}

impl Design {
    /// Rows with the used nuisance columns only, re-weighted from the
    /// camera noise to `weights` (attitude rad, position m); with `ratios`
    /// the audit's ρ and κ columns follow, and the observations keep the
    /// path and translation (otherwise they are held at 1, taken out).
    pub fn rows(&self, weights: Option<(f64, f64)>, ratios: bool) -> (Vec<Vec<f64>>, Vec<f64>) {
        let (nt, np) = self.noise;
        let (ft, fp) = weights.map_or((1.0, 1.0), |(wt, wp)| (nt / wt, np / wp));
        let mut xs = Vec::with_capacity(self.xs.len());
        let mut ys = Vec::with_capacity(self.xs.len());
        for (k, x) in self.xs.iter().enumerate() {
            let f = if k < self.n_theta { ft } else { fp };
            let mut row: Vec<f64> = (0..col::NUISANCE).filter(|&c| self.used[c]).map(|c| x[c] * f).collect();
            let mut y = self.ys[k];
            if ratios {
                row.push(x[col::RHO] * f);
                row.push(x[col::KAPPA] * f);
                y += self.model_part[k];
            }
            xs.push(row);
            ys.push(y * f);
        }
        (xs, ys)
    }

    /// The index, among the used columns of [`Design::rows`], of column `c`.
    pub fn index_of(&self, c: usize) -> Option<usize> {
        if c >= col::NUISANCE {
            let n = self.used.iter().filter(|&&u| u).count();
            return Some(n + c - col::NUISANCE);
        }
        self.used[c].then(|| self.used[..c].iter().filter(|&&u| u).count())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Assembly, Model};
    use crate::momentum::propagate;
    use crate::params::Params;

    fn spot() -> Model {
        let p = Params::load(&crate::bundled::path("params/spot/red.toml")).unwrap();
        Model::new(&p, &Assembly::default()).unwrap()
    }

    /// A run built from the model's own path integral: the arm at rest for
    /// 10 s, a 1-s cosine move, 4 s of rest; the camera lags by `lag` and
    /// the base gains a rate step `dw` at the motion's midpoint.
    fn run(model: &Model, ratio: f64, lag: f64, dw: f64) -> (BasePath, f64) {
        let dt = 0.05;
        let n = 300;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let start = [1.3, 1.45, 0.05];
        let end = [std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2, 0.0];
        let s = |tt: f64| ((tt - 10.0).clamp(0.0, 1.0) * std::f64::consts::PI).cos() * -0.5 + 0.5;
        let q: Vec<Vec<f64>> = (0..3)
            .map(|k| t.iter().map(|&tt| start[k] + (end[k] - start[k]) * s(tt)).collect())
            .collect();
        let zero = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
        let thrust = vec![0.0; n];
        let path = propagate(
            model,
            &ExternalModel::default(),
            &t,
            &q,
            &thrust,
            &vec![0.0; n],
            zero,
            true,
        );
        let at = |v: &[f64], tt: f64| {
            let k = ((tt / dt).floor() as usize).min(n - 2);
            let w = (tt / dt - k as f64).clamp(0.0, 1.0);
            v[k] * (1.0 - w) + v[k + 1] * w
        };
        let theta: Vec<f64> = t
            .iter()
            .map(|&tt| {
                let tc = (tt - lag).max(0.0);
                0.4 + ratio * at(&path.theta, tc) + dw * (tc - 10.5).max(0.0)
            })
            .collect();
        let offs = origin_offsets(model, &q);
        let pose_x: Vec<f64> = (0..n).map(|i| 2.5 + rotate(theta[i], offs[i]).x).collect();
        let pose_y: Vec<f64> = (0..n).map(|i| 1.2 + rotate(theta[i], offs[i]).y).collect();
        let predicted = path.theta[n - 1];
        (
            BasePath {
                name: "r".into(),
                t,
                q,
                pose: [pose_x, pose_y, theta],
                thrust,
                free: vec![true; n],
            },
            predicted,
        )
    }

    /// The audit's algebra on a constructed run: the recorded rotation is
    /// 0.9 of the path integral and the camera lags 0.4 s; the ratio comes
    /// back, because the quiet windows start clear of the lag.
    #[test]
    fn a_known_ratio_comes_back_through_the_camera_lag() {
        let m = spot();
        let (p, pred) = run(&m, 0.9, 0.4, 0.0);
        assert!(pred.abs() > 0.01, "{pred}");
        let d = design(
            &m,
            &ExternalModel::default(),
            &p,
            &Form::primary(Drift::default()),
            Vec2::zeros(),
        )
        .unwrap();
        let a = super::super::run::audit_design("r", &d);
        assert!((a.ratio.value - 0.9).abs() < 1e-6, "{:?}", a.ratio);
        // Without the settling time the lag would bias it.
        let mut late = Form::primary(Drift::default());
        late.settle = 0.0;
        let d0 = design(&m, &ExternalModel::default(), &p, &late, Vec2::zeros()).unwrap();
        let a0 = super::super::run::audit_design("r", &d0);
        assert!((a0.ratio.value - 0.9).abs() > 1e-3, "{:?}", a0.ratio);
    }

    /// A rate step across the motion (an angular impulse): with the impulse
    /// term the ratio and the step come back; the timing σ covers where in
    /// the motion it happened.
    #[test]
    fn an_angular_momentum_step_is_a_nuisance_with_its_own_sigma() {
        let m = spot();
        let (p, _) = run(&m, 1.0, 0.3, 2e-3);
        let drift = Drift {
            impulse: true,
            ..Default::default()
        };
        let d = design(&m, &ExternalModel::default(), &p, &Form::primary(drift), Vec2::zeros()).unwrap();
        let a = super::super::run::audit_design("r", &d);
        assert!((a.rate_step.value - 2e-3).abs() < 1e-4, "{:?}", a.rate_step);
        assert!((a.ratio.value - 1.0).abs() < 3.0 * a.ratio.sigma, "{:?}", a.ratio);
        assert!(a.ratio_timing_sigma > 0.0);
        // Without it the quiet lines after the motion cannot be fitted.
        let d1 = design(
            &m,
            &ExternalModel::default(),
            &p,
            &Form::primary(Drift::default()),
            Vec2::zeros(),
        )
        .unwrap();
        let a1 = super::super::run::audit_design("r", &d1);
        assert!(a1.rms.0 > 10.0 * a.rms.0.max(1e-9), "{} vs {}", a1.rms.0, a.rms.0);
    }

    /// The folder's form test keeps a term the runs need and drops one they
    /// do not.
    #[test]
    fn the_form_keeps_only_the_terms_the_runs_need() {
        let m = spot();
        let runs: Vec<BasePath> = [1e-3, -2e-3, 1.5e-3]
            .iter()
            .map(|&w| {
                let (mut p, _) = run(&m, 1.0, 0.3, w);
                // A whisker of camera noise so that the tests have a scale.
                let mut g = crate::rng::Rng::new(7);
                for c in 0..3 {
                    for v in p.pose[c].iter_mut() {
                        *v += 2e-5 * g.normal();
                    }
                }
                p
            })
            .collect();
        let designs: Vec<Design> = runs
            .iter()
            .map(|p| {
                design(
                    &m,
                    &ExternalModel::default(),
                    p,
                    &Form::primary(Drift::ALL),
                    Vec2::zeros(),
                )
                .unwrap()
            })
            .collect();
        let (form, tests) = super::super::folder::drift_form(&designs.iter().collect::<Vec<_>>());
        assert!(form.impulse, "{tests:#?}");
        assert!(!form.torque && !form.slope && !form.push, "{tests:#?}");
    }
}
