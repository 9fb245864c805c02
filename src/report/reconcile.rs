//! The numbers that make §4.6 and the diagnosis one story.
//!
//! §4.6 fits one scale on the recorded torques and finds it below one
//! (torques read high); the diagnosis finds the torque constants above the
//! nominal (torques read low). Both are fits of the same runs, so the page
//! must say which is right and why the other differs. The scale is fitted
//! to an integration of a model *without* the friction and drag, so it
//! absorbs them. This module measures that with the same fit three ways:
//! on the bundled runs (§4.6's number), on runs simulated with no effect
//! (`data/clean`: the fit itself is unbiased when nothing is missing), and
//! on the bundled runs with every effect the diagnosis found except the
//! torque constants in the model (what is left for the scale is the torque
//! constant alone). It also times the joints' motion under the thesis's PD
//! law against the recording, which §4.6's figures show and the thesis's
//! text does not say.

use crate::diagnose::Diagnosis;
use crate::diagnose::augment::Augmented;
use crate::effects::Effect;
use crate::integrate::folder::{Choice, FolderIntegration};
use crate::integrate::{IntegrateOptions, prepare};
use rayon::prelude::*;

/// The median as §4.6's verdict takes it (the upper one of an even count),
/// so that the numbers quoted here are the numbers printed there.
pub use crate::stats::robust::upper_median as median;

/// A torque-scale fit over a folder: medians over its runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleFit {
    /// Median fitted scale s (τ = s k_τ i).
    pub scale: f64,
    /// Median RMS joint-angle error at the fitted scale (rad).
    pub rms: f64,
    /// Runs fitted.
    pub runs: usize,
}

/// §4.6's torque-scale fit of a folder, as its verdict quotes it.
pub fn scale_of(f: &FolderIntegration) -> Option<ScaleFit> {
    let fits: Vec<_> = f.runs.iter().filter_map(|r| r.torque_scale.as_ref()).collect();
    if fits.is_empty() {
        return None;
    }
    Some(ScaleFit {
        scale: median(fits.iter().map(|s| s.params[0].value).collect()),
        rms: median(fits.iter().map(|s| s.rms).collect()),
        runs: fits.len(),
    })
}

/// §4.6's torque-scale fit (`integrate::fit::fit_torque_scale`) on every
/// run of a folder, without the rest of §4.6; runs that cannot be read or
/// integrated are left out.
pub fn scale_on(
    dir: &std::path::Path,
    overrides: &crate::recording::ExperimentOverrides,
    default_params: &std::path::Path,
) -> anyhow::Result<Option<ScaleFit>> {
    let experiment = crate::recording::resolve(dir, overrides, default_params)?;
    let params = experiment.load_params(dir)?;
    let opt = IntegrateOptions::default();
    let tol = opt.tolerances();
    let (paths, _copies) =
        crate::recording::folder::distinct_runs(&crate::recording::list_runs_for(dir, &experiment.columns)?);
    let fits: Vec<(f64, f64)> = paths
        .par_iter()
        .filter_map(|path| {
            let mut rec = crate::recording::read_run_in(dir, path, &experiment.columns).ok()?;
            let (model, _) = crate::analysis::run_model_repaired(&params, &experiment, &mut rec).ok()?;
            let p = prepare(&model, &experiment.thrusters, &rec, &opt).ok()?;
            let f = crate::integrate::fit::fit_torque_scale(&model, &p, &tol);
            (f.rms.is_finite() && f.n > 0).then(|| (f.params[0].value, f.rms))
        })
        .collect();
    Ok(summarize(&fits))
}

fn summarize(fits: &[(f64, f64)]) -> Option<ScaleFit> {
    if fits.is_empty() {
        return None;
    }
    Some(ScaleFit {
        scale: median(fits.iter().map(|f| f.0).collect()),
        rms: median(fits.iter().map(|f| f.1).collect()),
        runs: fits.len(),
    })
}

/// The effects the diagnosis found, less the torque constants.
pub fn effects_but_torque_constants(d: &Diagnosis) -> Vec<Effect> {
    // The model the diagnosis kept: the named effects and the ambiguous
    // ones beside them (fitted together; ambiguous only in attribution).
    d.identification
        .found
        .iter()
        .map(|f| f.effect)
        .chain(d.identification.ambiguous.iter().map(|a| a.found.effect))
        .filter(|e| !matches!(e, Effect::TorqueConstant { .. }))
        .collect()
}

/// The same one-parameter output-error fit as §4.6's
/// (`integrate::fit::fit_torque_scale`: Levenberg–Marquardt in log space
/// on the integrated joint angles), with `effects` in the model: the
/// diagnosis's augmented model, integrated with the recorded torques times
/// s. Runs that cannot be read or integrated are left out.
pub fn scale_with(d: &Diagnosis, effects: &[Effect]) -> Option<ScaleFit> {
    let aug = Augmented::new(&d.params, effects);
    let (paths, _copies) =
        crate::recording::folder::distinct_runs(&crate::recording::list_runs_for(&d.dir, &d.experiment.columns).ok()?);
    let opt = IntegrateOptions::default();
    let tol = opt.tolerances();
    let fits: Vec<(f64, f64)> = paths
        .par_iter()
        .filter_map(|path| {
            let mut rec = crate::recording::read_run_in(&d.dir, path, &d.experiment.columns).ok()?;
            let (model, _) = crate::analysis::run_model_repaired(&aug.params, &d.experiment, &mut rec).ok()?;
            let rec = aug.recording(&model, &rec);
            let p = prepare(&model, &d.experiment.thrusters, &rec, &opt).ok()?;
            let residuals = |u: &[f64]| -> Option<Vec<f64>> {
                let s = u[0].exp();
                let mut ps = p.clone();
                for tk in ps.torque.iter_mut() {
                    tk.iter_mut().for_each(|v| *v *= s);
                }
                let tr = aug.integrate(&model, &ps, &tol).ok()?;
                let mut r = Vec::new();
                for (k, qk) in tr.q.iter().enumerate() {
                    for (m, v) in qk.iter().enumerate() {
                        let rec = p.q[k][tr.first + m];
                        if rec.is_finite() {
                            r.push(v - rec);
                        }
                    }
                }
                r.iter().all(|x| x.is_finite()).then_some(r)
            };
            let (u, r, ..) = crate::integrate::fit::levenberg_marquardt(vec![0.0], &residuals);
            if r.is_empty() {
                return None;
            }
            let rms = (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
            Some((u[0].exp(), rms))
        })
        .collect();
    summarize(&fits)
}

/// The diagnosis's torque constants over the nominal ones: (joint, k_τ,
/// nominal, ratio).
pub fn torque_constant_ratios(d: &Diagnosis) -> Vec<(usize, f64, f64, f64)> {
    d.identification
        .found
        .iter()
        .filter_map(|f| match f.effect {
            Effect::TorqueConstant { joint, k_tau } => {
                let nominal = d.params.file.joints.get(joint - 1)?.torque_constant;
                Some((joint, k_tau, nominal, k_tau / nominal))
            }
            _ => None,
        })
        .collect()
}

/// How §4.6's scale and the diagnosis's torque constants compare, for one
/// experiment.
#[derive(Debug, Clone)]
pub struct Reconciliation {
    /// Experiment label ("1-DOF", …).
    pub label: String,
    /// Section id of §4.6 for it.
    pub alternate_id: String,
    /// Section id of its diagnosis.
    pub diagnose_id: String,
    /// The scale fitted on the bundled runs (§4.6).
    pub data: Option<ScaleFit>,
    /// The scale fitted on the clean runs (no effect), when they exist.
    pub clean: Option<ScaleFit>,
    /// The scale fitted with the diagnosis's other effects in the model.
    pub with_effects: Option<ScaleFit>,
    /// The labels of those effects.
    pub effects: Vec<String>,
    /// The diagnosis's torque constants: (joint, k_τ, nominal, ratio).
    pub k_tau: Vec<(usize, f64, f64, f64)>,
    /// The thesis's PD law against the recording: per free joint, (joint,
    /// median time to the target under the PD law, median recorded).
    pub pd_timing: Vec<(usize, f64, f64)>,
    /// Median RMS joint error of the thesis's PD law (rad).
    pub pd_rms: f64,
}

impl Reconciliation {
    /// Whether the scale with the other effects modelled matches the
    /// torque constants: within 5 % of every joint's k_τ/nominal, or of
    /// their range when the joints differ.
    pub fn agrees(&self) -> Option<bool> {
        let s = self.with_effects?.scale;
        if self.k_tau.is_empty() {
            return Some((s - 1.0).abs() <= 0.05);
        }
        let lo = self.k_tau.iter().map(|k| k.3).fold(f64::INFINITY, f64::min);
        let hi = self.k_tau.iter().map(|k| k.3).fold(f64::NEG_INFINITY, f64::max);
        Some(s >= 0.95 * lo && s <= 1.05 * hi)
    }
}

impl Reconciliation {
    /// Whether the thesis's PD law reproduces the recorded joints: every
    /// joint at its target within 25 % of the recorded time, and the joint
    /// angles within 0.05 rad RMS.
    pub fn pd_matches(&self) -> bool {
        self.pd_timing.iter().all(|(_, pd, rec)| (pd - rec).abs() <= 0.25 * rec) && self.pd_rms <= 0.05
    }
}

/// The fraction of the step left when a joint counts as at its target.
pub const AT_TARGET: f64 = 0.1;

/// The first time from line 101 at which `q` comes within [`AT_TARGET`] of
/// the step from `q0` to `target`; None if it never does.
pub fn time_to_target(t: &[f64], q: &[f64], q0: f64, target: f64) -> Option<f64> {
    let step = (target - q0).abs();
    if step < 1e-6 {
        return None;
    }
    t.iter()
        .zip(q)
        .find(|(_, v)| v.is_finite() && (**v - target).abs() <= AT_TARGET * step)
        .map(|(t, _)| *t)
}

/// Per free joint: (joint, median time to the target under the thesis's PD
/// law, median recorded), and the PD law's median RMS joint error.
pub fn pd_timing(f: &FolderIntegration) -> (Vec<(usize, f64, f64)>, f64) {
    let free = f.runs.first().map(|r| r.free_joints.clone()).unwrap_or_default();
    let mut out = Vec::new();
    for (k, &j) in free.iter().enumerate() {
        let (mut pd, mut rec) = (Vec::new(), Vec::new());
        for r in &f.runs {
            let Some(c) = r.results.iter().find(|c| c.choice == Choice::Pd) else {
                continue;
            };
            let tr = &c.trajectory;
            let (Some(q0), Some(target)) = (tr.q[k].first().copied(), r.q_ss.get(k).copied()) else {
                continue;
            };
            let t = &r.t[tr.first..];
            if let Some(x) = time_to_target(t, &tr.q[k], q0, target) {
                pd.push(x);
            }
            if let Some(x) = time_to_target(t, &r.q[k][tr.first..], q0, target) {
                rec.push(x);
            }
        }
        if !pd.is_empty() && !rec.is_empty() {
            out.push((j, median(pd), median(rec)));
        }
    }
    (out, crate::integrate::output::median_joint_error(f, Choice::Pd))
}

/// The section id of the reconciliation.
pub const ID: &str = "reconcile";

fn short(label: &str) -> String {
    label.replace("2-DOF with thruster actuation", "thruster")
}

fn list(recs: &[&Reconciliation], f: impl Fn(&Reconciliation) -> Option<String>) -> String {
    recs.iter()
        .filter_map(|r| f(r).map(|v| format!("{v} ({})", short(&r.label))))
        .collect::<Vec<_>>()
        .join(", ")
}

fn ratios(r: &Reconciliation) -> Option<String> {
    if r.k_tau.is_empty() {
        return None;
    }
    Some(
        r.k_tau
            .iter()
            .map(|(j, _, _, x)| format!("{x:.3} on joint {j}"))
            .collect::<Vec<_>>()
            .join(" and "),
    )
}

/// The reconciliation in two or three sentences, every number from the fits;
/// None without §4.6's scale.
pub fn sentence(recs: &[Reconciliation]) -> Option<String> {
    let have: Vec<&Reconciliation> = recs.iter().filter(|r| r.data.is_some()).collect();
    if have.is_empty() {
        return None;
    }
    let data = list(&have, |r| r.data.map(|s| format!("{:.3}", s.scale)));
    let mut out =
        format!("§4.6's best single scale on the recorded torques is {data}: below one, as if the torques read high.");
    let k = list(&have, ratios);
    if !k.is_empty() {
        out += &format!(" The diagnosis finds the torque constants at {k} times the nominal: the torques read low.");
    }
    let clean = list(&have, |r| r.clean.map(|s| format!("{:.3}", s.scale)));
    let with = list(&have, |r| r.with_effects.map(|s| format!("{:.3}", s.scale)));
    let all_agree = have.iter().all(|r| r.agrees() == Some(true));
    if with.is_empty() {
        return Some(out);
    }
    if all_agree {
        out += " The scale absorbs what §4.6's model lacks:";
        if !clean.is_empty() {
            out += &format!(
                " the same fit gives {clean} on runs simulated with no effect (data/clean: the fit is unbiased when nothing is missing), and"
            );
        }
        out += &format!(
            " {with} once the diagnosed friction and drag are in the model, which is the diagnosed k_τ/nominal. The two analyses agree; the scale below one is the unmodelled friction and drag, not the torque constant."
        );
    } else {
        out += &format!(
            " With the diagnosed friction and drag in the model the same fit gives {with}, which does not match the diagnosed k_τ/nominal within 5 %: the two analyses still disagree, and one of them misses something."
        );
    }
    Some(out)
}

fn span(v: &[f64]) -> Option<String> {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        None
    } else if format!("{lo:.3}") == format!("{hi:.3}") {
        Some(format!("{lo:.3}"))
    } else {
        Some(format!("{lo:.3}–{hi:.3}"))
    }
}

/// The reconciliation in two sentences, with ranges over the experiments,
/// for the findings; None without §4.6's scale.
pub fn short_sentence(recs: &[Reconciliation]) -> Option<String> {
    let get = |f: &dyn Fn(&Reconciliation) -> Option<f64>| -> Vec<f64> { recs.iter().filter_map(f).collect() };
    let data = span(&get(&|r| r.data.map(|s| s.scale)))?;
    let k: Vec<f64> = recs.iter().flat_map(|r| r.k_tau.iter().map(|k| k.3)).collect();
    let mut out = format!("§4.6's best torque scale, {data}, says the recorded torques read high");
    match span(&k) {
        Some(k) => out += &format!("; the diagnosis's torque constants, {k} × nominal, that they read low."),
        None => out += ".",
    }
    let Some(with) = span(&get(&|r| r.with_effects.map(|s| s.scale))) else {
        return Some(out);
    };
    let clean = span(&get(&|r| r.clean.map(|s| s.scale)));
    if recs
        .iter()
        .filter(|r| r.data.is_some())
        .all(|r| r.agrees() == Some(true))
    {
        out += &format!(
            " The scale absorbs the friction and drag that §4.6's model lacks: the same fit gives {with} with the diagnosed friction and drag in the model{}. The diagnosis stands: the torques read low.",
            clean
                .map(|c| format!(", and {c} on runs simulated with no effect"))
                .unwrap_or_default()
        );
    } else {
        out += &format!(
            " With the diagnosed friction and drag in the model the same fit gives {with}, not the diagnosed torque constants: the two analyses still disagree."
        );
    }
    Some(out)
}

fn fit_cell(s: Option<ScaleFit>) -> String {
    s.map(|s| format!("{:.3} ({:.4} rad)", s.scale, s.rms))
        .unwrap_or_else(|| "—".into())
}

/// The section with the numbers: the torque-scale fits three ways beside
/// the diagnosed torque constants, and the thesis's PD law timed against
/// the recordings.
pub fn section(recs: &[Reconciliation]) -> super::Section {
    use super::{Block, Inline};
    let mut blocks = Vec::new();
    if let Some(s) = sentence(recs) {
        blocks.push(Block::Paragraph(s));
    }
    blocks.push(Block::Paragraph(
        "The torque-scale fit is §4.6's: one factor s on the recorded torques (τ = s k_τ i), chosen by Levenberg–Marquardt so that the equations of motion, integrated from the state before the maneuver, match the recorded joint angles; medians over the runs, with the median RMS joint-angle error left at the fitted scale. The scale is the fit's only free parameter, so whatever the model lacks ends up in it; the error it leaves shows how much is lacking.".into(),
    ));
    blocks.push(Block::Table {
        header: [
            "experiment",
            "bundled runs (§4.6)",
            "data/clean, no effect",
            "bundled runs, with the diagnosed effects but k_τ",
            "diagnosed k_τ / nominal",
        ]
        .map(String::from)
        .to_vec(),
        rows: recs
            .iter()
            .map(|r| {
                vec![
                    r.label.clone(),
                    fit_cell(r.data),
                    fit_cell(r.clean),
                    fit_cell(r.with_effects),
                    ratios(r).unwrap_or_else(|| "—".into()),
                ]
            })
            .collect(),
    });
    for r in recs.iter().filter(|r| !r.effects.is_empty()) {
        blocks.push(Block::Rich(vec![
            Inline::Text(format!(
                "{}: the effects in the model for the third column: {}; from ",
                r.label,
                r.effects.join(", ")
            )),
            Inline::Link("its diagnosis".into(), format!("#{}", r.diagnose_id)),
            Inline::Text(".".into()),
        ]));
    }
    blocks.push(Block::Paragraph(format!(
        "The thesis's PD law (§4.6: τ₁ = −7 q̇₁ − 125 (q₁ − q₁ss), τ₂ = −8 q̇₂ − 80 (q₂ − q₂ss)) against the recordings: the time from line 101 at which each joint first comes within {:.0} % of its step from its target (the recording's steady state), medians over the runs. The thesis wrote that its law's rise time is very much in line with the experimental data; on these runs {}.",
        100.0 * AT_TARGET,
        if recs.iter().all(|r| r.pd_matches()) {
            "it is (within 25 % of the recorded time, and 0.05 rad RMS)"
        } else {
            "it is not"
        }
    )));
    blocks.push(Block::Table {
        header: [
            "experiment",
            "joint",
            "thesis's PD law (s)",
            "recorded (s)",
            "PD law's joint RMS error (rad)",
        ]
        .map(String::from)
        .to_vec(),
        rows: recs
            .iter()
            .flat_map(|r| {
                r.pd_timing.iter().map(move |(j, pd, rec)| {
                    vec![
                        r.label.clone(),
                        j.to_string(),
                        format!("{pd:.2}"),
                        format!("{rec:.2}"),
                        format!("{:.4}", r.pd_rms),
                    ]
                })
            })
            .collect(),
    });
    super::Section {
        id: ID.into(),
        heading: "§4.6 against the diagnosis: the torque scale, the torque constants and the PD law".into(),
        blocks,
    }
}

/// A paragraph for a §4.6 section: the thesis's PD law timed against the
/// recording, plainly.
pub fn pd_paragraph(r: &Reconciliation) -> Option<super::Block> {
    if r.pd_timing.is_empty() {
        return None;
    }
    let t: Vec<String> = r
        .pd_timing
        .iter()
        .map(|(j, pd, rec)| {
            format!(
                "joint {j} within {:.0} % of its target after {pd:.2} s, where the recorded joint takes {rec:.2} s",
                100.0 * AT_TARGET
            )
        })
        .collect();
    let early = r.pd_timing.iter().all(|(_, pd, rec)| pd < rec);
    let text = if r.pd_matches() {
        format!(
            "The thesis's PD law reproduces the recorded joints: it brings {} (medians over the runs), and misses the recorded angles by {:.4} rad RMS. ",
            t.join(", "),
            r.pd_rms
        )
    } else {
        format!(
            "The thesis's PD law does not reproduce the recorded joints: it brings {} (medians over the runs), and misses the recorded angles by {:.4} rad RMS. The thesis read its figures as a match; in the figures with pd torques below the integrated joints arrive {}. ",
            t.join(", "),
            r.pd_rms,
            if early { "too early" } else { "at the wrong time" }
        )
    };
    Some(super::Block::Rich(vec![
        super::Inline::Text(text),
        super::Inline::Link(
            "Compared with the torque scale and the diagnosis.".into(),
            format!("#{ID}"),
        ),
    ]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_to_target_is_the_first_entry_into_the_band() {
        let t: Vec<f64> = (0..11).map(|i| i as f64 * 0.1).collect();
        let q: Vec<f64> = t.iter().map(|t| (t * 2.0).min(1.0)).collect();
        // From 0 to 1: within 0.1 of 1 first at q = 0.9... the step hits 1.0 at t = 0.5
        // and q = 0.9 at t = 0.45, between lines, so the first line in the band is t = 0.5.
        assert_eq!(time_to_target(&t, &q, 0.0, 1.0), Some(0.5));
        assert_eq!(time_to_target(&t, &q, 0.0, 3.0), None);
        assert_eq!(time_to_target(&t, &q, 1.0, 1.0), None);
        assert_eq!(median(vec![3.0, 1.0, f64::NAN, 2.0, 4.0]), 3.0);
    }
}
