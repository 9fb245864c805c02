//! The effects of the joint fit judged beside the force outside the
//! vocabulary: the whole alternatives (an encoder delay, a clip) against
//! the joint fit without them, each linear effect by the rules of
//! evidence, and the joint model's physics checks.

use super::{OVERLAP, Setup, correlation_matrix, extend, joint_selection};
use crate::diagnose::candidates::Candidate;
use crate::diagnose::checks::{Check, group_checks};
use crate::diagnose::evidence::{self, Evidence};
use crate::diagnose::evidence::{Ambiguous, Found};
use crate::diagnose::parameter_names;
use crate::diagnose::rows::library::Term;
use crate::diagnose::rows::{RowForm, RunSignals};
use crate::diagnose::select::{self, hypothesis::Hypothesis};
use crate::math::Vec2;
use crate::model::Model;
use std::collections::BTreeMap;

/// The joint fit's setting: the vocabulary's setup with the force's terms.
pub(super) struct Joint<'a> {
    /// The vocabulary's setup.
    pub s: &'a Setup<'a>,
    /// The runs' models.
    pub models: &'a [&'a Model],
    /// The force's terms.
    pub terms: &'a [Term],
    /// The rows' form.
    pub form: &'a RowForm,
    /// The force's columns, fitted in every fit.
    pub forced: &'a [usize],
    /// The free joints.
    pub free: &'a [usize],
    /// Columns of the candidates (the force's follow).
    pub ncand: usize,
}

/// The whole alternatives chosen without the force, judged again beside
/// it as they were chosen: the joint fit with them against the joint fit
/// without, each with its own noise levels, and on held-out runs. One that
/// does not hold up is ambiguous, and `h` and `sigs` become the fit without
/// it.
pub(super) fn whole_beside(
    j: &Joint,
    best: &Hypothesis,
    h: &mut Hypothesis,
    sigs: &mut Vec<RunSignals>,
    v_cm: &[Option<Vec<Vec2>>],
) -> (Vec<Found>, Vec<Ambiguous>) {
    let s = j.s;
    let mut whole: Vec<Found> = Vec::new();
    let mut whole_ambiguous: Vec<Ambiguous> = Vec::new();
    if h.delay > 0 || h.clip.is_some() {
        let sig0 = (s.sig_with)(0, None, v_cm);
        let rows0 = extend(&(s.build)(&sig0, j.form), &sig0, j.models, j.terms, j.form);
        let n_rows: usize = rows0.iter().map(|r| r.rows.len()).sum();
        let h0 = joint_selection(
            s.cands,
            rows0,
            s.thresholds,
            j.forced,
            &Hypothesis {
                delay: 0,
                clip: None,
                ..best.clone()
            },
        );
        let gain = (h0.log_var_per_row - h.log_var_per_row) * n_rows as f64;
        let (cv0, cv1) = (
            crate::diagnose::select::forward::held_out_score(&h0, s.cands) * n_rows as f64,
            crate::diagnose::select::forward::held_out_score(h, s.cands) * n_rows as f64,
        );
        let effect = if h.delay > 0 {
            crate::effects::Effect::EncoderDelay {
                samples: h.delay as u32,
            }
        } else {
            let c = h.clip.expect("a clip");
            crate::effects::Effect::CurrentClip { i_max: c.i_max }
        };
        let unc = match (h.clip, h.delay) {
            (Some(c), 0) => {
                let lsb = crate::diagnose::adc_step(&s.runs[0].0.current[j.free[0] - 1]);
                BTreeMap::from([("i_max".to_string(), (c.i_max - c.threshold).max(0.5 * lsb) / 3.0)])
            }
            _ => BTreeMap::new(),
        };
        let f = Found {
            effect,
            uncertainty: unc,
            z: f64::NAN,
            delta_chi2: gain.max(0.0),
            cv: (cv0, cv1),
            label: if h.delay > 0 {
                "encoder delay"
            } else {
                "clipped current readings"
            }
            .into(),
            evidence: Evidence::default(),
            between_runs: None,
        };
        if gain > 2.0 * s.thresholds.min_delta_chi2 && cv1 < cv0 {
            whole.push(f);
        } else {
            whole_ambiguous.push(Ambiguous {
                found: f,
                reasons: vec![format!(
                    "beside the force outside the vocabulary, the whole fit with it is likelier by {gain:.1} (needs {:.1}) and predicts held-out runs {} (−2 ln L {cv0:.1} without, {cv1:.1} with)",
                    2.0 * s.thresholds.min_delta_chi2,
                    if cv1 < cv0 { "better" } else { "no better" }
                )],
                alternatives: Vec::new(),
            });
            *h = h0;
            *sigs = sig0;
        }
    }

    (whole, whole_ambiguous)
}

/// The joint fit's linear effects: named, or ambiguous with why.
pub(super) struct Judged {
    /// The candidates named.
    pub named: Vec<usize>,
    /// The named effects.
    pub found: Vec<Found>,
    /// The others, with why and what they overlap.
    pub ambiguous: Vec<Ambiguous>,
}

/// Each chosen effect of the joint fit judged beside the force: physically
/// possible, significant with the honest σ, above its model-form floor,
/// better on held-out runs, surviving the exact refit; an ambiguous one
/// lists the effects and the force's terms it overlaps.
pub(super) fn each_effect(j: &Joint, h: &Hypothesis, ev: &BTreeMap<usize, Evidence>) -> Judged {
    let s = j.s;
    let ncol = h.beta_full.len();
    let normals = h.normals(ncol);
    let cols = h.cols(s.cands);
    let cv_with = select::cv_chi2(&normals, &cols);
    let mut named = Vec::new();
    let mut ambiguous = Vec::new();
    let mut found = Vec::new();
    let corr = correlation_matrix(&h.fit.cov);
    for (idx, &ci) in h.chosen.iter().enumerate() {
        let c = &s.cands[ci];
        let mine = select::columns(s.cands, &[ci]);
        let pos: Vec<usize> = mine
            .iter()
            .map(|m| cols.iter().position(|x| x == m).expect("chosen"))
            .collect();
        let beta: Vec<f64> = pos.iter().map(|&p| h.fit.beta[p]).collect();
        let e = ev.get(&ci).cloned().unwrap_or_default();
        let size = beta.iter().map(|b| b * b).sum::<f64>().sqrt();
        let floor = e.floor.iter().map(|x| x * x).sum::<f64>().sqrt();
        let without: Vec<usize> = cols.iter().copied().filter(|x| !mine.contains(x)).collect();
        let cv_without = select::cv_chi2(&normals, &without);
        let mut reasons = Vec::new();
        if !c.admissible(&beta) {
            reasons.push("fitted beside the force outside the vocabulary its value is physically impossible".into());
        }
        if e.z_honest < evidence::MIN_Z_HONEST {
            reasons.push(format!(
                "beside the force outside the vocabulary, its significance with the honest uncertainty is {:.1}σ, below {:.0}σ",
                e.z_honest,
                evidence::MIN_Z_HONEST
            ));
        }
        if size < evidence::FLOOR_FACTOR * floor {
            reasons.push(format!(
                "beside the force outside the vocabulary, its size is within {:.0}× the change that {} makes to it",
                evidence::FLOOR_FACTOR,
                e.floor_cause
            ));
        }
        if cv_with >= cv_without * (1.0 - s.thresholds.min_cv_gain) {
            reasons.push(format!(
                "beside the force outside the vocabulary, it does not predict held-out runs better (χ² {cv_without:.1} without it, {cv_with:.1} with it)"
            ));
        }
        if e.survives_exact == Some(false) {
            reasons.push("the exact refit of its companions, with the force outside the vocabulary in the propagation, does as well without it on held-out runs".into());
        }
        let effect = c.effect(&beta, s.params.file.imu.at);
        let mut unc = BTreeMap::new();
        for (name, sd) in parameter_names(&effect).into_iter().zip(&e.sigma_honest) {
            unc.insert(name.clone(), if name == "bias" { sd.to_degrees() } else { *sd });
        }
        let step = h.log.iter().find(|st| st.candidate == ci);
        let f = Found {
            effect,
            uncertainty: unc,
            z: e.z_honest,
            delta_chi2: step.map(|st| st.delta_chi2).unwrap_or(f64::NAN),
            cv: (cv_without, cv_with),
            label: c.label.clone(),
            evidence: e,
            between_runs: None,
        };
        if reasons.is_empty() {
            named.push(ci);
            found.push(f);
        } else {
            let mut alternatives: Vec<String> = Vec::new();
            for (jdx, &cj) in h.chosen.iter().enumerate() {
                let r = corr[(first_pos(&cols, s.cands, ci), first_pos(&cols, s.cands, cj))];
                if jdx != idx && r.abs() > OVERLAP {
                    alternatives.push(format!("{} (correlation {r:+.2})", s.cands[cj].label));
                }
            }
            let mut off = j.ncand;
            for t in j.terms {
                let p = cols.iter().position(|&x| x == off).expect("forced");
                let r = corr[(first_pos(&cols, s.cands, ci), p)];
                if r.abs() > OVERLAP {
                    alternatives.push(format!(
                        "{} (outside the vocabulary; correlation {r:+.2})",
                        t.name(j.free)
                    ));
                }
                off += t.columns();
            }
            ambiguous.push(Ambiguous {
                found: f,
                reasons,
                alternatives,
            });
        }
    }
    Judged {
        named,
        found,
        ambiguous,
    }
}

/// The joint model's physics checks and the verdict: when a check still
/// fails, nothing is named (the named effects become ambiguous).
pub(super) fn verdict(
    j: &Joint,
    h: &Hypothesis,
    named: &mut Vec<usize>,
    found: &mut Vec<Found>,
    ambiguous: &mut Vec<Ambiguous>,
) -> (Vec<Check>, String) {
    let s = j.s;
    let checks = group_checks(&h.rows, &[&h.beta_full], s.row_noise, j.free, s.any_thrust, true);
    let failing: Vec<&Check> = checks.iter().filter(|c| !c.pass).collect();
    let mut verdict = String::new();
    if !failing.is_empty() && !found.is_empty() {
        verdict = format!(
            "beside the force outside the vocabulary, physics checks still fail ({}): nothing is named",
            failing.iter().map(|c| c.what.as_str()).collect::<Vec<_>>().join(", ")
        );
        named.clear();
        for f in found.drain(..) {
            ambiguous.push(Ambiguous {
                found: f,
                reasons: vec![verdict.clone()],
                alternatives: Vec::new(),
            });
        }
    } else if found.is_empty() {
        verdict = "no effect of the vocabulary holds up beside the force outside the vocabulary".into();
    }
    (checks, verdict)
}

/// Position in `cols` of a candidate's first column.
fn first_pos(cols: &[usize], cands: &[Candidate], ci: usize) -> usize {
    let c = select::columns(cands, &[ci])[0];
    cols.iter().position(|&x| x == c).expect("a chosen candidate")
}
