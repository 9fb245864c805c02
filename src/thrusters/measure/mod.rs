//! The thruster-controlled phase (issue 11): does the thrust delivered
//! match the thrust commanded?
//!
//! A log that records the commanded wrench on the base (SPOT's
//! `RED_Fx_Sat_N`, `RED_Fy_Sat_N`, Table frame, [`BaseWrench`]) but no motor
//! current cannot be given the chapter-4 analysis; it can be given chapter
//! 4's thruster experiment instead. The only external force on the vehicle
//! is the thrust, so the **system** CM accelerates at F/M whatever the arm
//! does. This module compares the system-CM acceleration observed by the
//! position system with the commanded force divided by the total mass M
//! ([`Model::total_mass`]), both in the Table frame, and fits the ratio
//! delivered / commanded.
//!
//! Per run ([`analyze_run_thrust`]):
//!
//! 1. **The controlled phase** ([`controlled_phase`]): the longest stretch
//!    of lines with a non-zero commanded force, zero gaps of at most
//!    [`ThrustOptions::max_zero_gap`] inside it (a thruster deadband; those
//!    lines command zero and are kept), from the first line with known joint
//!    angles on.
//! 2. **The system CM** ([`system_cm`]): r_cm = r₀ − R(θ)·ρ₀(q), with ρ₀
//!    the base origin relative to the system CM in link 0 components (as
//!    [`super::analyze_run`] computes it), from the pose on every line with
//!    a fresh stamp and the joint angles of that line (the last known angles
//!    where a joint reads NaN).
//! 3. **The observed acceleration**: at each fresh pose of the phase, the
//!    curvature of a least-squares quadratic in real time, over the fresh
//!    poses within ± W/2 ([`ThrustOptions::window`], 1 s: about 16 poses),
//!    with at least [`ThrustOptions::min_window_poses`] poses and 3 on each
//!    side; poses more than [`ThrustOptions::outlier_sigmas`] robust σ from
//!    their own window's fit are position-system glitches and are left out
//!    (one pass). The slope of the same fit gives the velocity.
//! 4. **The commanded acceleration, smoothed the same way**: F/M held over
//!    each line (from its time to the next line's), integrated twice
//!    exactly into a "commanded position", sampled at the *same* stamps
//!    shifted by a delay d and passed through the *same* fits. Both sides
//!    then have the same smoothing kernel and the same time base.
//! 5. **The ratio**: the least-squares slope of observed on commanded
//!    acceleration, x and y pooled, with an intercept per axis and per
//!    block of [`ThrustOptions::block`] seconds: a steady acceleration the
//!    command does not explain (the table's tilt under the vehicle's slowly
//!    changing position, drag of the air pads) is not the thrust's, and the
//!    controller, which fights it, would otherwise bias the slope.
//! 6. **The delay**: the position system lags (the pose trails the encoders
//!    by ~0.4 s at a motion's start on SPOT) and thrusters take time to act:
//!    d is searched over 0 to [`ThrustOptions::max_delay`] in steps of
//!    [`ThrustOptions::delay_step`] and the one with the least residual is
//!    kept; the ratio is reported at that delay (and at d = 0).
//! 7. **The velocity change**: the same comparison on v(t + D) − v(t) for
//!    D = [`ThrustOptions::velocity_span`] (2 s) against ∫ F/M dt over the
//!    same interval (through the same fits), at the acceleration's delay:
//!    less noisy than the curvature, and sensitive to slower content.
//! 8. **Uncertainty**: the samples overlap (each window holds ~16 poses)
//!    and the residuals are correlated over seconds, so the line count says
//!    nothing about the error. σ comes from a block bootstrap
//!    ([`ThrustOptions::bootstrap`] resamplings of the blocks, delay
//!    re-searched each time). Across runs, the pooled ratio (a common slope
//!    at a common delay, each run keeping its own intercepts) has its σ from
//!    a jackknife over runs ([`pool`]).
//!
//! **Too short to measure.** A run needs at least
//! [`ThrustOptions::min_blocks`] blocks of [`ThrustOptions::block`] s, each
//! with [`ThrustOptions::min_windows_per_block`] fitted windows: with the
//! defaults a controlled phase of at least 1 s (the longest delay tried:
//! the windows start that far into the phase, so that every delay is tried
//! on the same windows) + W + 4 × 5 s = 22 s (about 350 fresh poses). Below that a ratio could be printed but its σ could not be
//! trusted, so the run says "too short to measure" instead ([`ThrustStatus`]).
//!
//! **Time stamps** ([`TIME_BASE`]): only poses with a fresh stamp enter the
//! fits, each at its own stamp; the fits are in real time, never by line
//! index; a constant offset between the stamps and the command is the
//! fitted delay.

mod folder;
mod options;
mod output;
mod ratio;
mod run;
mod windows;

pub use folder::*;
pub use options::*;
pub use output::*;
pub use ratio::*;
pub use run::*;
use windows::*;
