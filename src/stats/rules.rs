//! The rules of evidence shared by the full diagnosis ([`crate::diagnose`])
//! and the torque-free one ([`crate::torque_free`]).

/// Least significance, in units of the honest σ (a jackknife over runs
/// plus the model-form floor), for an effect to be named.
pub const MIN_Z_HONEST: f64 = 5.0;

/// Largest tension, in σ of the runs' estimate and the stated prior
/// combined, between what the runs say about a parameter and what the
/// vehicle file says it knows from the bench, for a candidate to be named.
pub const MAX_PRIOR_TENSION: f64 = 3.0;
