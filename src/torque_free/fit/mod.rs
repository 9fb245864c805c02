//! The diagnosis of recordings with no torque: the momentum audit as the
//! measure of fit.
//!
//! A real log often records no motor current (Carleton's SPOT logs do not),
//! so Lagrange's equations cannot be compared. Conservation still can: while
//! no thruster fires, the base's attitude and position follow from the
//! recorded joint path ([`crate::momentum`]). Each candidate physics changes
//! that prediction: the base inertia only the rotation, an arm link's mass
//! the rotation and the translation, the shoulder's position both in
//! another proportion, and friction of the base on the table the drift
//! after the motion. Here a candidate's parameters are fitted to the quiet
//! lines of every run (before and after the arm's motion, where a lag of
//! the camera behind the encoders does not enter) with the run's own
//! initial attitude, angular momentum, CM position and velocity projected
//! out, and the model's ratios held at 1, so that the rotation, the
//! translation and the drift all weigh in.
//!
//! The evidence is at the level of runs, which are the independent draws:
//! - each candidate is refitted without each run in turn (a linearised
//!   jackknife: one Gauss-Newton step from the full fit), which gives the
//!   parameter's σ and the misfit of the run it did not see;
//! - a second model form (the quiet lines moved 0.5 s away from the motion)
//!   gives a model-form floor, added to the σ;
//! - a candidate is named when it is physical, lies at least
//!   [`crate::stats::rules::MIN_Z_HONEST`] σ from the nominal and improves most
//!   held-out runs; two candidates whose held-out misfits the runs cannot
//!   tell apart (a paired comparison over runs) are reported as ambiguous.

mod family;
mod gauss_newton;
mod outliers;
mod problem;
mod select;

pub use family::*;
pub use gauss_newton::*;
pub use outliers::*;
pub use problem::*;
pub use select::*;
