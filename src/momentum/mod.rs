//! The momentum audit: what conservation predicts for the base along the
//! recorded joint path, against what the camera saw.
//!
//! With no external force, the angular momentum about the system CM,
//! L = H_θθ(q) θ̇ + Σ_k H_θk(q) q̇_k, and the CM's velocity are constant.
//! Along a recorded joint path the base's rotation therefore follows
//!
//!   dθ = −Σ_k (H_θk / H_θθ)(q) dq_k + (L / H_θθ(q)) dt,
//!
//! whose first term needs neither torques nor a clock: it is a path
//! integral over the encoder readings. The base origin follows
//! r₀ = r_cm + R(θ) ⁰ρ_o(q), with r_cm moving in a straight line. The audit
//! fits the few unknowns of a run (θ and L at the start, r_cm and v_cm)
//! together with two ratios, recorded to predicted: ρ for the rotation the
//! arm's motion causes and κ for the translation. On quiet lines only
//! (before and after the motion) these ratios are immune to a lag or a
//! time warp between the camera and the encoders; the clock enters only
//! through the slow drift.
//!
//! The same propagation, with external forces (puck drag, a tilt, a
//! thrust), is exact for the base: it integrates L and v_cm line by line
//! along the recorded joints, so it is linear in the run's initial state
//! and the audit with effects is as exact as the nominal one
//! ([`ExternalModel`]).

mod audit;
mod folder;
mod misfit;
mod path;
mod propagate;

pub use audit::{AuditStatus, Fitted, Lines, MIN_ROTATION, PROPAGATION_PRECISION, QUIET_EXCESS, RunAudit, audit_run};
pub use folder::{FolderAudit, audit_folder, audit_with_effects, audit_with_effects_per_run, from_runs, pool};
pub use misfit::{Misfit, misfit};
pub use path::{BasePath, Span, find_span};
pub(crate) use path::{SpanData, held_joints, origin_offsets};
pub use propagate::{Added, cm_velocity, cm_velocity_with};
pub(crate) use propagate::{Response, Responses, propagate};

use crate::math::{Vec2, rotate};

/// The external forces on the base the propagation includes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalModel {
    /// Puck drag c (N s/m): −c v at every puck.
    pub drag: f64,
    /// In-plane gravity (m/s², Table frame).
    pub tilt: Vec2,
    /// Thrusters fired when the thrust field is non-zero.
    pub thrusters: Vec<u32>,
    /// Delivered over commanded thrust.
    pub thrust_scale: f64,
    /// Base friction on the table: (c N s/m, c_rot N m s/rad), a force
    /// −c v_cm and a torque −c_rot θ̇.
    pub base_friction: (f64, f64),
}

impl ExternalModel {
    /// The same drag (which couples the base's motion to itself) with no
    /// forcing: for the responses to the initial state.
    pub fn homogeneous(&self) -> ExternalModel {
        ExternalModel {
            drag: self.drag,
            tilt: Vec2::zeros(),
            thrusters: self.thrusters.clone(),
            thrust_scale: 0.0,
            base_friction: self.base_friction,
        }
    }
}

impl Default for ExternalModel {
    fn default() -> Self {
        ExternalModel {
            drag: 0.0,
            tilt: Vec2::zeros(),
            thrusters: Vec::new(),
            thrust_scale: 1.0,
            base_friction: (0.0, 0.0),
        }
    }
}

#[allow(non_snake_case)]
pub(crate) fn R(theta: f64, v: Vec2) -> Vec2 {
    rotate(theta, v)
}

/// The vehicle and the external forces with the effects that change them
/// (the sensor effects aside).
pub fn effect_model(
    params: &crate::params::Params,
    experiment: &crate::recording::Experiment,
    effects: &[crate::effects::Effect],
) -> (crate::params::Params, ExternalModel) {
    use crate::effects::Effect;
    let mut p = params.clone();
    let mut ext = ExternalModel {
        thrusters: experiment.thrusters.clone(),
        ..Default::default()
    };
    for e in effects {
        match *e {
            Effect::PuckDrag { c } => ext.drag += c,
            Effect::TableTilt { gx, gy } => ext.tilt += Vec2::new(gx, gy),
            Effect::ThrustScale { k } => ext.thrust_scale = k,
            Effect::InertiaError { link, inertia } => p.file.links[link].inertia = inertia,
            Effect::MassError { link, mass } => p.file.links[link].mass = mass,
            Effect::JointPosition { joint, x, y } => p.file.links[joint - 1].next = [x, y],
            Effect::BaseFriction { c, c_rot } => {
                ext.base_friction.0 += c;
                ext.base_friction.1 += c_rot;
            }
            // A slope with no gradient is a tilt.
            Effect::TableSlope {
                gx,
                gy,
                gxx: 0.0,
                gxy: 0.0,
                gyx: 0.0,
                gyy: 0.0,
            } => ext.tilt += Vec2::new(gx, gy),
            // Not in this model: see `not_modelled`.
            Effect::TableSlope { .. }
            | Effect::ThrusterScale { .. }
            | Effect::ThrustAxisScale { .. }
            | Effect::ThrustValveDecay { .. }
            | Effect::TrackedPoint { .. } => {}
            // Sensor-side (handled by the audit's readings) or internal.
            Effect::JointViscous { .. }
            | Effect::JointCoulomb { .. }
            | Effect::TorqueConstant { .. }
            | Effect::CurrentClip { .. }
            | Effect::ImuOffset { .. }
            | Effect::GyroBias { .. }
            | Effect::EncoderDelay { .. }
            | Effect::JointOffset { .. } => {}
        }
    }
    (p, ext)
}

/// The effects that change the motion the momentum audit predicts but that
/// its model ([`effect_model`], [`ExternalModel`]) cannot represent: a
/// table slope with a gradient, the thrusters' own effects (the audit
/// scales the logged wrench as a whole), a tracked point off the base CM
/// (the audit reads the pose as the CM's). An audit "with the effects" is
/// without these; a caller says so.
pub fn not_modelled(effects: &[crate::effects::Effect]) -> Vec<crate::effects::Effect> {
    use crate::effects::Effect;
    effects
        .iter()
        .filter(|e| match e {
            Effect::TableSlope { gxx, gxy, gyx, gyy, .. } => [gxx, gxy, gyx, gyy].iter().any(|v| **v != 0.0),
            Effect::ThrusterScale { .. }
            | Effect::ThrustAxisScale { .. }
            | Effect::ThrustValveDecay { .. }
            | Effect::TrackedPoint { .. } => true,
            _ => false,
        })
        .copied()
        .collect()
}

/// Whether an effect changes the momentum audit (external forces, masses,
/// inertias, the joint path).
pub fn moves_audit(e: &crate::effects::Effect) -> bool {
    use crate::effects::Effect;
    matches!(
        e,
        Effect::PuckDrag { .. }
            | Effect::TableTilt { .. }
            | Effect::ThrustScale { .. }
            | Effect::InertiaError { .. }
            | Effect::MassError { .. }
            | Effect::JointOffset { .. }
            | Effect::EncoderDelay { .. }
            | Effect::JointPosition { .. }
            | Effect::BaseFriction { .. }
    ) || (matches!(e, Effect::TableSlope { .. }) && not_modelled(std::slice::from_ref(e)).is_empty())
}
