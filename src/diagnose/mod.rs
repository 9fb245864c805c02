//! Finding the missing physics.
//!
//! When the model and the recordings disagree, spacearm locates the
//! mismatch, names the effect from the vocabulary of conventions.md, fits
//! its parameters and shows the fit improve on runs it did not fit.
//!
//! 1. **Equations that do not amplify noise** ([`rows`]): Lagrange's
//!    equations in momentum form over 0.1-s windows (no q̈), the
//!    accelerometer integrated once, the CM position from vision and the
//!    attitude from vision against the integrated gyro. Every effect of the
//!    dictionary ([`candidates`]) adds columns linear in its parameters.
//! 2. **Evidence** ([`select`]): forward selection by the drop in χ²
//!    (beyond an information-criterion penalty), physical sign constraints,
//!    significance, and leave-one-run-out cross-validation. Two effects are
//!    not linear and are chosen by comparing whole fits: an encoder delay
//!    (0–4 lines) and clipped current readings (a plateau below the
//!    controller's limit).
//! 3. **Noise**: each row group's noise level is re-estimated from the
//!    residuals of the chosen model, so that significance is measured
//!    against the noise the data shows.
//! 4. **Output error** ([`refine`], opt-in): the motion effects refitted by
//!    integrating the augmented model against the recorded positions,
//!    adopted only if it predicts held-out runs clearly better.

pub mod augment;
pub mod candidates;
pub mod linfit;
pub mod locate;
pub mod momentum;
pub mod refine;
pub mod report;
pub mod rows;
pub mod select;

use crate::effects::Effect;
use crate::model::Model;
use crate::recording::{COMMAND_LINE, Recording};
use crate::signal::{Differencing, Stencil};
use candidates::{Candidate, linear_candidates};
use rows::{RunRows, RunSignals};
use select::{Fit, Thresholds};
use serde::Serialize;
use std::collections::BTreeMap;

/// Longest encoder delay tried (lines).
pub const MAX_DELAY: usize = 4;

/// The current readings' clip, as detected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clip {
    /// The plateau level (A).
    pub i_max: f64,
}

/// Signals of a run for the rows, with the encoders advanced by `delay`
/// lines (undoing an encoder lag) and clipped current readings replaced by
/// the drive's saturated current.
pub fn signals(model: &Model, rec: &Recording, delay: usize, clip: Option<Clip>) -> RunSignals {
    let free = model.free_joints().to_vec();
    let len = rec.len().saturating_sub(delay);
    let cut = |v: &[f64]| v[..len].to_vec();
    let t: Vec<f64> = rec.realigned_time()[..len].to_vec();
    let q: Vec<Vec<f64>> = free
        .iter()
        .map(|&j| rec.q[j - 1][delay..delay + len].to_vec())
        .collect();
    let st = Stencil::new(&rec.t[..len], Differencing::Exact);
    let qd: Vec<Vec<f64>> = q.iter().map(|v| st.apply(v)).collect();
    let mut current: Vec<Vec<f64>> = free.iter().map(|&j| cut(&rec.current[j - 1])).collect();
    // A reading within one ADC step of the controller's current limit is the
    // limit: the drive saturates there, and the ADC's rounding would
    // otherwise bias every saturated torque by up to half a step, in the
    // direction of the current, which looks like friction.
    for (k, cur) in current.iter_mut().enumerate() {
        let lim = model.drives()[k].current_limit;
        let lsb = adc_step(cur);
        if lsb > 0.0 {
            for c in cur.iter_mut() {
                if (c.abs() - lim).abs() < lsb {
                    *c = c.signum() * lim;
                }
            }
        }
    }
    let mut imputed = vec![vec![false; len]; free.len()];
    if let Some(c) = clip {
        for (k, cur) in current.iter_mut().enumerate() {
            let d = &model.drives()[k];
            let lsb = adc_step(cur);
            for i in 0..len {
                if cur[i].abs() >= c.i_max - 0.5 * lsb {
                    let s = cur[i].signum();
                    let mut mag = d.current_limit;
                    if let (Some(is), Some(w0)) = (d.stall_current, d.no_load_speed)
                        && qd[k][i].is_finite()
                    {
                        mag = mag.min(is * (1.0 - s * qd[k][i] / w0));
                    }
                    cur[i] = s * mag.max(c.i_max);
                    imputed[k][i] = true;
                }
            }
        }
    }
    RunSignals {
        imputed,
        v_cm: None,
        name: crate::analysis::run_name(&rec.source),
        t,
        q,
        qd,
        gyro: cut(&rec.gyro_rate),
        current,
        thrust: cut(&rec.thrust),
        accel: [cut(&rec.accel_x), cut(&rec.accel_y)],
        base: [
            cut(&rec.base_x),
            cut(&rec.base_y),
            cut(&crate::math::unwrap_angles(&rec.theta)),
        ],
    }
}

/// The smallest non-zero step between readings (the ADC resolution).
fn adc_step(v: &[f64]) -> f64 {
    let mut s = f64::INFINITY;
    for w in v.windows(2) {
        let d = (w[1] - w[0]).abs();
        if d > 1e-9 && d < s {
            s = d;
        }
    }
    if s.is_finite() { s } else { 0.0 }
}

/// Clipped current readings: a plateau of at least five lines at the
/// largest magnitude, clearly below the controller's current limit.
pub fn detect_clip(model: &Model, recs: &[&Recording]) -> Option<Clip> {
    let mut levels = Vec::new();
    for rec in recs {
        for (k, &j) in model.free_joints().iter().enumerate() {
            let cur = &rec.current[j - 1];
            let lsb = adc_step(cur).max(1e-6);
            let m = cur.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let at = cur.iter().filter(|c| c.abs() >= m - 0.5 * lsb).count();
            if at >= 5 && m < model.drives()[k].current_limit - 2.0 * lsb && m > 4.0 * lsb {
                levels.push(m);
            }
        }
    }
    if levels.len() * 2 < recs.len().max(1) {
        return None; // a plateau in a few runs only is not a property of the sensor
    }
    levels.sort_by(|a, b| a.total_cmp(b));
    Some(Clip {
        i_max: levels[levels.len() / 2],
    })
}

/// One hypothesis about the non-linear effects, with its fit.
#[derive(Debug, Clone)]
pub struct Hypothesis {
    /// Encoder delay undone (lines).
    pub delay: usize,
    /// Clip undone.
    pub clip: Option<Clip>,
    /// Rows of each run.
    pub rows: Vec<RunRows>,
    /// Chosen linear candidates.
    pub chosen: Vec<usize>,
    /// The final fit.
    pub fit: Fit,
    /// Noise levels.
    pub sigma: BTreeMap<select::NoiseKey, f64>,
    /// Selection log.
    pub log: Vec<select::Step>,
    /// Σ over noise keys of n ln σ² per row, σ the RMS residual of the fit:
    /// −2 ln L per row up to a constant, for comparing hypotheses whose
    /// noise levels differ (a misread delay inflates every moving level).
    pub log_var_per_row: f64,
}

/// Run the linear selection with noise re-estimation, from two starting
/// noise levels, and keep the likelier outcome (fewer parameters when
/// equal, by the information criterion).
///
/// The selection and the noise levels feed each other: an effect left in
/// the residual inflates its group's level and hides itself, and a wrong
/// early choice can make itself look right by inflating the levels where
/// it misfits. So it starts once from the levels the data show with every
/// candidate fitted (strong simultaneous effects cannot hide each other)
/// and once from the nominal model's levels (where near-degenerate
/// combinations of candidates, such as torque constants and inertias
/// scaled together, cannot set the scale).
pub fn select_linear(cands: &[Candidate], rows: Vec<RunRows>, th: &Thresholds) -> Hypothesis {
    let ncol: usize = cands.iter().map(|c| c.columns()).sum();
    let all: Vec<usize> = (0..rows.len()).collect();
    let nominal_sigma = select::noise_levels(&rows, &vec![0.0; ncol]);
    let mut full_sigma = nominal_sigma.clone();
    let every: Vec<usize> = (0..ncol).collect();
    for _ in 0..2 {
        let normals = select::normals(&rows, &full_sigma, ncol);
        if let Some(f) = select::fit(&normals, &every, &all) {
            full_sigma = select::noise_levels(&rows, &f.beta);
        }
    }
    let n_rows: usize = rows.iter().map(|r| r.rows.len()).sum();
    let score = |h: &Hypothesis| h.log_var_per_row * n_rows as f64 + h.fit.beta.len() as f64 * (n_rows as f64).ln();
    let a = select_from(cands, &rows, th, full_sigma);
    let b = select_from(cands, &rows, th, nominal_sigma);
    let mut best = if score(&b) < score(&a) { b } else { a };
    best.rows = rows;
    best
}

fn select_from(
    cands: &[Candidate],
    rows: &[RunRows],
    th: &Thresholds,
    mut sigma: BTreeMap<select::NoiseKey, f64>,
) -> Hypothesis {
    let ncol: usize = cands.iter().map(|c| c.columns()).sum();
    let all: Vec<usize> = (0..rows.len()).collect();
    let mut chosen: Vec<usize> = Vec::new();
    let mut log = Vec::new();
    for _ in 0..8 {
        let normals = select::normals(rows, &sigma, ncol);
        let (c, l) = select::forward(cands, &normals, th);
        let cols = select::columns(cands, &c);
        let f = select::fit(&normals, &cols, &all).expect("fit");
        let mut beta_full = vec![0.0; ncol];
        for (i, &col) in cols.iter().enumerate() {
            beta_full[col] = f.beta[i];
        }
        let new_sigma = select::noise_levels(rows, &beta_full);
        let stable = c == chosen;
        chosen = c;
        log = l;
        sigma = new_sigma;
        if stable {
            break;
        }
    }
    let normals = select::normals(rows, &sigma, ncol);
    let cols = select::columns(cands, &chosen);
    let fit = select::fit(&normals, &cols, &all).expect("fit");
    let mut beta_final = vec![0.0; ncol];
    for (i, &col) in cols.iter().enumerate() {
        beta_final[col] = fit.beta[i];
    }
    let log_var_per_row = select::log_variance_per_row(rows, &beta_final);
    Hypothesis {
        delay: 0,
        clip: None,
        rows: Vec::new(),
        chosen,
        fit,
        sigma,
        log,
        log_var_per_row,
    }
}

/// A named effect with its estimate.
#[derive(Debug, Clone, Serialize)]
pub struct Found {
    /// The effect in the vocabulary.
    pub effect: Effect,
    /// One-sigma uncertainties, by parameter name.
    pub uncertainty: BTreeMap<String, f64>,
    /// Significance (σ).
    pub z: f64,
    /// Drop in χ² when it entered.
    pub delta_chi2: f64,
    /// Held-out χ² before and after it entered.
    pub cv: (f64, f64),
    /// Description.
    pub label: String,
}

/// The result of the identification.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The effects found (empty when they leave a physics check failing).
    pub found: Vec<Found>,
    /// Effects the selection chose that leave a physics check failing: the
    /// mismatch is not (only) of the vocabulary, so they are not named.
    pub unconfirmed: Vec<Found>,
    /// The physics checks on the residual with the chosen effects.
    pub adequacy: Vec<Check>,
    /// The chosen hypothesis.
    pub hypothesis: Hypothesis,
    /// The candidates.
    pub candidates: Vec<Candidate>,
    /// The nominal hypothesis (no effect) for comparisons.
    pub nominal: Hypothesis,
    /// Correlations between the found effects' parameters.
    pub correlation: Vec<Vec<f64>>,
    /// Names of the correlated parameters.
    pub parameter_names: Vec<String>,
}

/// Identify the effects in a set of runs, each with its model, for the
/// vehicle `params` (which hold the nominal values the effects perturb).
pub fn identify(
    runs: &[(Recording, Model)],
    params: &crate::params::Params,
    thrusters: &[u32],
    th: &Thresholds,
) -> Identification {
    let model0 = &runs[0].1;
    let link_inertia: Vec<f64> = params.file.links.iter().map(|l| l.inertia).collect();
    let cands = linear_candidates(model0, &link_inertia);
    let build = |delay: usize, clip: Option<Clip>| -> Vec<RunRows> {
        use rayon::prelude::*;
        runs.par_iter()
            .map(|(rec, m)| rows::build(m, thrusters, &signals(m, rec, delay, clip), &cands))
            .collect()
    };
    // The nominal hypothesis, then the non-linear alternatives against it.
    let mut base = select_linear(&cands, build(0, None), th);
    let reference = base.sigma.clone();
    let nominal_rows = base.rows.clone();
    let mut best = base.clone();
    let n_rows: usize = base.rows.iter().map(|r| r.rows.len()).sum();
    let recs: Vec<&Recording> = runs.iter().map(|r| &r.0).collect();
    let clip = detect_clip(model0, &recs);
    let mut alternatives: Vec<(usize, Option<Clip>)> = (1..=MAX_DELAY).map(|d| (d, None)).collect();
    if clip.is_some() {
        alternatives.push((0, clip));
    }
    let mut best_cv = held_out_score(&best, &cands);
    let mut alternative_cv = (f64::NAN, f64::NAN);
    for (d, c) in alternatives {
        let mut h = select_linear(&cands, build(d, c), th);
        h.delay = d;
        h.clip = c;
        // Compare per row (a delay drops a few lines), each hypothesis with
        // its own noise levels: with the reference of another, effects that
        // hypothesis chose to absorb a misfit would set the scale. It must
        // also predict runs held out of its fit better.
        let gain = (best.log_var_per_row - h.log_var_per_row) * n_rows as f64;
        let cv = held_out_score(&h, &cands);
        if gain > th.min_delta_chi2 * 2.0 && cv < best_cv {
            alternative_cv = (best_cv * n_rows as f64, cv * n_rows as f64);
            best = h;
            best_cv = cv;
        }
    }
    base.delay = 0;
    let nominal = {
        let ncol: usize = cands.iter().map(|c| c.columns()).sum();
        let normals = select::normals(&nominal_rows, &reference, ncol);
        let all: Vec<usize> = (0..nominal_rows.len()).collect();
        Hypothesis {
            delay: 0,
            clip: None,
            rows: nominal_rows,
            chosen: vec![],
            fit: select::fit(&normals, &[], &all).unwrap(),
            sigma: reference,
            log: vec![],
            log_var_per_row: 0.0,
        }
    };
    let mut found = Vec::new();
    let mut names = Vec::new();
    let h = &best;
    let cols = select::columns(&cands, &h.chosen);
    // Inflate by the Birge ratio when the residual is larger than the noise model says.
    let dof = (h.fit.n as f64 - cols.len() as f64).max(1.0);
    let birge = (h.fit.chi2 / dof).max(1.0);
    let mut pos = 0;
    for &ci in &h.chosen {
        let c = &cands[ci];
        let k = c.columns();
        let idx: Vec<usize> = (pos..pos + k).collect();
        let beta: Vec<f64> = idx.iter().map(|&i| h.fit.beta[i]).collect();
        let sig: Vec<f64> = idx.iter().map(|&i| (h.fit.cov[(i, i)] * birge).sqrt()).collect();
        let effect = c.effect(&beta, params.file.imu.at);
        let mut unc = BTreeMap::new();
        for (name, s) in parameter_names(&effect).into_iter().zip(&sig) {
            let s = if name == "bias" { s.to_degrees() } else { *s };
            unc.insert(name.clone(), s);
            names.push(format!("{}.{name}", term_name(&effect)));
        }
        let step = h.log.iter().find(|s| s.candidate == ci);
        found.push(Found {
            effect,
            uncertainty: unc,
            z: select::z_of(&h.fit, &idx),
            delta_chi2: step.map(|s| s.delta_chi2).unwrap_or(f64::NAN),
            cv: step.map(|s| s.cv).unwrap_or((f64::NAN, f64::NAN)),
            label: c.label.clone(),
        });
        pos += k;
    }
    if h.delay > 0 {
        found.push(Found {
            effect: Effect::EncoderDelay {
                samples: h.delay as u32,
            },
            // A whole number of lines chosen by likelihood: no standard error.
            uncertainty: BTreeMap::new(),
            z: f64::NAN,
            delta_chi2: ((base.log_var_per_row - h.log_var_per_row) * n_rows as f64).max(0.0),
            cv: alternative_cv,
            label: "encoder delay".into(),
        });
    }
    if let Some(c) = h.clip {
        found.push(Found {
            effect: Effect::CurrentClip { i_max: c.i_max },
            uncertainty: BTreeMap::from([(
                "i_max".into(),
                0.5 * adc_step(&runs[0].0.current[model0.free_joints()[0] - 1]),
            )]),
            z: f64::NAN,
            delta_chi2: f64::NAN,
            cv: alternative_cv,
            label: "clipped current readings".into(),
        });
    }
    // The physics checks again, on the residual with the effects found: an
    // adequate explanation leaves every group at its noise.
    let mut beta_full = vec![0.0; cands.iter().map(|c| c.columns()).sum()];
    for (i, &col) in cols.iter().enumerate() {
        beta_full[col] = h.fit.beta[i];
    }
    let free = model0.free_joints().to_vec();
    let any_thrust = !thrusters.is_empty() && runs.iter().any(|(r, _)| r.thrust.iter().any(|f| *f != 0.0));
    let adequacy = group_checks(&h.rows, &beta_full, &free, any_thrust, true);
    let unconfirmed = if adequacy.iter().all(|c| c.pass) {
        Vec::new()
    } else {
        std::mem::take(&mut found)
    };
    let k = h.fit.beta.len();
    let correlation = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| h.fit.cov[(i, j)] / (h.fit.cov[(i, i)] * h.fit.cov[(j, j)]).sqrt())
                .collect()
        })
        .collect();
    Identification {
        found,
        unconfirmed,
        adequacy,
        hypothesis: best,
        candidates: cands,
        nominal,
        correlation,
        parameter_names: names,
    }
}

impl Identification {
    /// Every effect fitted: the named ones, or the unconfirmed ones when the
    /// fit leaves a physics check failing.
    pub fn fitted(&self) -> impl Iterator<Item = &Found> {
        self.found.iter().chain(self.unconfirmed.iter())
    }

    /// The physics checks that still fail with the effects fitted.
    pub fn failing(&self) -> Vec<&Check> {
        self.adequacy.iter().filter(|c| !c.pass).collect()
    }
}

/// The joint (viscous, Coulomb friction, torque constant) or link (inertia)
/// an effect belongs to; `None` for the effects of the whole vehicle.
pub fn term_index(e: &Effect) -> Option<usize> {
    match *e {
        Effect::JointViscous { joint, .. }
        | Effect::JointCoulomb { joint, .. }
        | Effect::TorqueConstant { joint, .. }
        | Effect::JointOffset { joint, .. } => Some(joint),
        Effect::InertiaError { link, .. } | Effect::MassError { link, .. } => Some(link),
        _ => None,
    }
}

/// An effect's term: its identifier, with its joint or link in brackets
/// when it has one (`joint_viscous[1]`, `inertia_error[0]`, `puck_drag`).
pub fn term_name(e: &Effect) -> String {
    match term_index(e) {
        Some(i) => format!("{}[{i}]", e.id()),
        None => e.id().to_string(),
    }
}

/// Parameter names of an effect, in the conventions' order.
pub fn parameter_names(e: &Effect) -> Vec<String> {
    match e {
        Effect::JointViscous { .. } => vec!["b".into()],
        Effect::JointCoulomb { .. } => vec!["f".into()],
        Effect::PuckDrag { .. } => vec!["c".into()],
        Effect::TableTilt { .. } => vec!["gx".into(), "gy".into()],
        Effect::TorqueConstant { .. } => vec!["k_tau".into()],
        Effect::CurrentClip { .. } => vec!["i_max".into()],
        Effect::ImuOffset { .. } => vec!["x".into(), "y".into()],
        Effect::GyroBias { .. } => vec!["bias".into()],
        Effect::InertiaError { .. } => vec!["inertia".into()],
        Effect::EncoderDelay { .. } => vec!["samples".into()],
        Effect::MassError { .. } => vec!["mass".into()],
        Effect::JointOffset { .. } => vec!["angle".into()],
        Effect::ThrustScale { .. } => vec!["k".into()],
    }
}

const _: () = assert!(COMMAND_LINE > 10);

/// A physics check: a row group's residual during the maneuver against its
/// level at rest.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// What is checked.
    pub what: String,
    /// Residual RMS of the rows during and after the maneuver.
    pub moving: f64,
    /// Residual RMS of the rows before it.
    pub rest: f64,
    /// The least level `rest` is taken as: a relative precision of the
    /// balance's terms (matters only for recordings without sensor noise).
    pub floor: f64,
    /// moving / max(rest, floor).
    pub ratio: f64,
    /// The ratio above which the check fails.
    pub limit: f64,
    /// Whether it holds.
    pub pass: bool,
    /// Unit.
    pub unit: String,
    /// The verdict in words.
    pub verdict: String,
}

/// Ratio of moving to rest residual above which a check fails, per row
/// group. Encoder quantisation raises the moving level even on clean runs;
/// the largest ratios seen on the clean runs of data/clean and of the
/// independent simulator are about 6.0 (angular momentum), 2.9 (joint
/// momentum), 1.8 (accelerometer), 1.1 (vision CM) and 1.0 (attitude).
pub fn check_ratio(g: rows::Group) -> f64 {
    match g {
        rows::Group::Momentum(0) => 10.0,
        rows::Group::Momentum(_) => 5.0,
        rows::Group::Accel(_) => 3.0,
        rows::Group::Vision(_) | rows::Group::Attitude => 2.0,
    }
}

/// Relative precision of a balance's terms below which a residual is not
/// told from quadrature and differencing error (recordings without sensor
/// noise): on the independent simulator's noise-free runs the residuals in
/// motion are 2e-5 (momentum), 4e-4 (accelerometer) and 5e-5 (attitude) of
/// the terms' size, against 0 at rest.
pub fn relative_floor(g: rows::Group) -> f64 {
    match g {
        rows::Group::Momentum(_) | rows::Group::Attitude => 2e-4,
        rows::Group::Accel(_) => 1e-3,
        rows::Group::Vision(_) => 0.0,
    }
}

/// Conservation and consistency checks of the nominal model (`beta` zero)
/// or of the model with effects (`beta` their parameters, `after`).
pub fn group_checks(runs: &[RunRows], beta: &[f64], free: &[usize], any_thrust: bool, after: bool) -> Vec<Check> {
    use rows::Group;
    #[derive(Default)]
    struct Acc {
        moving: Vec<f64>,
        rest: Vec<f64>,
        scale: Vec<f64>,
    }
    let mut groups: BTreeMap<Group, Acc> = BTreeMap::new();
    for r in runs {
        // Where the current was imputed the joint's torque is unknown within
        // the drive's range: those rows test the imputation, not the physics.
        for row in r.rows.iter().filter(|row| !(after && row.imputed)) {
            let e = row.y - row.x.iter().zip(beta).map(|(a, b)| a * b).sum::<f64>();
            let g = groups.entry(row.group).or_default();
            if row.t.1 < 0.0 {
                g.rest.push(e);
            } else {
                g.moving.push(e);
                g.scale.push(row.scale);
            }
        }
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    let mut out = Vec::new();
    for (g, acc) in groups {
        if acc.rest.len() < 3 || acc.moving.len() < 3 {
            continue;
        }
        let (m, r, floor) = (rms(&acc.moving), rms(&acc.rest), relative_floor(g) * rms(&acc.scale));
        let ratio = m / r.max(floor).max(1e-300);
        let limit = check_ratio(g);
        let bad = ratio > limit;
        let mut verdict: String = match g {
            Group::Momentum(0) if bad => format!("the angular momentum about the CM is not conserved{}: an external torque acts (drag, a thruster), or the base's inertia or rate is off; joint friction cannot do this", if any_thrust { " beyond the thrusters" } else { "" }),
            Group::Momentum(0) => "the angular momentum about the CM is conserved within the noise".into(),
            Group::Momentum(_) if bad => "the joint's momentum balance fails: a torque on the joint is missing or misread (friction, torque constant, current readings) or a link inertia is off".into(),
            Group::Momentum(_) => "the joint's momentum balance holds within the noise".into(),
            Group::Accel(_) if bad => "the accelerometer sees a force on the CM that the model lacks (drag), or the IMU is not where the parameters put it, or it reads wrong".into(),
            Group::Accel(_) => "the accelerometer agrees with a CM free of unmodelled force".into(),
            Group::Vision(_) if bad => "the CM seen by ARToolkit does not move in a straight line: an external force acts (drag, a tilted table)".into(),
            Group::Vision(_) => "the CM seen by ARToolkit moves in a straight line: linear momentum is conserved".into(),
            Group::Attitude if bad => "ARToolkit's attitude and the integrated gyro drift apart: a gyro bias, or a gyro that reads wrong".into(),
            Group::Attitude => "ARToolkit's attitude and the integrated gyro agree".into(),
        };
        if after {
            verdict = if bad {
                format!("still fails with the effects fitted: {verdict}")
            } else {
                "holds with the effects fitted".into()
            };
        }
        out.push(Check {
            what: g.name(free),
            moving: m,
            rest: r,
            floor,
            ratio,
            limit,
            pass: !bad,
            unit: g.unit().into(),
            verdict,
        });
    }
    out
}

/// Conservation and consistency checks of the nominal model.
pub fn checks(nominal: &Hypothesis, free: &[usize], any_thrust: bool) -> Vec<Check> {
    let ncol = nominal
        .rows
        .first()
        .and_then(|r| r.rows.first())
        .map(|r| r.x.len())
        .unwrap_or(0);
    group_checks(&nominal.rows, &vec![0.0; ncol], free, any_thrust, false)
}

/// Leave-one-run-out predictive score of a hypothesis, per row: for each
/// run, the chosen effects fitted on the others, then the held-out run's
/// Σ [(r/σ)² + ln σ²] (−2 ln L of a Gaussian up to a constant, each
/// hypothesis with its own noise levels, so that hypotheses whose rows
/// differ, as an encoder delay's or a clip's do, can be compared).
fn held_out_score(h: &Hypothesis, cands: &[Candidate]) -> f64 {
    let ncol: usize = cands.iter().map(|c| c.columns()).sum();
    let normals = select::normals(&h.rows, &h.sigma, ncol);
    let cols = select::columns(cands, &h.chosen);
    let runs = h.rows.len();
    let (mut total, mut n) = (0.0, 0usize);
    for r in 0..runs {
        let others: Vec<usize> = (0..runs).filter(|&x| x != r).collect();
        let Some(fit) = select::fit(&normals, &cols, &others) else {
            return f64::INFINITY;
        };
        let nr = &normals[r];
        let mut chi2 = nr.c;
        for (i, &ci) in cols.iter().enumerate() {
            chi2 -= 2.0 * fit.beta[i] * nr.h[ci];
            for (j, &cj) in cols.iter().enumerate() {
                chi2 += fit.beta[i] * nr.g[(ci, cj)] * fit.beta[j];
            }
        }
        let log_var: f64 = h.rows[r]
            .rows
            .iter()
            .map(|row| {
                h.sigma
                    .get(&(row.group, row.t.1 < 0.0))
                    .copied()
                    .unwrap_or(1.0)
                    .powi(2)
                    .ln()
            })
            .sum();
        total += chi2 + log_var;
        n += h.rows[r].rows.len();
    }
    total / n.max(1) as f64
}

/// Options of a diagnosis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Options {
    /// Selection thresholds.
    pub thresholds: Thresholds,
    /// Refine the motion effects by output error ([`refine`]); off by
    /// default: with measured torques the open-loop integration drifts with
    /// the current noise, and on the bundled data the refinement did not
    /// predict held-out runs better.
    pub output_error: bool,
}

/// A whole diagnosis of a folder.
#[derive(Debug, Clone)]
pub struct Diagnosis {
    /// Folder.
    pub dir: std::path::PathBuf,
    /// Experiment.
    pub experiment: crate::recording::Experiment,
    /// Vehicle.
    pub params: crate::params::Params,
    /// Runs used.
    pub runs: Vec<String>,
    /// Bad runs skipped.
    pub failures: Vec<(std::path::PathBuf, String)>,
    /// The identification.
    pub identification: Identification,
    /// Mismatches of the nominal model.
    pub located: Vec<locate::Span>,
    /// Mismatches that remain with the effects found.
    pub unexplained: Vec<locate::Span>,
    /// Conservation and consistency checks of the nominal model.
    pub checks: Vec<Check>,
    /// The output-error refinement of the motion effects, when any was found.
    pub refinement: Option<refine::Refinement>,
    /// Held-out chapter-4 residuals before and after.
    pub accelerations: Vec<augment::BeforeAfter>,
    /// Held-out integrated-position residuals before and after.
    pub positions: Vec<augment::BeforeAfter>,
    /// Per-run comparisons (held out), for figures.
    pub comparisons: Vec<augment::RunComparison>,
    /// The options used.
    pub options: Options,
    /// Things the user should know about the input (thrust recorded with no
    /// thruster configured, and so on).
    pub warnings: Vec<String>,
}

/// Diagnose a folder of runs.
pub fn diagnose_folder(
    dir: &std::path::Path,
    overrides: &crate::recording::ExperimentOverrides,
    default_params: &std::path::Path,
    opt: &Options,
    strict: bool,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<Diagnosis> {
    use anyhow::Context;
    use rayon::prelude::*;
    let experiment = crate::recording::resolve(dir, overrides, default_params)?;
    let params = experiment.load_params(dir)?;
    let paths = crate::recording::list_runs(dir)?;
    type ReadRun = (std::path::PathBuf, Result<(Recording, Model), String>);
    let read: Vec<ReadRun> = paths
        .par_iter()
        .map(|p| {
            let r = (|| -> Result<(Recording, Model), String> {
                let rec = crate::recording::read_run(p, &experiment.columns).map_err(|e| e.to_string())?;
                let (m, _) = crate::analysis::run_model(&params, &experiment, &rec)
                    .map_err(|e| format!("{}: {e}", p.display()))?;
                Ok((rec, m))
            })();
            (p.clone(), r)
        })
        .collect();
    let mut runs = Vec::new();
    let mut failures = Vec::new();
    for (p, r) in read {
        match r {
            Ok(x) => runs.push(x),
            Err(e) => failures.push((p, e)),
        }
    }
    // Only the --strict rule here: the diagnosis's own minimum (two good
    // runs, with the skipped ones listed) is checked below.
    if strict {
        crate::recording::check_run_failures(dir, &failures, runs.len(), true, "read")?;
    }
    anyhow::ensure!(
        runs.len() >= 2,
        "{}: a diagnosis needs at least two good runs (cross-validation holds one out); found {}{}",
        dir.display(),
        runs.len(),
        failures
            .iter()
            .map(|f| format!("\n  skipped {}", f.1))
            .collect::<String>()
    );
    let mut id = identify(&runs, &params, &experiment.thrusters, &opt.thresholds);
    let refinement = if opt.output_error {
        refine::refine(&runs, &params, &experiment, &id.found)
    } else {
        None
    };
    if let Some(r) = &refinement {
        r.apply(&mut id.found);
    }
    let free = runs[0].1.free_joints().to_vec();
    let any_thrust = runs.iter().any(|(r, _)| r.thrust.iter().any(|f| *f != 0.0)) && !experiment.thrusters.is_empty();
    let checks = checks(&id.nominal, &free, any_thrust);

    // Held out: for each run, the chosen effects' parameters refitted without it.
    let h = &id.hypothesis;
    let ncol: usize = id.candidates.iter().map(|c| c.columns()).sum();
    let normals = select::normals(&h.rows, &h.sigma, ncol);
    let cols = select::columns(&id.candidates, &h.chosen);
    let all: Vec<usize> = (0..runs.len()).collect();
    let comparisons: Vec<anyhow::Result<augment::RunComparison>> = (0..runs.len())
        .into_par_iter()
        .map(|r| {
            let others: Vec<usize> = all.iter().copied().filter(|&x| x != r).collect();
            let fit = select::fit(&normals, &cols, &others).context("held-out fit")?;
            let mut effects = Vec::new();
            let mut pos = 0;
            for &ci in &h.chosen {
                let c = &id.candidates[ci];
                let k = c.columns();
                effects.push(c.effect(&fit.beta[pos..pos + k], params.file.imu.at));
                pos += k;
            }
            effects.extend(
                id.fitted()
                    .filter(|f| matches!(f.effect, Effect::EncoderDelay { .. } | Effect::CurrentClip { .. }))
                    .map(|f| f.effect),
            );
            if let Some(rf) = &refinement {
                effects = rf.held_out_effects(r, &effects);
            }
            let aug = augment::Augmented::new(&params, &effects);
            let c = augment::compare_run(&params, &aug, &experiment, &runs[r].0);
            progress();
            c
        })
        .collect();
    let comparisons = comparisons.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
    let nominal_analyses: Vec<crate::analysis::RunAnalysis> = comparisons.iter().map(|c| c.nominal.clone()).collect();
    let augmented_analyses: Vec<crate::analysis::RunAnalysis> =
        comparisons.iter().map(|c| c.augmented.clone()).collect();
    // Noise in motion that the quiet span cannot show, and a floor for
    // noise-free recordings (1 % of the accelerometer's and of each
    // angular channel's RMS in motion).
    let quant: Vec<Vec<f64>> = runs
        .par_iter()
        .map(|(rec, m)| {
            let locks: Vec<(usize, f64)> = experiment.lock_angles(rec).iter().map(|l| (l.0, l.1)).collect();
            locate::quantization_noise(m, &locks, &experiment.thrusters, rec)
        })
        .collect();
    let nch = nominal_analyses.first().map(|a| a.channels.len()).unwrap_or(0);
    let pooled: Vec<f64> = (0..nch)
        .map(|c| (quant.iter().filter_map(|q| q.get(c)).map(|v| v * v).sum::<f64>() / quant.len().max(1) as f64).sqrt())
        .collect();
    let accel_rms = {
        let v: Vec<f64> = runs
            .iter()
            .flat_map(|(r, _)| r.accel_x.iter().chain(r.accel_y.iter()).copied())
            .filter(|x| x.is_finite())
            .collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    let floors: Vec<f64> = (0..nch)
        .map(|c| {
            let id = &nominal_analyses[0].channels[c].id;
            if id.starts_with("cm_") {
                0.01 * accel_rms
            } else {
                let v: Vec<f64> = nominal_analyses
                    .iter()
                    .flat_map(|a| a.channels[c].observed.iter().copied())
                    .filter(|x| x.is_finite())
                    .collect();
                0.01 * (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
            }
        })
        .collect();
    let located = locate::locate(&nominal_analyses, &pooled, &floors);
    let unexplained = locate::locate(&augmented_analyses, &pooled, &floors);
    let (accelerations, positions) = augment::summarize(&comparisons);
    let mut warnings = Vec::new();
    let thrusting: Vec<String> = runs
        .iter()
        .filter(|(r, _)| r.thrust.iter().any(|f| f.is_finite() && *f != 0.0))
        .map(|(r, _)| crate::analysis::run_name(&r.source))
        .collect();
    if experiment.thrusters.is_empty() && !thrusting.is_empty() {
        warnings.push(format!(
            "field 8 records thrust in {} run(s) ({}) but no thruster is configured, so the model leaves the thrust out and it will look like missing physics; give --thrusters or --experiment thruster",
            thrusting.len(),
            thrusting.join(", ")
        ));
    }
    Ok(Diagnosis {
        dir: dir.to_path_buf(),
        experiment,
        params,
        runs: runs.iter().map(|(r, _)| crate::analysis::run_name(&r.source)).collect(),
        failures,
        identification: id,
        located,
        unexplained,
        checks,
        refinement,
        accelerations,
        positions,
        comparisons,
        options: *opt,
        warnings,
    })
}
