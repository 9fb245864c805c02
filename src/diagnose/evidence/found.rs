//! What the gate decides: an effect named ([`Found`]) or chosen but not
//! named ([`Ambiguous`]).

use crate::diagnose::evidence::Evidence;
use crate::effects::Effect;
use serde::Serialize;
use std::collections::BTreeMap;

/// A named effect with its estimate.
#[derive(Debug, Clone, Serialize)]
pub struct Found {
    /// The effect in the vocabulary.
    pub effect: Effect,
    /// One-sigma uncertainties, by parameter name: the honest ones
    /// (jackknife over runs or fit, whichever is larger, and the model-form
    /// floor, in quadrature).
    pub uncertainty: BTreeMap<String, f64>,
    /// Significance with that uncertainty (σ); NaN for the whole
    /// alternatives (delay, clip), which are chosen by likelihood.
    pub z: f64,
    /// Drop in χ² when it entered.
    pub delta_chi2: f64,
    /// Held-out χ² before and after it entered.
    pub cv: (f64, f64),
    /// Description.
    pub label: String,
    /// The evidence behind it.
    pub evidence: Evidence,
    /// One value for all runs against a value per run
    /// ([`crate::diagnose::select::between_runs`]); `None` for the whole alternatives.
    pub between_runs: Option<crate::diagnose::select::between_runs::Variation>,
}

/// An effect the selection chose but the gate did not name.
#[derive(Debug, Clone, Serialize)]
pub struct Ambiguous {
    /// The effect as fitted.
    pub found: Found,
    /// Why it is not named.
    pub reasons: Vec<String>,
    /// What else could explain the same residual.
    pub alternatives: Vec<String>,
}
