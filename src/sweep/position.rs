//! The position level of a sweep: the alternate analysis (thesis §4.6) with
//! the joint-torque law held fixed across variants.
//!
//! Fitting PD gains for every variant would cost about 0.1 s per run and
//! variant. Instead the law is chosen once per run under the nominal
//! parameters (by default PD gains and, when the BIC asks for it, torque
//! limits fitted to the recorded joint angles, [`fit_pd_auto`]) and held
//! fixed; each variant then costs one integration, about 0.5 ms per run.
//! Per variant, the initial state is re-derived from the recording with the
//! variant's model (the system CM seen by vision depends on the mass
//! distribution), the equations of motion are integrated from line 101, and
//! the RMS errors of the base origin's position (x, y), the attitude θ and
//! the joint angles against the recording are the scores' input.
//!
//! **Which channels are scored.** A PD law fitted under the nominal
//! parameters has absorbed the nominal model's error in the joint angles it
//! was fitted to: on runs simulated with a base inertia 20 % high, the
//! joint-angle errors are smallest at the *nominal* inertia, while the base
//! position and attitude (which the fit does not target, and which follow
//! the joints through momentum conservation) are smallest at the true one
//! (tests/suite/sweep.rs). So with the fitted law the joint angles are reported
//! but left out of the score ([`PositionRun::scored`]); with the thesis's PD
//! law or the measured torques, nothing was fitted and every channel counts.

use crate::integrate::fit::fit_pd_auto;
use crate::integrate::folder::Choice;
use crate::integrate::{
    IntegrateOptions, PdVariant, THESIS_GAINS, TorqueLaw, fill_gaps, integrate_run, prepare, thesis_pd,
};
use crate::model::Model;
use crate::recording::Recording;

/// One run prepared for the position level.
#[derive(Debug, Clone)]
pub struct PositionRun {
    /// The torque law, fixed across variants.
    pub law: TorqueLaw,
    /// Integration settings.
    pub options: IntegrateOptions,
    /// Thrusters fired when field 8 is non-zero.
    pub thrusters: Vec<u32>,
    /// Recorded base origin x, y (m) and attitude (rad), dropouts filled linearly.
    pub base_filled: [Vec<f64>; 3],
    /// Channel ids: `base_x`, `base_y`, `theta`, then `q{j}` per free joint.
    pub channels: Vec<String>,
    /// Whether each channel enters the score: all of them, except the joint
    /// angles when the torque law was fitted to them.
    pub scored: Vec<bool>,
}

/// The unit of a position-level channel id.
pub fn channel_unit(id: &str) -> &'static str {
    if id.starts_with("base_") { "m" } else { "rad" }
}

impl PositionRun {
    /// Choose the torque law under the nominal `model`.
    pub fn new(
        model: &Model,
        thrusters: &[u32],
        rec: &Recording,
        torque: Choice,
        options: &IntegrateOptions,
    ) -> anyhow::Result<PositionRun> {
        let p = prepare(model, thrusters, rec, options)?;
        let tol = options.tolerances();
        let law = match torque {
            Choice::Measured => TorqueLaw::Measured { scale: 1.0 },
            Choice::Pd => TorqueLaw::Pd(thesis_pd(&THESIS_GAINS, &p.q_ss, PdVariant::Corrected)),
            Choice::Fitted => TorqueLaw::Pd(fit_pd_auto(model, &p, &tol).0),
        };
        let mut base_filled = [Vec::new(), Vec::new(), Vec::new()];
        for (c, b) in base_filled.iter_mut().enumerate() {
            *b = fill_gaps(&p.base[c]).0;
        }
        let mut channels = vec!["base_x".to_string(), "base_y".into(), "theta".into()];
        channels.extend(model.free_joints().iter().map(|j| format!("q{j}")));
        let scored = (0..channels.len()).map(|c| c < 3 || torque != Choice::Fitted).collect();
        let run = PositionRun {
            law,
            options: *options,
            thrusters: thrusters.to_vec(),
            base_filled,
            channels,
            scored,
        };
        // The nominal must integrate, or there is nothing to compare with.
        run.errors(model, rec).map_err(|e| anyhow::anyhow!(e))?;
        Ok(run)
    }

    /// RMS errors (in the order of [`channels`](Self::channels)) of the
    /// integration under `model` against the recording, over the lines from
    /// line 101 on. An integration that fails gives an error message.
    pub fn errors(&self, model: &Model, rec: &Recording) -> Result<Vec<f64>, String> {
        let p = prepare(model, &self.thrusters, rec, &self.options).map_err(|e| e.to_string())?;
        let traj = integrate_run(model, &p, &self.law, &self.options.tolerances())
            .map_err(|e| format!("{}: {e}", rec.source.display()))?;
        let rms = |a: &[f64], b: &[f64]| -> f64 {
            let (mut s, mut n) = (0.0, 0usize);
            for (x, y) in a.iter().zip(b) {
                if x.is_finite() && y.is_finite() {
                    s += (x - y) * (x - y);
                    n += 1;
                }
            }
            if n == 0 { f64::NAN } else { (s / n as f64).sqrt() }
        };
        let mut out = Vec::with_capacity(self.channels.len());
        for c in 0..3 {
            out.push(rms(&self.base_filled[c][traj.first..], &traj.base[c]));
        }
        for (k, q) in traj.q.iter().enumerate() {
            out.push(rms(&p.q[k][traj.first..], q));
        }
        Ok(out)
    }
}
