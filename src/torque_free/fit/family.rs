//! The candidate physics of the audit-only diagnosis, their parameters and
//! the bounds of plausibility.

use super::*;
use crate::effects::Effect;
use crate::params::Params;
use serde::Serialize;

/// A family of candidate physics for the audit-only diagnosis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Family {
    /// The inertia of a link (`inertia_error`).
    Inertia {
        /// Link.
        link: usize,
    },
    /// The mass of a link (`mass_error`).
    Mass {
        /// Link.
        link: usize,
    },
    /// The position of a joint on the link before it (`joint_position`).
    JointPosition {
        /// Joint.
        joint: usize,
    },
    /// Friction of the base on the table (`base_friction`).
    BaseFriction,
    /// A tilted table (`table_tilt`): in-plane gravity on the system CM.
    TableTilt,
    /// The camera's tracked point off the base CM (`tracked_point`, link 0).
    TrackedPoint,
}

impl Family {
    /// The nominal parameters.
    pub fn nominal(&self, p: &Params) -> Vec<f64> {
        match *self {
            Family::Inertia { link } => vec![p.file.links[link].inertia],
            Family::Mass { link } => vec![p.file.links[link].mass],
            Family::JointPosition { joint } => p.file.links[joint - 1].next.to_vec(),
            Family::BaseFriction | Family::TableTilt | Family::TrackedPoint => vec![0.0, 0.0],
        }
    }

    /// The effect with parameters `v`.
    pub fn effect(&self, v: &[f64]) -> Effect {
        match *self {
            Family::Inertia { link } => Effect::InertiaError { link, inertia: v[0] },
            Family::Mass { link } => Effect::MassError { link, mass: v[0] },
            Family::JointPosition { joint } => Effect::JointPosition {
                joint,
                x: v[0],
                y: v[1],
            },
            Family::BaseFriction => Effect::BaseFriction { c: v[0], c_rot: v[1] },
            Family::TableTilt => Effect::TableTilt { gx: v[0], gy: v[1] },
            Family::TrackedPoint => Effect::TrackedPoint { x: v[0], y: v[1] },
        }
    }

    /// Steps for the numerical derivatives.
    pub(super) fn steps(&self, p: &Params) -> Vec<f64> {
        match *self {
            Family::Inertia { link } => vec![1e-3 * p.file.links[link].inertia.max(1e-3)],
            Family::Mass { link } => vec![1e-3 * p.file.links[link].mass.max(1e-2)],
            Family::JointPosition { .. } => vec![1e-4, 1e-4],
            // N s/m on a ~10 kg base, N m s/rad on ~0.2 kg m².
            Family::BaseFriction => vec![1e-3, 1e-4],
            // m/s²: 0.1 mrad of tilt.
            Family::TableTilt => vec![1e-3, 1e-3],
            // m: a millimetre on the platform.
            Family::TrackedPoint => vec![1e-3, 1e-3],
        }
    }

    /// Whether parameters `v` are physical.
    pub fn physical(&self, v: &[f64]) -> bool {
        match self {
            Family::Inertia { .. } | Family::Mass { .. } => v[0] > 0.0,
            Family::JointPosition { .. } | Family::TableTilt | Family::TrackedPoint => {
                v.iter().all(|x| x.is_finite() && x.abs() < 10.0)
            }
            Family::BaseFriction => v.iter().all(|x| *x >= 0.0),
        }
    }

    /// The nearest physical parameters (friction is not negative).
    pub(super) fn clamp(&self, v: Vec<f64>) -> Vec<f64> {
        match self {
            Family::BaseFriction => v.into_iter().map(|x| x.max(0.0)).collect(),
            Family::Inertia { .. } | Family::Mass { .. } => v.into_iter().map(|x| x.max(1e-9)).collect(),
            _ => v,
        }
    }

    /// The candidates for a vehicle: the base inertia, every arm link's
    /// mass, the shoulder's position and the camera's tracked point. (A
    /// tilt and base friction act after the motion, where every run's own
    /// drift terms take them; they are read across the runs by
    /// [`crate::torque_free::characterise`].)
    pub fn all(p: &Params) -> Vec<Family> {
        let mut v = vec![Family::Inertia { link: 0 }];
        v.extend((1..p.file.links.len()).map(|link| Family::Mass { link }));
        v.push(Family::JointPosition { joint: 1 });
        v.push(Family::TrackedPoint);
        v
    }

    /// The effect's term name (`inertia_error[0]`).
    pub fn term(&self) -> String {
        crate::effects::term_name(&self.effect(&[1.0, 0.0]))
    }
}

/// A fitted mass or inertia further than this factor from the nominal (a
/// weighed mass, a CAD inertia) is not a plausible correction but a fit
/// absorbing something else.
pub const PLAUSIBLE_FACTOR: f64 = 3.0;

/// Largest plausible error of a joint's position (m).
pub const PLAUSIBLE_JOINT_SHIFT: f64 = 0.1;

/// Largest plausible offset of the tracked point from the base CM (m): the
/// platform is about 0.3 m across.
pub const PLAUSIBLE_TRACKED_OFFSET: f64 = 0.15;

/// Largest plausible table tilt (m/s²; 5 mrad).
pub const PLAUSIBLE_TILT: f64 = 0.05;

/// Why a fitted candidate is not a plausible correction, if it is not.
pub(super) fn implausible(f: &CandidateFit) -> Option<String> {
    let v = &f.value;
    let n = &f.nominal;
    match f.family {
        Family::Inertia { .. } | Family::Mass { .. } => {
            let r = v[0] / n[0];
            (!(1.0 / PLAUSIBLE_FACTOR..=PLAUSIBLE_FACTOR).contains(&r)).then(|| {
                format!(
                    "the fit puts it at {:.4} against the nominal {:.4}, {r:.2} times: not a plausible correction (more than {PLAUSIBLE_FACTOR}× off), so it absorbs something else",
                    v[0], n[0]
                )
            })
        }
        Family::JointPosition { .. } => {
            let d = (v[0] - n[0]).hypot(v[1] - n[1]);
            (d > PLAUSIBLE_JOINT_SHIFT).then(|| {
                format!(
                    "the fit moves the joint by {:.0} mm from the drawings, more than {:.0} mm: not a plausible correction",
                    1e3 * d,
                    1e3 * PLAUSIBLE_JOINT_SHIFT
                )
            })
        }
        Family::TableTilt => {
            let g = v[0].hypot(v[1]);
            (g > PLAUSIBLE_TILT).then(|| format!("a tilt of {:.1} mrad is not a plausible table", 1e3 * g / 9.80665))
        }
        Family::TrackedPoint => {
            let d = v[0].hypot(v[1]);
            (d > PLAUSIBLE_TRACKED_OFFSET).then(|| {
                format!(
                    "the fit puts the tracked point {:.0} mm from the base CM, more than {:.0} mm: off the platform",
                    1e3 * d,
                    1e3 * PLAUSIBLE_TRACKED_OFFSET
                )
            })
        }
        Family::BaseFriction => None,
    }
}
