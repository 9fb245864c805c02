//! The evidence an effect must show before it is named.
//!
//! Residuals are autocorrelated, runs are not independent draws of each
//! line, and the model's form is never exact. So an effect's uncertainty is
//! the larger of the fit's and a jackknife over runs, with a model-form
//! floor added: the spread of its estimate when the rows are built in
//! other, equally defensible forms (another window, another low-speed band
//! for the friction's sign, a CM velocity that is one straight line per
//! run). An effect is named only if
//!
//! * it is significant with that uncertainty;
//! * it exceeds its floor (the report states the floor: "tilts below
//!   0.3 mrad are not told from the drag model's error on these maneuvers");
//! * an external effect (drag, tilt) survives the exact output-error refit
//!   of its companions ([`crate::diagnose::select::external`]): dropping it and refitting the
//!   others by propagating the base must make the held-out runs' attitude
//!   and positions worse;
//! * a joint or inertia effect improves the held-out runs' integrated
//!   positions (§4.6) on its own channel.
//!
//! Otherwise it is ambiguous, and the report says so, with the alternatives.

pub mod found;
#[cfg(test)]
mod tests;

use crate::diagnose::candidates::{Candidate, Kind};
use crate::diagnose::rows::{RowForm, RunRows, RunSignals};
use crate::diagnose::select::external::{ExtParam, ExternalProblem, vetoes};
use crate::diagnose::select::hypothesis::Hypothesis;
use crate::diagnose::select::{self, Thresholds};
use crate::diagnose::{Clip, parameter_names};
use crate::effects::Effect;
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::BasePath;
use crate::recording::{Experiment, Recording};
pub use found::{Ambiguous, Found};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::collections::BTreeMap;

/// Signals for a delay and a clip, with each run's CM velocities.
pub type SignalsWith<'a> = dyn Fn(usize, Option<Clip>, &[Option<Vec<Vec2>>]) -> Vec<RunSignals> + Sync + 'a;

/// One run's position-level sums of squares: with every effect, and with
/// each joint effect left out.
type RunSse = Option<(Vec<f64>, Vec<Vec<f64>>)>;

/// What the evidence functions read.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    /// Runs with their models.
    pub runs: &'a [(Recording, Model)],
    /// The vehicle.
    pub params: &'a crate::params::Params,
    /// The experiment.
    pub experiment: &'a Experiment,
    /// Candidates.
    pub cands: &'a [Candidate],
    /// The runs' base paths.
    pub paths: &'a [BasePath],
    /// Thrusters.
    pub thrusters: &'a [u32],
    /// The hypothesis whose chosen effects are examined.
    pub hypothesis: &'a Hypothesis,
    /// Its signals.
    pub signals: &'a [RunSignals],
    /// Rows from signals in a form.
    pub build: &'a (dyn Fn(&[RunSignals], &RowForm) -> Vec<RunRows> + Sync),
    /// Signals for a delay and a clip, with CM velocities.
    pub sig_with: &'a SignalsWith<'a>,
    /// The CM velocities the rows use.
    pub v_cm: &'a [Option<Vec<Vec2>>],
    /// Thresholds.
    pub thresholds: &'a Thresholds,
}

/// Held-out evidence at the position level.
#[derive(Debug, Clone, Serialize)]
pub struct PositionEvidence {
    /// What was compared.
    pub what: String,
    /// Sum over held-out runs with the effect.
    pub with: f64,
    /// The same without it.
    pub without: f64,
    /// Runs it improves.
    pub runs_improved: usize,
    /// Runs compared.
    pub runs: usize,
    /// Whether it improves the sum and at least half the runs.
    pub improves: bool,
}

/// The evidence behind one effect.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Evidence {
    /// Per parameter: the fit's σ (weighted least squares, Birge-scaled).
    pub sigma_formal: Vec<f64>,
    /// Per parameter: the jackknife over runs.
    pub sigma_jackknife: Vec<f64>,
    /// Per parameter: the model-form floor (largest change under another form).
    pub floor: Vec<f64>,
    /// The form that sets the floor.
    pub floor_cause: String,
    /// Per parameter: the honest σ, √(max(formal², jackknife²) + floor²).
    pub sigma_honest: Vec<f64>,
    /// Significance with the honest σ (Mahalanobis for two parameters).
    pub z_honest: f64,
    /// The exact output-error refit's estimate (external effects).
    pub exact: Option<Vec<f64>>,
    /// Whether it survives the exact refit of its companions.
    pub survives_exact: Option<bool>,
    /// Held-out evidence at the position level.
    pub position: Option<PositionEvidence>,
}

/// The alternative forms of the rows, with what each stands for.
pub fn alternative_forms() -> Vec<(String, RowForm)> {
    let d = RowForm::default();
    vec![
        (
            "the window of the momentum rows".into(),
            RowForm {
                window: 30,
                ramp: 6,
                ..d
            },
        ),
        (
            "the friction's low-speed band".into(),
            RowForm {
                band: 0.15,
                sign_half_window: 10,
                ..d
            },
        ),
        (
            "the drag model (one CM velocity per run instead of the propagated one)".into(),
            RowForm {
                model_cm_velocity: false,
                ..d
            },
        ),
    ]
}

/// Least ratio of an effect's size to its model-form floor for it to be named.
pub const FLOOR_FACTOR: f64 = 3.0;

pub use crate::stats::rules::MIN_Z_HONEST;

fn positions_of(cands: &[Candidate], chosen: &[usize], ci: usize) -> Vec<usize> {
    let cols = select::columns(cands, chosen);
    let mine = select::columns(cands, &[ci]);
    mine.iter().filter_map(|c| cols.iter().position(|x| x == c)).collect()
}

/// Mahalanobis norm of `beta` with covariance `cov`.
fn mahalanobis(beta: &[f64], cov: &DMatrix<f64>) -> f64 {
    let k = beta.len();
    let v = DVector::from_column_slice(beta);
    match cov.clone().try_inverse() {
        Some(inv) if k > 0 => (v.transpose() * inv * v)[(0, 0)].max(0.0).sqrt(),
        _ => 0.0,
    }
}

/// Runs a jackknife over runs needs: with fewer, its σ is not computed
/// (the fit's σ and the model-form floor stand alone, and the report says
/// "—").
pub const MIN_JACKKNIFE_RUNS: usize = 3;

/// The uncertainty evidence of every chosen candidate: fit, jackknife and
/// floor under the alternative forms.
pub fn evidence_for(ctx: &Context, forms: &[(String, RowForm)]) -> BTreeMap<usize, Evidence> {
    let h = ctx.hypothesis;
    let cands = ctx.cands;
    // (a joint hypothesis's rows carry the library's columns after the
    // candidates', fitted in every fit: `forced`)
    let ncol = h.beta_full.len();
    let cols = h.cols(cands);
    let n = h.rows.len();
    let mut out = BTreeMap::new();
    if cols.is_empty() {
        return out;
    }
    let normals = h.normals(ncol);
    let all: Vec<usize> = (0..n).collect();
    let Some(fit) = select::fit(&normals, &cols, &all) else {
        return out;
    };
    let dof = (fit.n as f64 - cols.len() as f64).max(1.0);
    let birge = (fit.chi2 / dof).max(1.0);
    // Jackknife over runs.
    let loo: Vec<Vec<f64>> = (0..n)
        .filter_map(|r| {
            let others: Vec<usize> = all.iter().copied().filter(|&x| x != r).collect();
            select::fit(&normals, &cols, &others).map(|f| f.beta)
        })
        .collect();
    let k = cols.len();
    let jack_cov = if loo.len() >= MIN_JACKKNIFE_RUNS {
        let m = loo.len() as f64;
        let mean: Vec<f64> = (0..k).map(|i| loo.iter().map(|b| b[i]).sum::<f64>() / m).collect();
        DMatrix::from_fn(k, k, |i, j| {
            (m - 1.0) / m * loo.iter().map(|b| (b[i] - mean[i]) * (b[j] - mean[j])).sum::<f64>()
        })
    } else {
        DMatrix::zeros(k, k)
    };
    // Alternative forms, each with its rows' own noise levels (a longer
    // window integrates more noise into each row, and the bounded friction
    // inside its band is weighed against the rows' own noise) and its own
    // statistical uncertainty (Birge-scaled), so that a form whose rows
    // hold less of an effect's information is not read as a change of form.
    let mut alt: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    for (name, form) in forms {
        let rows = (ctx.build)(ctx.signals, form);
        let sigma = select::noise_levels(&rows, &h.beta_full);
        let nm = select::normals(&rows, &sigma, ncol, &h.beta_full);
        if let Some(f) = select::fit(&nm, &cols, &all) {
            let b = (f.chi2 / (f.n as f64 - cols.len() as f64).max(1.0)).max(1.0);
            let sd = (0..cols.len()).map(|i| (f.cov[(i, i)] * b).max(0.0).sqrt()).collect();
            alt.push((name.clone(), f.beta, sd));
        }
    }
    for &ci in &h.chosen {
        let pos = positions_of(cands, &h.chosen, ci);
        let beta: Vec<f64> = pos.iter().map(|&p| fit.beta[p]).collect();
        let sigma_formal: Vec<f64> = pos.iter().map(|&p| (fit.cov[(p, p)] * birge).sqrt()).collect();
        // Fewer runs than the jackknife needs: no jackknife σ (NaN, shown
        // as "—" and null), never a 0 that reads as a measured one.
        let sigma_jackknife: Vec<f64> = pos
            .iter()
            .map(|&p| {
                if loo.len() >= MIN_JACKKNIFE_RUNS {
                    jack_cov[(p, p)].max(0.0).sqrt()
                } else {
                    f64::NAN
                }
            })
            .collect();
        let mut floor = vec![0.0; pos.len()];
        let mut cause = String::new();
        let mut worst = 0.0;
        // A refit in another form weighs the same data differently, so it
        // differs by some noise even when the form does not matter: only the
        // change beyond the statistical uncertainty is the form's.
        let stat: Vec<f64> = (0..pos.len())
            .map(|i| sigma_formal[i].max(sigma_jackknife[i]))
            .collect();
        for (name, b, sd) in &alt {
            let d: Vec<f64> = pos
                .iter()
                .enumerate()
                .map(|(i, &p)| {
                    ((b[p] - fit.beta[p]).powi(2) - stat[i].max(sd[p]).powi(2))
                        .max(0.0)
                        .sqrt()
                })
                .collect();
            let size = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            for (f, x) in floor.iter_mut().zip(&d) {
                *f = f64::max(*f, *x);
            }
            if size > worst {
                worst = size;
                cause = name.clone();
            }
        }
        // The friction law: a friction estimate without its companion
        // moves when the companion is fitted beside it.
        if let Some((d, name)) =
            crate::diagnose::select::friction::law_floor(cands, &cols, &normals, ci, fit.beta[pos[0]], stat[0])
        {
            floor[0] = floor[0].max(d);
            if d > worst {
                cause = name;
            }
        }
        let sigma_honest: Vec<f64> = (0..pos.len())
            .map(|i| (sigma_formal[i].powi(2).max(sigma_jackknife[i].powi(2)) + floor[i].powi(2)).sqrt())
            .collect();
        // The covariance for the significance: fit or jackknife, whichever
        // is larger, and the floor.
        let kk = pos.len();
        let fcov = DMatrix::from_fn(kk, kk, |a, b| fit.cov[(pos[a], pos[b])] * birge);
        let jcov = DMatrix::from_fn(kk, kk, |a, b| jack_cov[(pos[a], pos[b])]);
        let mut cov = if jcov.trace() > fcov.trace() { jcov } else { fcov };
        for i in 0..kk {
            cov[(i, i)] += floor[i] * floor[i];
        }
        out.insert(
            ci,
            Evidence {
                sigma_formal,
                sigma_jackknife,
                floor,
                floor_cause: cause,
                sigma_honest,
                z_honest: mahalanobis(&beta, &cov),
                exact: None,
                survives_exact: None,
                position: None,
            },
        );
    }
    out
}

/// The gate's verdict.
pub struct Gate {
    /// The candidates named.
    pub named: Vec<usize>,
    /// The ones not named, with why.
    pub ambiguous: Vec<Ambiguous>,
    /// The floors the report states.
    pub floors: Vec<String>,
    /// The forms the floors were measured with.
    pub floor_forms: Vec<(String, RowForm)>,
    /// Evidence per chosen candidate.
    pub evidence: BTreeMap<usize, Evidence>,
    /// The chosen candidates that a force outside the vocabulary explains
    /// as well: they leave the model the adequacy checks use, so that the
    /// force is characterised instead.
    pub challenged: Vec<usize>,
}

/// The primary position channel of a joint or inertia effect: index into
/// [`crate::diagnose::augment::position_sse`]'s output (0–2 base, 3.. free joints).
fn position_channel(c: &Candidate) -> Option<usize> {
    match c.kind {
        Kind::JointViscous(k) | Kind::JointCoulomb(k) | Kind::TorqueConstant(k) => Some(3 + k),
        Kind::Inertia(0) => Some(2),
        Kind::Inertia(b) => Some(3 + b - 1),
        _ => None,
    }
}

fn unit_of(c: &Candidate) -> &'static str {
    match c.kind {
        Kind::JointViscous(_) => "N m s/rad",
        Kind::JointCoulomb(_) => "N m",
        Kind::TorqueConstant(_) => "N m/A",
        Kind::PuckDrag => "N s/m",
        Kind::TableTilt => "m/s²",
        Kind::ImuOffset => "m",
        Kind::GyroBias => "rad/s",
        Kind::Inertia(_) => "kg m²",
        Kind::ThrustScale => "",
        Kind::Mass(_) => "kg",
        Kind::JointOffset(_) => "rad",
    }
}

/// The floor in the report's words.
fn floor_sentence(c: &Candidate, e: &Evidence) -> Option<String> {
    let f = e.floor.iter().map(|x| x * x).sum::<f64>().sqrt() * FLOOR_FACTOR;
    if f.is_nan() || f <= 0.0 || e.floor_cause.is_empty() {
        return None;
    }
    let size = match c.kind {
        Kind::TableTilt => format!(
            "tilts below {:.2} mrad",
            1e3 * f / crate::recording::units::STANDARD_GRAVITY
        ),
        Kind::GyroBias => format!("gyro biases below {:.3} deg/s", f.to_degrees()),
        _ => format!("{} below {:.3e} {}", c.label, f, unit_of(c)),
    };
    Some(format!(
        "{size} are not distinguishable from {} on these maneuvers",
        e.floor_cause
    ))
}

/// Decide which chosen candidates are named.
pub fn gate(ctx: &Context) -> Gate {
    let h = ctx.hypothesis;
    let cands = ctx.cands;
    let forms = alternative_forms();
    let mut ev = evidence_for(ctx, &forms);
    exact_external_refit(ctx, &mut ev);
    held_out_joint_positions(ctx, &mut ev);
    // A change of model form for the effects on the base: replaced by a
    // force outside the vocabulary (constant in the Table or the body
    // frame, or a spring to an anchor), does the fit do as well?
    let challenged = challenge(ctx);
    // The verdicts.
    let mut named = Vec::new();
    let mut ambiguous = Vec::new();
    let mut floors = Vec::new();
    let corr = correlations(h, cands);
    for &ci in &h.chosen {
        let c = &cands[ci];
        let e = ev.get(&ci).cloned().unwrap_or_default();
        let pos: Vec<usize> =
            positions_cols(cands, &h.chosen)[h.chosen.iter().position(|&x| x == ci).expect("chosen")].clone();
        let beta: Vec<f64> = pos.iter().map(|&p| h.fit.beta[p]).collect();
        let size = beta.iter().map(|b| b * b).sum::<f64>().sqrt();
        let floor = e.floor.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut reasons = Vec::new();
        if e.z_honest < MIN_Z_HONEST {
            reasons.push(format!(
                "its significance with the honest uncertainty (jackknife over runs and model-form floor) is {:.1}σ, below {MIN_Z_HONEST:.0}σ",
                e.z_honest
            ));
        }
        if size < FLOOR_FACTOR * floor {
            reasons.push(format!(
                "its size is within {FLOOR_FACTOR:.0}× the change that {} makes to it",
                e.floor_cause
            ));
        }
        if e.survives_exact == Some(false) {
            reasons.push("the exact refit of its companions (the base propagated along the recorded joints) does as well without it on held-out runs".into());
        } else if let Some(p) = &e.position
            && !p.improves
        {
            reasons.push(format!(
                "it does not improve {} ({} of {} runs better)",
                p.what, p.runs_improved, p.runs
            ));
        }
        if let Some(alt) = challenged.get(&ci) {
            reasons.push(format!(
                "a force outside the vocabulary ({alt}) explains the same rows as well or better, with as few parameters"
            ));
        }
        if let Some(s) = floor_sentence(c, &e) {
            floors.push(s);
        }
        if reasons.is_empty() {
            named.push(ci);
        } else {
            let effect = c.effect(&beta, ctx.params.file.imu.at);
            let mut alternatives: Vec<String> = corr
                .iter()
                .filter(|(a, b, r)| (*a == ci || *b == ci) && r.abs() > ALTERNATIVE_CORRELATION)
                .map(|(a, b, r)| {
                    let o = if *a == ci { *b } else { *a };
                    format!("{} (correlation {:+.2})", cands[o].label, r)
                })
                .collect();
            if !e.floor_cause.is_empty() && size < FLOOR_FACTOR * floor {
                alternatives.push(format!("an error in {}", e.floor_cause));
            }
            if let Some(alt) = challenged.get(&ci) {
                alternatives.push(format!("{alt} (outside the vocabulary)"));
            }
            let mut unc = BTreeMap::new();
            for (name, s) in parameter_names(&effect).into_iter().zip(&e.sigma_honest) {
                unc.insert(name.clone(), if name == "bias" { s.to_degrees() } else { *s });
            }
            ambiguous.push(Ambiguous {
                found: Found {
                    effect,
                    uncertainty: unc,
                    z: e.z_honest,
                    delta_chi2: h
                        .log
                        .iter()
                        .find(|s| s.candidate == ci)
                        .map(|s| s.delta_chi2)
                        .unwrap_or(f64::NAN),
                    cv: h
                        .log
                        .iter()
                        .find(|s| s.candidate == ci)
                        .map(|s| s.cv)
                        .unwrap_or((f64::NAN, f64::NAN)),
                    label: c.label.clone(),
                    evidence: e,
                    between_runs: None,
                },
                reasons,
                alternatives,
            });
        }
    }
    Gate {
        named,
        ambiguous,
        floors,
        floor_forms: forms,
        evidence: ev,
        challenged: challenged.keys().copied().collect(),
    }
}

/// The exact refit of the external effects (drag, tilt, thrust scale): the
/// base propagated along the recorded joints with the effects, each one's
/// veto on held-out runs.
fn exact_external_refit(ctx: &Context, ev: &mut BTreeMap<usize, Evidence>) {
    let h = ctx.hypothesis;
    let cands = ctx.cands;
    // The exact refit of the external effects.
    let ext_of = |ci: usize| match cands[ci].kind {
        Kind::PuckDrag => Some(ExtParam::Drag),
        Kind::TableTilt => Some(ExtParam::Tilt),
        Kind::ThrustScale => Some(ExtParam::ThrustScale),
        _ => None,
    };
    let ext_set: Vec<(usize, ExtParam)> = h.chosen.iter().filter_map(|&ci| ext_of(ci).map(|p| (ci, p))).collect();
    if !ext_set.is_empty() {
        let cols = select::columns(cands, &h.chosen);
        let c_hat = h
            .chosen
            .iter()
            .zip(positions_cols(cands, &h.chosen))
            .find(|(ci, _)| cands[**ci].kind == Kind::PuckDrag)
            .map(|(_, p)| h.fit.beta[p[0]])
            .unwrap_or(0.0);
        let _ = cols;
        let models: Vec<Model> = ctx.runs.iter().map(|(_, m)| m.clone()).collect();
        if let Some(problem) = ExternalProblem::new(&models, ctx.paths, ctx.thrusters, 2.0 * c_hat.max(0.0)) {
            let set: Vec<ExtParam> = ext_set.iter().map(|(_, p)| *p).collect();
            let (fit, vs) = vetoes(&problem, &set);
            for (ci, p) in &ext_set {
                let v = vs.iter().find(|v| v.param == *p);
                if let Some(e) = ev.get_mut(ci) {
                    e.exact = Some(match p {
                        ExtParam::Drag => vec![fit.drag],
                        ExtParam::Tilt => fit.tilt.to_vec(),
                        ExtParam::ThrustScale => vec![fit.thrust_scale],
                    });
                    if let Some(v) = v {
                        e.survives_exact = Some(v.survives);
                        e.position = Some(PositionEvidence {
                            what:
                                "the held-out runs' camera attitude and position, base propagated with the effects (χ²)"
                                    .into(),
                            with: v.with,
                            without: v.without,
                            runs_improved: v.runs_improved,
                            runs: v.runs,
                            improves: v.survives,
                        });
                    }
                }
            }
        }
    }
}

/// The held-out runs' integrated positions for the joint and inertia
/// effects: 0.3-s integrations with all effects against each one left out.
fn held_out_joint_positions(ctx: &Context, ev: &mut BTreeMap<usize, Evidence>) {
    let h = ctx.hypothesis;
    let cands = ctx.cands;
    use rayon::prelude::*;
    // The held-out runs' integrated positions for the joint and inertia effects.
    let joint: Vec<usize> = h
        .chosen
        .iter()
        .copied()
        .filter(|&ci| position_channel(&cands[ci]).is_some())
        .collect();
    if !joint.is_empty() {
        let ncol: usize = cands.iter().map(|c| c.columns()).sum();
        let normals = h.normals(ncol);
        let cols = select::columns(cands, &h.chosen);
        let n = ctx.runs.len();
        let extra: Vec<Effect> = whole_effects(h);
        // Per run: SSE with all effects, and with each joint effect left out.
        let per_run: Vec<RunSse> = (0..n)
            .into_par_iter()
            .map(|r| {
                let others: Vec<usize> = (0..n).filter(|&x| x != r).collect();
                let f = select::fit(&normals, &cols, &others)?;
                let effects = effects_of(cands, &h.chosen, &f.beta, ctx.params);
                let mut with_all = effects.clone();
                with_all.extend(extra.iter().copied());
                let rec = &ctx.runs[r].0;
                let base = crate::diagnose::augment::segment_sse(ctx.params, &with_all, ctx.experiment, rec)?;
                let mut without = Vec::new();
                for &ci in &joint {
                    let k = h.chosen.iter().position(|&c| c == ci).expect("chosen");
                    let mut e: Vec<Effect> = effects
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| *i != k)
                        .map(|(_, e)| *e)
                        .collect();
                    e.extend(extra.iter().copied());
                    without.push(crate::diagnose::augment::segment_sse(
                        ctx.params,
                        &e,
                        ctx.experiment,
                        rec,
                    )?);
                }
                Some((base, without))
            })
            .collect();
        for (j, &ci) in joint.iter().enumerate() {
            let ch = position_channel(&cands[ci]).expect("joint effect");
            let (mut with, mut without, mut improved, mut runs) = (0.0, 0.0, 0, 0);
            for (base, wo) in per_run.iter().flatten() {
                let (a, b) = (
                    base.get(ch).copied().unwrap_or(0.0),
                    wo[j].get(ch).copied().unwrap_or(0.0),
                );
                with += a;
                without += b;
                improved += (a < b) as usize;
                runs += 1;
            }
            if runs > 0
                && let Some(e) = ev.get_mut(&ci)
            {
                let names = ["base x", "base y", "attitude"];
                let what = if ch < 3 {
                    names[ch].to_string()
                } else {
                    format!("joint {}", ctx.runs[0].1.free_joints()[ch - 3])
                };
                e.position = Some(PositionEvidence {
                    what: format!(
                        "the held-out runs' {what} at the end of 0.3-s integrations with the recorded torques (sum of squares)"
                    ),
                    with,
                    without,
                    runs_improved: improved,
                    runs,
                    improves: with < without && 2 * improved >= runs,
                });
            }
        }
    }
}

/// An ambiguous effect lists as alternatives the chosen candidates its
/// parameters correlate with beyond this (|r|; a design choice since the
/// gate's first version, a8fedd5, not a measured one).
const ALTERNATIVE_CORRELATION: f64 = 0.5;

/// Column positions (within the chosen set's fit) of each chosen candidate.
fn positions_cols(cands: &[Candidate], chosen: &[usize]) -> Vec<Vec<usize>> {
    chosen.iter().map(|&ci| positions_of(cands, chosen, ci)).collect()
}

/// Pairwise correlations of the chosen candidates' first parameters.
fn correlations(h: &Hypothesis, cands: &[Candidate]) -> Vec<(usize, usize, f64)> {
    let pos = positions_cols(cands, &h.chosen);
    let mut v = Vec::new();
    for a in 0..h.chosen.len() {
        for b in a + 1..h.chosen.len() {
            let (i, j) = (pos[a][0], pos[b][0]);
            let r = h.fit.cov[(i, j)] / (h.fit.cov[(i, i)] * h.fit.cov[(j, j)]).sqrt();
            v.push((h.chosen[a], h.chosen[b], r));
        }
    }
    v
}

/// The vocabulary effects of a chosen set with fitted columns `beta`.
pub fn effects_of(cands: &[Candidate], chosen: &[usize], beta: &[f64], params: &crate::params::Params) -> Vec<Effect> {
    let mut out = Vec::new();
    let mut pos = 0;
    for &ci in chosen {
        let c = &cands[ci];
        let k = c.columns();
        out.push(c.effect(&beta[pos..pos + k], params.file.imu.at));
        pos += k;
    }
    out
}

/// The whole alternatives of a hypothesis (delay, clip) as effects.
pub fn whole_effects(h: &Hypothesis) -> Vec<Effect> {
    let mut v = Vec::new();
    if h.delay > 0 {
        v.push(Effect::EncoderDelay {
            samples: h.delay as u32,
        });
    }
    if let Some(c) = h.clip {
        v.push(Effect::CurrentClip { i_max: c.i_max });
    }
    v
}

/// Effects on the base that a force outside the vocabulary replaces as
/// well (by the information criterion on the rows' χ²): candidate →
/// the replacing term's name. Tested for the tilt, the thrust scale and
/// the link masses, whose signatures a force on the base can imitate.
fn challenge(ctx: &Context) -> BTreeMap<usize, String> {
    use crate::diagnose::rows::library::Term;
    let h = ctx.hypothesis;
    let cands = ctx.cands;
    let mut out = BTreeMap::new();
    let testable: Vec<usize> = h
        .chosen
        .iter()
        .copied()
        .filter(|&ci| matches!(cands[ci].kind, Kind::TableTilt | Kind::ThrustScale | Kind::Mass(_)))
        .collect();
    if testable.is_empty() {
        return out;
    }
    let models: Vec<&Model> = ctx.runs.iter().map(|(_, m)| m).collect();
    let free = models[0].free_joints().to_vec();
    let terms = [Term::TableForce, Term::BodyForce, Term::Spring, Term::BaseTorque];
    let rows = crate::diagnose::rows::library::extended(&h.rows, ctx.signals, &models, &terms, RowForm::default().ramp);
    let ncand: usize = cands.iter().map(|c| c.columns()).sum();
    let nlib: usize = terms.iter().map(|t| t.columns()).sum();
    let mut hint = h.beta_full.clone();
    hint.resize(ncand + nlib, 0.0);
    let normals = select::normals(&rows, &h.sigma, ncand + nlib, &hint);
    let all: Vec<usize> = (0..rows.len()).collect();
    let n_rows: usize = rows.iter().map(|r| r.rows.len()).sum();
    let ln = (n_rows as f64).ln();
    let base_cols = select::columns(cands, &h.chosen);
    let Some(full) = select::fit(&normals, &base_cols, &all) else {
        return out;
    };
    let term_cols = |k: usize| -> Vec<usize> {
        let off: usize = ncand + terms[..k].iter().map(|t| t.columns()).sum::<usize>();
        (off..off + terms[k].columns()).collect()
    };
    for &ci in &testable {
        let others: Vec<usize> = h.chosen.iter().copied().filter(|&x| x != ci).collect();
        let oc = select::columns(cands, &others);
        let k_e = cands[ci].columns() as f64;
        let score_e = full.chi2 + k_e * ln;
        // The best replacement: one term, or a force with the base torque.
        let mut best: Option<(f64, String)> = None;
        let mut sets: Vec<Vec<usize>> = (0..3).map(|k| vec![k]).collect();
        sets.push(vec![1, 3]);
        sets.push(vec![0, 1]);
        for set in sets {
            let mut cols = oc.clone();
            let mut k_l = 0.0;
            for &k in &set {
                cols.extend(term_cols(k));
                k_l += terms[k].columns() as f64;
            }
            let Some(f) = select::fit(&normals, &cols, &all) else {
                continue;
            };
            let score = f.chi2 + k_l * ln;
            if best.as_ref().is_none_or(|b| score < b.0) {
                let name = set
                    .iter()
                    .map(|&k| terms[k].name(&free))
                    .collect::<Vec<_>>()
                    .join(" and ");
                best = Some((score, name));
            }
        }
        if let Some((score, name)) = best
            && score <= score_e
        {
            out.insert(ci, name);
        }
    }
    out
}
