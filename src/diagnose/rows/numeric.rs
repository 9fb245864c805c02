//! Candidates the rows are not linear in: a link's mass (it moves the
//! barycentric vectors, H⁺ and where the camera's pose puts the CM) and an
//! encoder's zero offset. Their columns are numerical derivatives: the rows
//! rebuilt with the parameter stepped by δ, x = (y(p) − y(p + δ)) / δ, so
//! that a fitted β is the parameter's error to first order. The fit is then
//! repeated with the rows rebuilt at the estimate (one Gauss–Newton step),
//! and the change it makes is the linearisation's error, which the
//! evidence reports.

use crate::diagnose::candidates::{Candidate, Kind};
use crate::diagnose::rows::{RowForm, RunRows, RunSignals};
use crate::model::Model;
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use std::collections::BTreeMap;

/// Step of a link mass (relative).
pub const MASS_STEP: f64 = 0.01;
/// Step of a zero offset (rad).
pub const OFFSET_STEP: f64 = 0.01;

/// Per numerical candidate: its step and, for a mass, each run's model
/// with the mass stepped.
pub struct Steps {
    /// Candidate index → (δ, models per run; empty for an offset).
    pub steps: BTreeMap<usize, (f64, Vec<Model>)>,
}

impl Steps {
    /// The steps of every numerical candidate (a run whose stepped model
    /// cannot be built drops the candidate).
    pub fn new(cands: &[Candidate], runs: &[(Recording, Model)], params: &Params, experiment: &Experiment) -> Steps {
        let mut steps = BTreeMap::new();
        for (ci, c) in cands.iter().enumerate() {
            match c.kind {
                Kind::Mass(l) => {
                    let d = MASS_STEP * c.nominal.abs().max(1e-3);
                    let mut p = params.clone();
                    p.file.links[l].mass += d;
                    let models: Option<Vec<Model>> = runs
                        .iter()
                        .map(|(r, _)| crate::analysis::run_model(&p, experiment, r).ok().map(|m| m.0))
                        .collect();
                    if let Some(m) = models {
                        steps.insert(ci, (d, m));
                    }
                }
                Kind::JointOffset(_) => {
                    steps.insert(ci, (OFFSET_STEP, Vec::new()));
                }
                _ => {}
            }
        }
        Steps { steps }
    }
}

/// Fill the numerical columns of one run's rows.
#[allow(clippy::too_many_arguments)]
pub fn fill(
    rows: &mut RunRows,
    run: usize,
    model: &Model,
    thrusters: &[u32],
    s: &RunSignals,
    cands: &[Candidate],
    form: &RowForm,
    steps: &Steps,
) {
    let (offs, _) = crate::diagnose::candidates::column_offsets(cands);
    // Only the stepped rows' measurements are read.
    for (&ci, (d, models)) in &steps.steps {
        let stepped = match cands[ci].kind {
            Kind::Mass(_) => crate::diagnose::rows::measurements(&models[run], thrusters, s, form),
            Kind::JointOffset(k) => {
                let mut s2 = s.clone();
                for q in s2.q[k].iter_mut() {
                    *q += d;
                }
                crate::diagnose::rows::measurements(model, thrusters, &s2, form)
            }
            _ => continue,
        };
        let key = |r: &crate::diagnose::rows::Row| (r.group, r.t.0.to_bits(), r.t.1.to_bits());
        // The step moves no reading across finite/NaN, so the stepped rows
        // are normally the same rows in the same order; where they are not,
        // each row is matched by its group and span (a row the step lost
        // gets a zero column).
        if stepped.rows.len() == rows.rows.len() && stepped.rows.iter().zip(&rows.rows).all(|(a, b)| key(a) == key(b)) {
            for (r, r2) in rows.rows.iter_mut().zip(&stepped.rows) {
                r.x[offs[ci]] = (r.y - r2.y) / d;
            }
            continue;
        }
        let by: BTreeMap<_, f64> = stepped.rows.iter().map(|r| (key(r), r.y)).collect();
        for r in rows.rows.iter_mut() {
            let y2 = by.get(&key(r)).copied().unwrap_or(r.y);
            r.x[offs[ci]] = (r.y - y2) / d;
        }
    }
}
