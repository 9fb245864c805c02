//! Forward selection of the linear candidates from several starts, with
//! the noise levels re-estimated, and the held-out score that compares
//! hypotheses whose rows differ.

use crate::diagnose::candidates::Candidate;
use crate::diagnose::rows::RunRows;
use crate::diagnose::select::hypothesis::{Hypothesis, full_beta};
use crate::diagnose::select::{self, NoiseKey, Thresholds};
use std::collections::BTreeMap;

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
///
/// With `probe_friction`, a third start fits each Coulomb friction alone first (see
/// below); the whole alternatives (an encoder delay, a clip) are selected
/// without it, which only makes them harder to adopt.
pub fn select_linear(cands: &[Candidate], rows: Vec<RunRows>, th: &Thresholds, probe_friction: bool) -> Hypothesis {
    let ncol: usize = cands.iter().map(|c| c.columns()).sum();
    let all: Vec<usize> = (0..rows.len()).collect();
    let zero = vec![0.0; ncol];
    let nominal_sigma = select::noise_levels(&rows, &zero);
    let mut full_sigma = nominal_sigma.clone();
    let mut hint = zero.clone();
    let every: Vec<usize> = (0..ncol).collect();
    for _ in 0..2 {
        let normals = select::normals(&rows, &full_sigma, ncol, &hint);
        if let Some(f) = select::fit(&normals, &every, &all) {
            full_sigma = select::noise_levels(&rows, &f.beta);
            hint = f.beta.clone();
        }
    }
    let n_rows: usize = rows.iter().map(|r| r.rows.len()).sum();
    let score = |h: &Hypothesis| h.log_var_per_row * n_rows as f64 + h.fit.beta.len() as f64 * (n_rows as f64).ln();
    let a = select_from(cands, &rows, th, full_sigma, hint, &[]);
    // A third start for the friction that hides in its own band: each
    // Coulomb candidate's f fitted alone from the nominal model and refitted
    // until it settles, the rows inside the band weighed as unknown within
    // ±f and the noise levels read from the rows clear of it. From the
    // nominal start, a creeping joint's friction at the edge of its band
    // reads as noise (it inflates the level of every momentum row of that
    // joint) and keeps f from entering.
    let mut probe = zero.clone();
    for (i, c) in cands.iter().enumerate() {
        if !probe_friction || !matches!(c.kind, crate::diagnose::candidates::Kind::JointCoulomb(_)) {
            continue;
        }
        let col = select::columns(cands, &[i])[0];
        let mut h = zero.clone();
        let mut sigma = nominal_sigma.clone();
        for _ in 0..6 {
            let normals = select::normals(&rows, &sigma, ncol, &h);
            let Some(f) = select::fit(&normals, &[col], &all) else {
                break;
            };
            let f = f.beta[0].max(0.0);
            let settled = (f - h[col]).abs() <= select::SETTLE_RTOL * f.max(1e-9);
            h[col] = f;
            sigma = select::noise_levels(&rows, &h);
            if settled {
                break;
            }
        }
        probe[col] = h[col];
    }
    // (only where the friction alone raises the likelihood as much as an
    // effect must to enter: elsewhere the start cannot add it, and it costs
    // a whole selection)
    let probe_gain =
        (select::log_variance_per_row(&rows, &zero) - select::log_variance_per_row(&rows, &probe)) * n_rows as f64;
    let c = (probe_friction && probe.iter().any(|b| *b > 0.0) && probe_gain > th.min_delta_chi2).then(|| {
        select_from(
            cands,
            &rows,
            th,
            select::noise_levels(&rows, &probe),
            probe.clone(),
            &[],
        )
    });
    let b = select_from(cands, &rows, th, nominal_sigma, zero, &[]);
    // A start whose final fit puts a mass, an inertia or a torque constant
    // at or below zero, or a friction or drag below zero, is the trivial
    // model every row fits (all of the vehicle's inertia and drive scaled
    // to nothing), not physics: it cannot win.
    let possible = |h: &Hypothesis| {
        let mut pos = 0;
        h.chosen.iter().all(|&i| {
            let k = cands[i].columns();
            let ok = cands[i].admissible(&h.fit.beta[pos..pos + k]);
            pos += k;
            ok
        })
    };
    let mut best = if !possible(&a) || (possible(&b) && score(&b) < score(&a)) {
        b
    } else {
        a
    };
    // The probe only lets friction in: it is taken when it adds a Coulomb
    // candidate to what the other starts chose and nothing else (from the
    // probe's noise levels, a co-scaling of masses, inertias and torque
    // constants can look likelier, and it has no business there).
    let is_coulomb = |i: &usize| matches!(cands[*i].kind, crate::diagnose::candidates::Kind::JointCoulomb(_));
    if let Some(c) = c
        && possible(&c)
        && (score(&c) < score(&best) || !possible(&best))
        && c.chosen.iter().all(|i| best.chosen.contains(i) || is_coulomb(i))
        && c.chosen.iter().any(|i| is_coulomb(i) && !best.chosen.contains(i))
    {
        best = c;
    }
    // The friction law of each joint completed where only one part was
    // chosen, judged by the likelihood with each fit's own noise levels.
    let mut best = crate::diagnose::select::friction::complete(cands, &rows, th, best);
    best.rows = rows;
    best
}

/// Most rounds of selection with the noise levels re-estimated before the
/// choice is taken as it stands (a bound on the loop, not a measured value).
const MAX_NOISE_ROUNDS: usize = 8;

/// The selection from one start (noise levels `sigma`, the unknown parts
/// weighed at `hint`), with the columns `forced` (beyond the candidates')
/// in every fit, repeated with the noise levels re-estimated until the
/// chosen set settles.
pub(crate) fn select_from(
    cands: &[Candidate],
    rows: &[RunRows],
    th: &Thresholds,
    mut sigma: BTreeMap<NoiseKey, f64>,
    mut hint: Vec<f64>,
    forced: &[usize],
) -> Hypothesis {
    let ncol = hint.len();
    let cols_of = |c: &[usize]| -> Vec<usize> {
        let mut v = select::columns(cands, c);
        v.extend(forced.iter().copied());
        v
    };
    let all: Vec<usize> = (0..rows.len()).collect();
    let mut chosen: Vec<usize> = Vec::new();
    let mut log = Vec::new();
    for _ in 0..MAX_NOISE_ROUNDS {
        let normals = select::normals(rows, &sigma, ncol, &hint);
        let (c, l) = select::forward_with(cands, &normals, th, forced);
        let cols = cols_of(&c);
        // A chosen set whose fit is singular at the new noise levels keeps
        // the previous round's choice.
        let Some(f) = select::fit(&normals, &cols, &all) else {
            break;
        };
        let beta_full = full_beta(ncol, &cols, &f.beta);
        let new_sigma = select::noise_levels(rows, &beta_full);
        let stable = c == chosen;
        chosen = c;
        log = l;
        sigma = new_sigma;
        hint = beta_full;
        if stable {
            break;
        }
    }
    let normals = select::normals(rows, &sigma, ncol, &hint);
    let mut cols = cols_of(&chosen);
    // Singular at the final noise levels: nothing chosen (the columns
    // forced in every fit are kept when they alone can be fitted).
    let fit = match select::fit(&normals, &cols, &all) {
        Some(f) => f,
        None => {
            chosen.clear();
            cols = forced.to_vec();
            select::fit(&normals, &cols, &all)
                .or_else(|| {
                    cols.clear();
                    select::fit(&normals, &[], &all)
                })
                .expect("a fit of no columns always exists")
        }
    };
    let beta_full = full_beta(ncol, &cols, &fit.beta);
    let log_var_per_row = select::log_variance_per_row(rows, &beta_full);
    Hypothesis {
        delay: 0,
        clip: None,
        rows: Vec::new(),
        chosen,
        fit,
        sigma,
        log,
        log_var_per_row,
        beta_full,
        forced: forced.to_vec(),
    }
}

/// Leave-one-run-out predictive score of a hypothesis, per row: for each
/// run, the chosen effects fitted on the others, then the held-out run's
/// Σ [(r/σ)² + ln σ²] (−2 ln L of a Gaussian up to a constant, each
/// hypothesis with its own noise levels, so that hypotheses whose rows
/// differ, as an encoder delay's or a clip's do, can be compared).
pub(crate) fn held_out_score(h: &Hypothesis, cands: &[Candidate]) -> f64 {
    let normals = h.normals(h.beta_full.len());
    let cols = h.cols(cands);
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
                let s = h.sigma.get(&(row.group, row.t.1 < 0.0)).copied().unwrap_or(1.0);
                (s * s + select::row_extra_variance(row, &h.beta_full)).max(1e-300).ln()
            })
            .sum();
        total += chi2 + log_var;
        n += h.rows[r].rows.len();
    }
    total / n.max(1) as f64
}
