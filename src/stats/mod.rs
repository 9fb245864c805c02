//! Small statistics shared by every analysis: least-squares fits with
//! honest uncertainties ([`linfit`]) and the rules of evidence that the
//! diagnoses share ([`rules`]).

pub mod linfit;
pub mod rules;
