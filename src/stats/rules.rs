//! The rules of evidence shared by the full diagnosis ([`crate::diagnose`])
//! and the torque-free one ([`crate::torque_free`]).

/// Least significance, in units of the honest σ (a jackknife over runs
/// plus the model-form floor), for an effect to be named.
pub const MIN_Z_HONEST: f64 = 5.0;
