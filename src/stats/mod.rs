//! Small statistics shared by every analysis: least-squares fits with
//! honest uncertainties ([`linfit`]), quantiles ([`dist`]) and the rules of evidence that the
//! diagnoses share ([`rules`]), and the robust summaries every caller uses
//! (medians, MAD σ, jackknife σ, smallest step: [`robust`]).

pub mod dist;
pub mod linfit;
pub mod normal;
pub mod robust;
pub mod rules;
