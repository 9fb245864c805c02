//! Characterise what the vocabulary cannot name.
//!
//! When a physics check still fails with the vocabulary's effects fitted,
//! the residual is regressed on the library of state functions
//! ([`crate::diagnose::rows::library`]) by forward selection, with the vocabulary's chosen
//! effects refitted alongside: a term enters only if its χ² drop beats the
//! information criterion by the selection's margin, it is significant with
//! the jackknife over runs, and it predicts runs held out of its fit
//! better. The terms found say where the missing generalized force acts,
//! what it depends on and, for the shapes the library knows (a spring from
//! a fixed anchor to a base point, a constant force, a joint spring), its
//! form in a sentence. Nothing here is ever reported as a named effect.

pub mod mixed;

use crate::diagnose::candidates::Candidate;
use crate::diagnose::checks::{Check, group_checks};
use crate::diagnose::rows::library::{self, Term};
use crate::diagnose::rows::{Group, RunSignals};
use crate::diagnose::select::hypothesis::Hypothesis;
use crate::diagnose::select::{self, NoiseKey, Thresholds};
use crate::model::Model;
use serde::Serialize;
use std::collections::BTreeMap;

/// One thing the vocabulary cannot name.
#[derive(Debug, Clone, Serialize)]
pub struct Unexplained {
    /// The generalized coordinates the missing force acts on.
    pub acts_on: Vec<String>,
    /// What it depends on.
    pub depends_on: Vec<String>,
    /// Its form, in a sentence.
    pub sentence: String,
    /// The library terms fitted, with their parameters and honest σ.
    pub terms: Vec<FittedTerm>,
    /// The physics checks with the terms fitted.
    pub checks_after: Vec<Check>,
}

/// A fitted library term.
#[derive(Debug, Clone, Serialize)]
pub struct FittedTerm {
    /// The term.
    pub term: Term,
    /// Its name.
    pub name: String,
    /// Parameters (SI: N, N m, N/m, N m/rad, or the accelerometer's ε).
    pub value: Vec<f64>,
    /// One-sigma: the larger of the fit's and the jackknife over runs.
    pub sigma: Vec<f64>,
    /// Significance (σ).
    pub z: f64,
}

/// Most library terms one search adds (a bound on the description of a
/// force outside the vocabulary, not a measured value).
const MAX_TERMS_ADDED: usize = 4;

/// How the library is searched.
#[derive(Debug, Clone, Copy, Default)]
pub struct Search<'a> {
    /// Terms in from the start: a force already characterised, which more
    /// terms may complete.
    pub preset: &'a [Term],
    /// A term describes a force beside which the vocabulary is judged
    /// again ([`crate::diagnose::characterise::mixed`]), not a finding of its own: it enters by its
    /// χ² drop, formal significance and held-out runs, without the
    /// jackknife over runs (a tether's stiffness is read from where six
    /// runs happen to sit; a richer alternative only makes the vocabulary's
    /// effects harder to name). Its σ still includes the jackknife.
    pub describe: bool,
}

/// Characterise the mismatch that the hypothesis `h` leaves (its chosen
/// effects refitted with the library terms), searched as `search` says.
/// Returns nothing when no term earns its place; the caller then reports
/// the failing checks alone.
#[allow(clippy::too_many_arguments)]
pub fn characterise(
    h: &Hypothesis,
    cands: &[Candidate],
    signals: &[RunSignals],
    models: &[&Model],
    noise: &BTreeMap<NoiseKey, f64>,
    th: &Thresholds,
    any_thrust: bool,
    ramp: usize,
    search: Search,
) -> Vec<Unexplained> {
    let preset = search.preset;
    let free: Vec<usize> = models[0].free_joints().to_vec();
    let terms = library::library(free.len());
    let ncand: usize = cands.iter().map(|c| c.columns()).sum();
    let rows = library::extended(&h.rows, signals, models, &terms, ramp);
    let nlib: usize = terms.iter().map(|t| t.columns()).sum();
    let ncol = ncand + nlib;
    let mut hint = h.beta_full.clone();
    hint.resize(ncol, 0.0);
    let mut normals = select::normals(&rows, &h.sigma, ncol, &hint);
    let all: Vec<usize> = (0..rows.len()).collect();
    let n_rows: usize = rows.iter().map(|r| r.rows.len()).sum();
    let term_cols = |k: usize| -> Vec<usize> {
        let off: usize = ncand + terms[..k].iter().map(|t| t.columns()).sum::<usize>();
        (off..off + terms[k].columns()).collect()
    };
    let base_cols = select::columns(cands, &h.chosen);
    let mut chosen: Vec<usize> = preset
        .iter()
        .filter_map(|p| terms.iter().position(|t| t == p))
        .collect();
    let cols_of = |chosen: &[usize]| -> Vec<usize> {
        let mut c = base_cols.clone();
        for &k in chosen {
            c.extend(term_cols(k));
        }
        c
    };
    let full_of = |cols: &[usize], beta: &[f64]| -> Vec<f64> {
        let mut b = vec![0.0; ncol];
        for (i, &c) in cols.iter().enumerate() {
            b[c] = beta[i];
        }
        b
    };
    // A term that describes (`search.describe`) is judged by the likelihood
    // with each fit's own noise levels, as the friction's companion is: the
    // levels the force's misfit inflates would hide the very term that
    // explains it.
    let most = chosen.len() + MAX_TERMS_ADDED;
    while chosen.len() < most {
        // A singular fit of the terms chosen so far ends the search there.
        let Some(base) = select::fit(&normals, &cols_of(&chosen), &all) else {
            break;
        };
        let lv0 = if search.describe {
            select::log_variance_per_row(&rows, &full_of(&base.cols, &base.beta))
        } else {
            0.0
        };
        let mut best: Option<(usize, f64)> = None;
        for k in 0..terms.len() {
            if chosen.contains(&k) {
                continue;
            }
            let mut set = chosen.clone();
            set.push(k);
            let Some(f) = select::fit(&normals, &cols_of(&set), &all) else {
                continue;
            };
            let d = if search.describe {
                (lv0 - select::log_variance_per_row(&rows, &full_of(&f.cols, &f.beta))) * n_rows as f64
            } else {
                base.chi2 - f.chi2
            };
            if best.is_none_or(|b| d > b.1) {
                best = Some((k, d));
            }
        }
        let Some((k, d)) = best else { break };
        let penalty = terms[k].columns() as f64 * (n_rows as f64).ln();
        let mut set = chosen.clone();
        set.push(k);
        let cols = cols_of(&set);
        // (describing: the normals at the levels of the fit with the term)
        let trial = if search.describe {
            let Some(f) = select::fit(&normals, &cols, &all) else {
                break;
            };
            let b = full_of(&cols, &f.beta);
            Some(select::normals(&rows, &select::noise_levels(&rows, &b), ncol, &b))
        } else {
            None
        };
        let nm = trial.as_ref().unwrap_or(&normals);
        let cv0 = select::cv_chi2(nm, &cols_of(&chosen));
        let Some(f) = select::fit(nm, &cols, &all) else {
            break;
        };
        let pos: Vec<usize> = (cols.len() - terms[k].columns()..cols.len()).collect();
        let z_formal = select::z_of(&f, &pos);
        let jack = select::jackknife(nm, &cols);
        let z_jack = {
            let v: f64 = pos
                .iter()
                .map(|&p| {
                    let s = jack[p].max(f.cov[(p, p)].sqrt());
                    (f.beta[p] / s.max(1e-300)).powi(2)
                })
                .sum();
            v.sqrt()
        };
        let cv1 = select::cv_chi2(nm, &cols);
        if d < th.min_delta_chi2 + penalty
            || z_formal < th.min_z
            || (z_jack < crate::stats::rules::MIN_Z_HONEST && !search.describe)
            || cv1 >= cv0
        {
            break;
        }
        chosen.push(k);
        if let Some(n2) = trial {
            normals = n2;
        }
    }
    if chosen.is_empty() {
        return Vec::new();
    }
    let cols = cols_of(&chosen);
    // Every term was fitted with these normals when it was chosen; a
    // singular final fit (rounding) names nothing rather than panic.
    let Some(f) = select::fit(&normals, &cols, &all) else {
        return Vec::new();
    };
    let jack = select::jackknife(&normals, &cols);
    let beta_full = full_of(&cols, &f.beta);
    let checks_after = group_checks(&rows, &[&beta_full], noise, &free, any_thrust, true);
    let fitted: Vec<FittedTerm> = chosen
        .iter()
        .map(|&k| fitted_term(terms[k], &term_cols(k), &cols, &f, &jack, &free))
        .collect();
    group(&fitted, &free, checks_after)
}

/// One library term as fitted: its columns `tc` among the fit's `cols`,
/// with the honest σ (jackknife over runs or fit, whichever is larger).
fn fitted_term(term: Term, tc: &[usize], cols: &[usize], f: &select::Fit, jack: &[f64], free: &[usize]) -> FittedTerm {
    let pos: Vec<usize> = tc
        .iter()
        .map(|c| {
            cols.iter()
                .position(|x| x == c)
                .expect("a chosen term's columns are among the fit's")
        })
        .collect();
    let value: Vec<f64> = pos.iter().map(|&p| f.beta[p]).collect();
    let sigma: Vec<f64> = pos.iter().map(|&p| jack[p].max(f.cov[(p, p)].sqrt())).collect();
    let z = value
        .iter()
        .zip(&sigma)
        .map(|(v, s)| (v / s.max(1e-300)).powi(2))
        .sum::<f64>()
        .sqrt();
    FittedTerm {
        term,
        name: term.name(free),
        value,
        sigma,
        z,
    }
}

/// Gather the fitted terms into findings: the base's forces and torques
/// together (one object pushes or pulls the base), each joint's torque,
/// and the sensor terms.
pub(crate) fn group(fitted: &[FittedTerm], free: &[usize], checks_after: Vec<Check>) -> Vec<Unexplained> {
    let mut out = Vec::new();
    let base: Vec<&FittedTerm> = fitted
        .iter()
        .filter(|t| {
            matches!(
                t.term,
                Term::TableForce
                    | Term::BodyForce
                    | Term::Spring
                    | Term::BaseTorque
                    | Term::TurningTorque
                    | Term::SpringLever
            )
        })
        .collect();
    if !base.is_empty() {
        let mut acts: Vec<String> = Vec::new();
        let mut deps: Vec<String> = Vec::new();
        for t in &base {
            for a in t.term.acts_on(free) {
                if !acts.contains(&a) {
                    acts.push(a);
                }
            }
            for d in t.term.depends_on(free) {
                if !deps.contains(&d) {
                    deps.push(d);
                }
            }
        }
        // A force term with a lever acts on the attitude too, when the
        // angular momentum check fails without the base torque terms.
        let order = ["x_cm", "y_cm", "theta"];
        acts.sort_by_key(|a| order.iter().position(|o| o == a).unwrap_or(9));
        out.push(Unexplained {
            acts_on: acts,
            depends_on: deps,
            sentence: base_sentence(&base),
            terms: base.into_iter().cloned().collect(),
            checks_after: checks_after.clone(),
        });
    }
    for (k, &j) in free.iter().enumerate() {
        let js: Vec<&FittedTerm> = fitted
            .iter()
            .filter(|t| matches!(t.term, Term::JointTorque(i) | Term::JointSpring(i) if i == k))
            .collect();
        if js.is_empty() {
            continue;
        }
        let spring = js.iter().find(|t| matches!(t.term, Term::JointSpring(_)));
        let cst = js.iter().find(|t| matches!(t.term, Term::JointTorque(_)));
        let sentence = match (spring, cst) {
            (Some(s), c) => {
                let kappa = s.value[0];
                let q0 = c.map(|c| c.value[0] / kappa).unwrap_or(0.0);
                format!(
                    "A torque on joint {j} that grows with its angle, like a spring of {kappa:.3} ± {:.3} N m/rad about q{j} = {q0:.2} rad, outside the vocabulary.",
                    s.sigma[0]
                )
            }
            (None, Some(c)) => format!(
                "A constant torque of {:.3} ± {:.3} N m on joint {j}, outside the vocabulary.",
                c.value[0], c.sigma[0]
            ),
            _ => unreachable!("a joint term was selected"),
        };
        out.push(Unexplained {
            acts_on: vec![format!("q{j}")],
            depends_on: js.iter().flat_map(|t| t.term.depends_on(free)).collect(),
            sentence,
            terms: js.into_iter().cloned().collect(),
            checks_after: checks_after.clone(),
        });
    }
    if let Some(a) = fitted.iter().find(|t| t.term == Term::AccelScale) {
        out.push(Unexplained {
            acts_on: vec![],
            depends_on: a.term.depends_on(free),
            sentence: format!(
                "The accelerometer reads {:.3} ± {:.3} times the specific force: a sensor error outside the vocabulary, with no force on the vehicle.",
                1.0 + a.value[0],
                a.sigma[0]
            ),
            terms: vec![a.clone()],
            checks_after,
        });
    }
    out
}

/// The sentence for the base's terms: a spring to an anchor when the
/// spring term is there, else constant forces and torques.
fn base_sentence(base: &[&FittedTerm]) -> String {
    let get = |t: Term| base.iter().find(|x| x.term == t);
    if let Some(sp) = get(Term::Spring) {
        let k = sp.value[0];
        let c = get(Term::TableForce)
            .map(|x| (x.value[0], x.value[1]))
            .unwrap_or((0.0, 0.0));
        // The attachment point from the body-fixed force (−k p), else from
        // the spring's lever (k p).
        let b = get(Term::BodyForce)
            .map(|x| (x.value[0], x.value[1]))
            .or_else(|| get(Term::SpringLever).map(|x| (-x.value[0], -x.value[1])))
            .unwrap_or((0.0, 0.0));
        // F = −k r₀ + R(θ) b + c = −k (r₀ + R(θ) p − a): a = c/k, p = −b/k.
        let (ax, ay) = (c.0 / k, c.1 / k);
        let (px, py) = (-b.0 / k, -b.1 / k);
        if k > 0.0 {
            return format!(
                "A force on the base that grows with its distance from ({ax:.2}, {ay:.2}) m in the Table frame, like a spring of {k:.2} ± {:.2} N/m attached at ({px:.2}, {py:.2}) m in link 0: a tether, outside the vocabulary.",
                sp.sigma[0]
            );
        }
        return format!(
            "A force on the base that grows with its distance from ({ax:.2}, {ay:.2}) m and pushes away from it ({:.2} N/m): outside the vocabulary.",
            -k
        );
    }
    let mut parts = Vec::new();
    if let Some(t) = get(Term::TableForce) {
        parts.push(format!(
            "a constant force of ({:.4}, {:.4}) N in the Table frame that the accelerometer feels (so not a tilt)",
            t.value[0], t.value[1]
        ));
    }
    if let Some(t) = get(Term::BodyForce) {
        parts.push(format!(
            "a constant force of ({:.4}, {:.4}) N fixed in link 0 (like a leaking thruster)",
            t.value[0], t.value[1]
        ));
    }
    if let Some(t) = get(Term::BaseTorque) {
        parts.push(format!("a constant torque of {:.4} N m", t.value[0]));
    }
    if get(Term::TurningTorque).is_some() {
        parts.push("a torque that turns with the base's attitude".into());
    }
    if get(Term::SpringLever).is_some() {
        parts.push("a torque that grows with the base's position".into());
    }
    format!("A force on the base outside the vocabulary: {}.", parts.join(", and "))
}

/// Whether a group's rows are the CM's (for `acts_on`).
pub fn is_cm(g: Group) -> bool {
    matches!(g, Group::Vision(_) | Group::Accel(_))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn term(t: Term, value: Vec<f64>, sigma: Vec<f64>) -> FittedTerm {
        FittedTerm {
            term: t,
            name: t.name(&[1, 2]),
            z: 10.0,
            value,
            sigma,
        }
    }

    #[test]
    fn a_fitted_term_takes_the_larger_sigma_and_its_joint_significance() {
        // β = (0.3, 0.4) with the fit's σ = 0.1 each and a jackknife σ of
        // (0.05, 0.2): the honest σ is (0.1, 0.2), so z = √(3² + 2²) = √13.
        let f = select::Fit {
            cols: vec![4, 7],
            beta: vec![0.3, 0.4],
            cov: DMatrix::from_diagonal_element(2, 2, 0.01),
            chi2: 0.0,
            chi2_null: 0.0,
            n: 100,
        };
        let t = fitted_term(Term::TableForce, &[7, 4], &[4, 7], &f, &[0.05, 0.2], &[1]);
        // (the term's columns in its own order: 7 then 4)
        assert_eq!(t.value, vec![0.4, 0.3]);
        assert_eq!(t.sigma, vec![0.2, 0.1]);
        assert!((t.z - 13f64.sqrt()).abs() < 1e-12, "{}", t.z);
    }

    #[test]
    fn a_tether_is_told_by_its_anchor_and_acts_on_the_cm() {
        // F = −k (r − a): a spring of k = 0.5 N/m to the anchor a = (0.2, −0.1)
        // fits as the Spring term k and a Table force c = k a = (0.1, −0.05);
        // the sentence recovers a = c / k, and the force acts on x_cm, y_cm.
        let fitted = [
            term(Term::TableForce, vec![0.1, -0.05], vec![0.01, 0.01]),
            term(Term::Spring, vec![0.5], vec![0.05]),
        ];
        let u = group(&fitted, &[1, 2], Vec::new());
        assert_eq!(u.len(), 1);
        assert_eq!(u[0].acts_on, vec!["x_cm".to_string(), "y_cm".to_string()]);
        assert!(u[0].sentence.contains("from (0.20, -0.10) m"), "{}", u[0].sentence);
        assert!(
            u[0].sentence.contains("a spring of 0.50 ± 0.05 N/m"),
            "{}",
            u[0].sentence
        );
    }

    #[test]
    fn a_joint_spring_is_placed_at_its_rest_angle_on_its_own_joint() {
        // τ = −κ (q − q0) on free joint 2 (index 1): fitted as κ = 2 N m/rad
        // and a constant κ q0 = 0.6 N m, so q0 = 0.30 rad; it acts on q2 only,
        // apart from a base torque, which acts on θ.
        let fitted = [
            term(Term::JointSpring(1), vec![2.0], vec![0.1]),
            term(Term::JointTorque(1), vec![0.6], vec![0.02]),
            term(Term::BaseTorque, vec![0.01], vec![0.001]),
        ];
        let u = group(&fitted, &[1, 2], Vec::new());
        assert_eq!(u.len(), 2);
        assert_eq!(u[0].acts_on, vec!["theta".to_string()]);
        assert_eq!(u[1].acts_on, vec!["q2".to_string()]);
        assert!(u[1].sentence.contains("about q2 = 0.30 rad"), "{}", u[1].sentence);
    }
}
