//! # spacearm
//!
//! Check recordings of free-floating and free-flying air-bearing manipulators
//! against the barycentric-vector dynamics model of Papadopoulos, as done in
//! "An experimental evaluation of space manipulator dynamics" (Univ. of
//! Maryland, 2012).
//!
//! The pipeline, module by module (see ARCHITECTURE.md):
//!
//! * [`bundled`]: the recordings and parameter files built into the binary;
//! * [`params`]: vehicle parameter files (TOML), validated;
//! * [`model`]: the chapter-3 model: barycentric vectors, H⁺, C⁺, J⁺,
//!   forward and inverse dynamics, for any planar chain;
//! * [`audit`]: the chapter-3 tables and their internal consistency;
//! * [`recording`]: reading and writing runs, column maps, experiments;
//! * [`signal`], [`analysis`]: the chapter-4 observed-vs-calculated analysis;
//! * [`integrate`]: the alternate analysis of §4.6;
//! * [`sim`], [`effects`]: the simulator and the vocabulary of unmodelled effects;
//! * [`sweep`]: batch comparison of parameter variants;
//! * [`diagnose`]: finding the missing physics from recordings with joint torques;
//! * [`momentum`]: the torque-free core: what conservation predicts for the base along the
//!   recorded joint path, with external forces propagated exactly;
//! * [`torque_free`]: the diagnosis of recordings with no torque (SPOT): the momentum audit's fit;
//! * [`thrusters`]: thruster effects, the allocation of a commanded wrench, and the
//!   thruster-controlled phase: delivered against commanded wrench;
//! * [`stats`]: small statistics shared by every analysis (least squares with honest σ);
//! * [`plot`], [`report`]: figures and HTML reports.
#![warn(missing_docs)]
// Numerical loops index several arrays by the same thesis subscript (D_ij, v_ik);
// iterator chains would hide the formulas.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod audit;
pub mod bundled;
pub mod diagnose;
pub mod effects;
pub mod integrate;
pub mod io;
pub mod math;
pub mod model;
pub mod momentum;
pub mod ode;
pub mod params;
pub mod plot;
pub mod recording;
pub mod report;
pub mod rng;
pub mod signal;
pub mod sim;
pub mod stats;
pub mod sweep;
pub mod thrusters;
pub mod torque_free;
