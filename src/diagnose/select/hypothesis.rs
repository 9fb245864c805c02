//! One hypothesis about the non-linear effects (an encoder delay, a clip)
//! with the linear selection's fit: the object every later stage judges.

use crate::diagnose::Clip;
use crate::diagnose::candidates::Candidate;
use crate::diagnose::rows::RunRows;
use crate::diagnose::select::{self, Fit, NoiseKey};
use std::collections::BTreeMap;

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
    pub sigma: BTreeMap<NoiseKey, f64>,
    /// Selection log.
    pub log: Vec<select::Step>,
    /// Σ over noise keys of n ln σ² per row, σ the RMS residual of the fit:
    /// −2 ln L per row up to a constant, for comparing hypotheses whose
    /// noise levels differ (a misread delay inflates every moving level).
    pub log_var_per_row: f64,
    /// Every column's estimate (zero where not chosen).
    pub beta_full: Vec<f64>,
    /// Columns beyond the candidates' fitted in every fit (the library's
    /// terms of a force outside the vocabulary, [`crate::diagnose::characterise::mixed`]); empty
    /// for the vocabulary alone.
    pub forced: Vec<usize>,
}

impl Hypothesis {
    /// The same hypothesis on `rows` (its runs' rows built again), without
    /// copying its own rows first.
    pub fn with_rows(&self, rows: Vec<RunRows>) -> Hypothesis {
        Hypothesis {
            delay: self.delay,
            clip: self.clip,
            rows,
            chosen: self.chosen.clone(),
            fit: self.fit.clone(),
            sigma: self.sigma.clone(),
            log: self.log.clone(),
            log_var_per_row: self.log_var_per_row,
            beta_full: self.beta_full.clone(),
            forced: self.forced.clone(),
        }
    }

    /// The fit's columns: the chosen candidates', then the forced ones.
    pub fn cols(&self, cands: &[Candidate]) -> Vec<usize> {
        let mut c = select::columns(cands, &self.chosen);
        c.extend(self.forced.iter().copied());
        c
    }

    /// The normals of the rows with this hypothesis's noise levels.
    pub fn normals(&self, ncol: usize) -> Vec<select::Normal> {
        select::normals(&self.rows, &self.sigma, ncol, &self.beta_full)
    }
}

/// Every column's estimate: `beta` at `cols`, zero elsewhere.
pub(crate) fn full_beta(ncol: usize, cols: &[usize], beta: &[f64]) -> Vec<f64> {
    let mut b = vec![0.0; ncol];
    for (i, &c) in cols.iter().enumerate() {
        b[c] = beta[i];
    }
    b
}
