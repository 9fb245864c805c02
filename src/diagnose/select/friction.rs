//! Viscous and Coulomb friction on one joint, split honestly.
//!
//! A joint's friction law has two parts, −b q̇ and −f sgn(q̇), and on a
//! maneuver that slews at a nearly constant speed they share most of their
//! signature: only the acceleration, the braking and the settling tell
//! them apart. Two consequences for the selection and the evidence:
//!
//! * **The companion is judged by the likelihood** ([`complete`]). When
//!   the selection has chosen one part of a joint's friction and not the
//!   other, the other is not judged by its χ² drop at the noise levels the
//!   first part left: those levels hold the very misfit the companion
//!   would explain, which hides it. It is judged by the whole fit with its
//!   own noise levels (−2 ln L with the levels estimated, as the encoder
//!   delay and the clip are), with the same margin, significance and
//!   held-out gain an effect needs to enter.
//! * **The friction law is a model form** ([`law_floor`]). An estimate of
//!   b made without f (or of f without b) moves when the companion is
//!   fitted beside it; that change beyond the statistical uncertainty is a
//!   model-form floor of the estimate, so that an estimate biased by the
//!   companion left out is never named as if certain.

use crate::diagnose::candidates::{Candidate, Kind};
use crate::diagnose::rows::RunRows;
use crate::diagnose::select::hypothesis::Hypothesis;
use crate::diagnose::select::{self, Normal, Thresholds};

/// The candidate index of free joint `k`'s other friction part, for a
/// friction candidate `ci`; `None` for any other candidate.
pub fn companion(cands: &[Candidate], ci: usize) -> Option<usize> {
    let want = match cands[ci].kind {
        Kind::JointViscous(k) => Kind::JointCoulomb(k),
        Kind::JointCoulomb(k) => Kind::JointViscous(k),
        _ => return None,
    };
    cands.iter().position(|c| c.kind == want)
}

/// Refit a set of candidates with the noise levels re-estimated from their
/// own residuals until they settle (a few rounds).
pub fn settle(cands: &[Candidate], rows: &[RunRows], set: &[usize], from: &Hypothesis) -> Option<Hypothesis> {
    let ncol = from.beta_full.len();
    let all: Vec<usize> = (0..rows.len()).collect();
    let mut cols = select::columns(cands, set);
    cols.extend(from.forced.iter().copied());
    let (mut sigma, mut hint) = (from.sigma.clone(), from.beta_full.clone());
    let mut fit = None;
    for _ in 0..6 {
        let normals = select::normals(rows, &sigma, ncol, &hint);
        let f = select::fit(&normals, &cols, &all)?;
        let mut beta = vec![0.0; ncol];
        for (i, &c) in cols.iter().enumerate() {
            beta[c] = f.beta[i];
        }
        let new_sigma = select::noise_levels(rows, &beta);
        let change = new_sigma
            .iter()
            .map(|(k, s)| (s / sigma.get(k).copied().unwrap_or(*s) - 1.0).abs())
            .fold(0.0, f64::max);
        sigma = new_sigma;
        hint = beta;
        fit = Some(f);
        if change < crate::diagnose::select::SETTLE_RTOL {
            break;
        }
    }
    let normals = select::normals(rows, &sigma, ncol, &hint);
    let fit = select::fit(&normals, &cols, &all).or(fit)?;
    let mut beta_full = vec![0.0; ncol];
    for (i, &c) in cols.iter().enumerate() {
        beta_full[c] = fit.beta[i];
    }
    Some(Hypothesis {
        delay: from.delay,
        clip: from.clip,
        rows: Vec::new(),
        chosen: set.to_vec(),
        log_var_per_row: select::log_variance_per_row(rows, &beta_full),
        fit,
        sigma,
        log: from.log.clone(),
        beta_full,
        forced: from.forced.clone(),
    })
}

/// Complete the friction law of every joint where the selection chose
/// one part only: the companion enters if the fit with it, each with its
/// own noise levels, is likelier by the margin an effect needs to enter
/// (the threshold plus the information criterion's penalty), it is
/// significant at those levels, physically possible (positive), and it
/// predicts held-out runs better. Each trial is logged as a selection step.
pub fn complete(cands: &[Candidate], rows: &[RunRows], th: &Thresholds, mut best: Hypothesis) -> Hypothesis {
    let ncol = best.beta_full.len();
    let n_rows: usize = rows.iter().map(|r| r.rows.len()).sum();
    let mut tried = Vec::new();
    let with = |c: Vec<usize>, f: &[usize]| -> Vec<usize> { c.into_iter().chain(f.iter().copied()).collect() };
    while let Some(add) = best
        .chosen
        .iter()
        .filter_map(|&ci| companion(cands, ci))
        .find(|o| !best.chosen.contains(o) && !tried.contains(o))
    {
        tried.push(add);
        let mut set = best.chosen.clone();
        set.push(add);
        let Some(h) = settle(cands, rows, &set, &best) else {
            continue;
        };
        let pos = select::columns(cands, &set).len() - 1;
        let value = h.fit.beta[pos];
        let gain = (best.log_var_per_row - h.log_var_per_row) * n_rows as f64;
        let penalty = cands[add].columns() as f64 * (n_rows as f64).ln();
        let z = select::z_of(&h.fit, &[pos]);
        let normals: Vec<Normal> = select::normals(rows, &h.sigma, ncol, &h.beta_full);
        let cv0 = select::cv_chi2(&normals, &with(select::columns(cands, &best.chosen), &best.forced));
        let cv1 = select::cv_chi2(&normals, &with(select::columns(cands, &set), &best.forced));
        let reason = if !cands[add].admissible(&[value]) {
            format!("fitted beside its companion it is {value:.4}, not positive")
        } else if gain < th.min_delta_chi2 + penalty {
            format!(
                "beside its companion, −2 ln L (each fit with its own noise levels) falls by {gain:.1}, below {:.1}",
                th.min_delta_chi2 + penalty
            )
        } else if z < th.min_z {
            format!("beside its companion, significance {z:.1}σ below {:.1}σ", th.min_z)
        } else if cv1 > cv0 * (1.0 - th.min_cv_gain) {
            format!("held-out χ² {cv0:.1} → {cv1:.1}: no gain on unseen runs")
        } else {
            String::new()
        };
        let accepted = reason.is_empty();
        let step = select::Step {
            candidate: add,
            delta_chi2: gain,
            z,
            cv: (cv0, cv1),
            accepted,
            reason,
        };
        if accepted {
            let mut log = best.log.clone();
            log.push(step);
            best = Hypothesis { log, ..h };
        } else {
            best.log.push(step);
        }
    }
    best
}

/// The friction law as a model form of a friction estimate: when the
/// companion of friction candidate `ci` is not among the fit's columns
/// `cols`, the change of `ci`'s estimate (its value `beta` in that fit)
/// when the companion is fitted beside it, beyond the statistical
/// uncertainty `stat`, with the sentence naming the form. `None` for any
/// other candidate, or when the companion is fitted too.
pub fn law_floor(
    cands: &[Candidate],
    cols: &[usize],
    normals: &[Normal],
    ci: usize,
    beta: f64,
    stat: f64,
) -> Option<(f64, String)> {
    let o = companion(cands, ci)?;
    let oc = select::columns(cands, &[o])[0];
    if cols.contains(&oc) {
        return None;
    }
    let all: Vec<usize> = (0..normals.len()).collect();
    let mut with = cols.to_vec();
    let mine = select::columns(cands, &[ci])[0];
    let p = with.iter().position(|&c| c == mine)?;
    with.push(oc);
    let f = select::fit(normals, &with, &all)?;
    let q = with.len() - 1;
    let d = ((f.beta[p] - beta).powi(2) - stat.powi(2)).max(0.0).sqrt();
    let r = f.cov[(p, q)] / (f.cov[(p, p)] * f.cov[(q, q)]).sqrt();
    Some((
        d,
        format!(
            "the friction law ({} fitted beside it: {:.4}, correlation {r:+.2})",
            cands[o].label, f.beta[q]
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::rows::{Group, Row};
    use crate::rng::Rng;

    fn cands() -> Vec<Candidate> {
        [Kind::JointViscous(0), Kind::JointCoulomb(0)]
            .into_iter()
            .map(|kind| Candidate {
                kind,
                id: if kind == Kind::JointViscous(0) {
                    "joint_viscous"
                } else {
                    "joint_coulomb"
                },
                label: format!("{kind:?}"),
                nominal: 0.0,
                index: Some(1),
            })
            .collect()
    }

    /// Rows of a joint that slews at a nearly constant speed (where −b q̇
    /// and −f sgn q̇ look alike) and accelerates and brakes in a few rows
    /// (where they do not): y = b x_v + f x_f + noise σ.
    fn runs(b: f64, f: f64, sigma: f64, seed: u64) -> Vec<RunRows> {
        let mut rng = Rng::new(seed);
        (0..6)
            .map(|r| {
                let rows = (0..80)
                    .map(|i| {
                        let speed = if i % 20 < 3 { 0.3 * (i % 20 + 1) as f64 } else { 1.2 };
                        let x = vec![-0.2 * speed, -0.2];
                        let y = b * x[0] + f * x[1] + sigma * rng.normal();
                        Row {
                            group: Group::Momentum(1),
                            t: (0.2 * i as f64, 0.2 * i as f64 + 0.2),
                            y,
                            x,
                            scale: 0.0,
                            imputed: false,
                            extra_var: 0.0,
                            unknown: Vec::new(),
                        }
                    })
                    .collect();
                RunRows {
                    run: format!("run{r}"),
                    rows,
                }
            })
            .collect()
    }

    /// The viscous part alone, with its noise levels settled on its own
    /// residual (which holds the Coulomb part it leaves).
    fn viscous_alone(c: &[Candidate], rows: &[RunRows]) -> Hypothesis {
        let zero = vec![0.0; 2];
        let sigma = select::noise_levels(rows, &zero);
        let normals = select::normals(rows, &sigma, 2, &zero);
        let all: Vec<usize> = (0..rows.len()).collect();
        let from = Hypothesis {
            delay: 0,
            clip: None,
            rows: Vec::new(),
            chosen: vec![],
            fit: select::fit(&normals, &[], &all).expect("a fit of no columns always exists"),
            sigma,
            log: vec![],
            log_var_per_row: select::log_variance_per_row(rows, &zero),
            beta_full: zero,
            forced: vec![],
        };
        settle(c, rows, &[0], &from).expect("the viscous fit")
    }

    /// A known answer: b = 0.10, f = 0.20 with the viscous part chosen
    /// first; the companion enters by the likelihood and both come back
    /// within 3 % (the Coulomb part's χ² drop at the viscous fit's own
    /// noise levels is smaller than at the levels of the fit with both).
    #[test]
    fn the_coulomb_companion_enters_by_the_likelihood() {
        let c = cands();
        let rows = runs(0.10, 0.20, 0.002, 1);
        let th = Thresholds::default();
        let best = complete(&c, &rows, &th, viscous_alone(&c, &rows));
        assert_eq!(best.chosen, vec![0, 1], "{:?}", best.log);
        let (b, f) = (best.fit.beta[0], best.fit.beta[1]);
        assert!((b - 0.10).abs() < 0.003 && (f - 0.20).abs() < 0.006, "b {b}, f {f}");
        let step = best.log.last().expect("the companion's step");
        assert!(step.accepted && step.candidate == 1);
    }

    /// No Coulomb friction: the companion does not enter, and the trial is
    /// logged with its reason.
    #[test]
    fn no_companion_where_there_is_none() {
        let c = cands();
        let rows = runs(0.10, 0.0, 0.002, 2);
        let best = complete(&c, &rows, &Thresholds::default(), viscous_alone(&c, &rows));
        assert_eq!(best.chosen, vec![0]);
        let step = best.log.last().expect("the companion's step");
        assert!(!step.accepted && !step.reason.is_empty(), "{step:?}");
    }

    /// The friction law as a model form: b fitted without f moves by about
    /// f / speed when f is fitted beside it; the floor is that change.
    #[test]
    fn the_friction_law_floor_is_the_companions_shift() {
        let c = cands();
        let rows = runs(0.10, 0.20, 0.002, 3);
        let h = viscous_alone(&c, &rows);
        let normals = select::normals(&rows, &h.sigma, 2, &h.beta_full);
        let (d, why) = law_floor(&c, &[0], &normals, 0, h.fit.beta[0], 0.0).expect("a floor");
        // Without f, b absorbs most of f / 1.2 (the slewing speed).
        assert!((h.fit.beta[0] - 0.10 - d).abs() < 0.01, "b {} floor {d}", h.fit.beta[0]);
        assert!(d > 0.1, "floor {d}");
        assert!(why.contains("friction law"), "{why}");
        // With the companion fitted, no floor.
        assert!(law_floor(&c, &[0, 1], &normals, 0, 0.1, 0.0).is_none());
    }
}
