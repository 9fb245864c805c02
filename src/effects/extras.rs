//! Physics outside the vocabulary ("extras"): simulator-only effects that
//! the diagnosis cannot name, so that a recovery matrix can test that it
//! reports them as unexplained instead of forcing them onto an effect of
//! the vocabulary. They are written in the effects file as `[[extra]]`
//! tables (never `[[effect]]`), and `truth.json` lists them under
//! `"extras"` (never under `"effects"`), each with the generalized
//! coordinates its generalized force acts on (`acts_on`, conventions.md's
//! last paragraph) and a one-line description:
//!
//! ```toml
//! [[extra]]
//! id = "tether"          # a linear spring from the table to the base
//! anchor = [0.0, 0.0]    # m, Table frame
//! at = [-0.121, 0.0]     # m, link 0
//! k = 0.5                # N/m
//! rest_length = 0.0      # m (default 0)
//!
//! [[extra]]
//! id = "base_force"      # a constant force fixed in link 0 (a leaking thruster)
//! at = [-0.156, 0.127]   # m, link 0
//! force = [0.0, 0.02]    # N, link 0 axes
//!
//! [[extra]]
//! id = "joint_spring"    # a cable harness: τ = −k (q − q0)
//! joint = 1
//! k = 0.05               # N m/rad
//! q0 = 0.0               # rad
//!
//! [[extra]]
//! id = "accel_scale"     # accelerometer scale factor, fields 6–7
//! k = 1.03
//! ```
//!
//! `acts_on` is exact in the thesis's coordinates u = (x_cm, y_cm, θ, q):
//! a force at a point of the base has the generalized force J_pᵀF, and
//! with the CM as the translational coordinate ∂r_p/∂q_j ≠ 0 (turning a
//! joint at fixed CM and θ moves the base), so a tether or a base force
//! acts on x_cm, y_cm, θ *and* every free joint. A joint torque acts on
//! that joint alone; a sensor error on no coordinate (`acts_on` empty, and
//! `sensor_fields` names the `Data.txt` fields it corrupts).

use serde::{Deserialize, Serialize};

/// One extra, as written in the effects file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "id", rename_all = "snake_case", deny_unknown_fields)]
pub enum Extra {
    /// A linear spring (pushing and pulling) of stiffness k and rest length
    /// L from a fixed anchor on the table to a point of the base:
    /// F = −k (|d| − L) d/|d|, d = r_p − anchor (Table frame).
    Tether {
        /// Anchor, Table frame (m).
        anchor: [f64; 2],
        /// Attachment point on the base, link 0 frame (m).
        at: [f64; 2],
        /// Stiffness (N/m), ≥ 0.
        k: f64,
        /// Rest length (m), ≥ 0.
        #[serde(default)]
        rest_length: f64,
    },
    /// A constant force fixed in the base frame, acting at a base point (a
    /// leaking thruster, a cable dragged along with the base).
    BaseForce {
        /// Point of application, link 0 frame (m).
        at: [f64; 2],
        /// Force, link 0 axes (N).
        force: [f64; 2],
    },
    /// A torque −k (q_j − q0) on a joint, equal and opposite on its two
    /// links (a cable harness); nothing when the joint is locked.
    JointSpring {
        /// Joint, 1..N.
        joint: usize,
        /// Stiffness (N m/rad), ≥ 0.
        k: f64,
        /// Neutral angle (rad).
        q0: f64,
    },
    /// An accelerometer scale factor: fields 6–7 read k times the specific
    /// force (before the sensor's noise).
    AccelScale {
        /// Dimensionless, > 0.
        k: f64,
    },
    /// An angular impulse on the base while the arm powers on (SPOT only):
    /// a torque J / duration about +z on link 0 from the power-on for
    /// `duration` s, with J drawn per run from N(impulse, spread²) and, with
    /// `random_sign`, a random sign; the base keeps the angular momentum it
    /// gives after the arm has stopped.
    PowerOnImpulse {
        /// Mean size of J (N m s).
        impulse: f64,
        /// 1σ of J between runs (N m s), ≥ 0.
        #[serde(default)]
        spread: f64,
        /// Duration of the torque (s), > 0.
        #[serde(default = "power_on_impulse_duration")]
        duration: f64,
        /// Each run's J gets a random sign.
        #[serde(default)]
        random_sign: bool,
    },
}

fn power_on_impulse_duration() -> f64 {
    0.5
}

/// An extra as `truth.json` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExtraTruth {
    /// The extra and its parameters (`id`, …).
    #[serde(flatten)]
    pub extra: Extra,
    /// Generalized coordinates its generalized force acts on.
    pub acts_on: Vec<String>,
    /// `Data.txt` fields it corrupts directly (sensor extras only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensor_fields: Vec<u32>,
    /// What it is, in one line.
    pub description: String,
}

impl Extra {
    /// The identifier.
    pub fn id(&self) -> &'static str {
        match self {
            Extra::Tether { .. } => "tether",
            Extra::BaseForce { .. } => "base_force",
            Extra::JointSpring { .. } => "joint_spring",
            Extra::AccelScale { .. } => "accel_scale",
            Extra::PowerOnImpulse { .. } => "power_on_impulse",
        }
    }

    /// Check the parameters against a vehicle with `n_joints` joints.
    pub fn check(&self, n_joints: usize) -> Result<(), String> {
        let finite2 = |name: &str, v: [f64; 2]| {
            if v[0].is_finite() && v[1].is_finite() {
                Ok(())
            } else {
                Err(format!("`{name}` = {v:?}: expected finite [x, y] (m or N)"))
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("`{name}` = {v}: expected a finite number ≥ 0"))
            }
        };
        match *self {
            Extra::Tether {
                anchor,
                at,
                k,
                rest_length,
            } => finite2("anchor", anchor)
                .and(finite2("at", at))
                .and(nonneg("k", k))
                .and(nonneg("rest_length", rest_length)),
            Extra::BaseForce { at, force } => finite2("at", at).and(finite2("force", force)),
            Extra::JointSpring { joint, k, q0 } => {
                if !(1..=n_joints).contains(&joint) {
                    Err(format!("`joint` = {joint}: the vehicle has joints 1..={n_joints}"))
                } else if !q0.is_finite() {
                    Err(format!("`q0` = {q0}: expected a finite angle (rad)"))
                } else {
                    nonneg("k", k)
                }
            }
            Extra::AccelScale { k } => {
                if k.is_finite() && k > 0.0 {
                    Ok(())
                } else {
                    Err(format!("`k` = {k}: expected a positive, finite number"))
                }
            }
            Extra::PowerOnImpulse {
                impulse,
                spread,
                duration,
                ..
            } => {
                if !impulse.is_finite() {
                    Err(format!(
                        "`impulse` = {impulse}: expected a finite angular impulse (N m s)"
                    ))
                } else if !(duration.is_finite() && duration > 0.0) {
                    Err(format!("`duration` = {duration}: expected a positive, finite time (s)"))
                } else {
                    nonneg("spread", spread)
                }
            }
        }
    }

    /// The generalized coordinates the extra's generalized force acts on,
    /// for a chain whose free joints (original numbers) are `free`.
    pub fn acts_on(&self, free: &[usize]) -> Vec<String> {
        match *self {
            Extra::Tether { .. } | Extra::BaseForce { .. } => ["x_cm", "y_cm", "theta"]
                .iter()
                .map(|s| s.to_string())
                .chain(free.iter().map(|j| format!("q{j}")))
                .collect(),
            Extra::JointSpring { joint, .. } => {
                if free.contains(&joint) {
                    vec![format!("q{joint}")]
                } else {
                    vec![]
                }
            }
            Extra::AccelScale { .. } => vec![],
            // A pure torque on link 0: δW = n δθ, nothing on the CM or the joints.
            Extra::PowerOnImpulse { .. } => vec!["theta".into()],
        }
    }

    /// `Data.txt` fields the extra corrupts directly (sensor extras).
    pub fn sensor_fields(&self) -> Vec<u32> {
        match self {
            Extra::AccelScale { .. } => vec![6, 7],
            _ => vec![],
        }
    }

    /// One line: what it is.
    pub fn description(&self, free: &[usize]) -> String {
        match *self {
            Extra::Tether {
                anchor,
                at,
                k,
                rest_length,
            } => format!(
                "a linear spring, k = {k} N/m, rest length {rest_length} m, from ({}, {}) m on the table to ({}, {}) m on the base: an external force on the base that grows with the distance",
                anchor[0], anchor[1], at[0], at[1]
            ),
            Extra::BaseForce { at, force } => format!(
                "a constant force ({}, {}) N along link 0's axes at ({}, {}) m on the base (a leaking thruster): it turns with the base",
                force[0], force[1], at[0], at[1]
            ),
            Extra::JointSpring { joint, k, q0 } => {
                if free.contains(&joint) {
                    format!(
                        "a torque −{k}·(q{joint} − {q0}) N m on joint {joint} (a cable harness), equal and opposite on its two links"
                    )
                } else {
                    format!(
                        "a torque −{k}·(q{joint} − {q0}) N m on joint {joint}, which is locked in this experiment: the brace holds it, so it changes nothing"
                    )
                }
            }
            Extra::AccelScale { k } => format!(
                "the accelerometer reads {k} times the specific force on both axes (fields 6–7): a sensor error, no generalized force"
            ),
            Extra::PowerOnImpulse {
                impulse,
                spread,
                duration,
                random_sign,
            } => format!(
                "an angular impulse of {}{impulse} N m s (1σ {spread} between runs; each run's value in runs[].power_on_impulse) about +z on the base, spread over the {duration} s after the arm powers on: the base keeps turning after the arm stops",
                if random_sign { "± " } else { "" }
            ),
        }
    }

    /// The entry of `truth.json`.
    pub fn truth(&self, free: &[usize]) -> ExtraTruth {
        ExtraTruth {
            extra: *self,
            acts_on: self.acts_on(free),
            sensor_fields: self.sensor_fields(),
            description: self.description(free),
        }
    }
}
