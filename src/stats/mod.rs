//! Small statistics shared by every analysis: least-squares fits with
//! honest uncertainties ([`linfit`]), quantiles ([`dist`]) and the rules of evidence that the
//! diagnoses share ([`rules`]).

pub mod dist;
pub mod linfit;
pub mod normal;
pub mod rules;
