//! The vocabulary of unmodelled effects (conventions.md, "Unmodelled effects:
//! one vocabulary"). The simulator's effects file, the `truth.json` beside
//! simulated runs and the missing-physics report all use these identifiers
//! and parameters, in SI units unless stated. Joints are numbered 1..N and
//! links 0..N (0 = base).

pub mod extras;
mod file;

pub use extras::Extra;
pub use file::{
    EffectsError, EffectsSpec, Spread, load, load_for_run, load_with_extras, load_with_extras_for_run, parse,
    parse_for_run, parse_with_extras, resolve_for_run,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

/// One effect with its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "id", rename_all = "snake_case", deny_unknown_fields)]
pub enum Effect {
    /// Friction torque −b q̇ on a joint (equal and opposite on its two links).
    JointViscous {
        /// Joint, 1..N.
        joint: usize,
        /// N m s/rad, ≥ 0.
        b: f64,
    },
    /// Friction torque −f sgn(q̇) on a joint, smoothed near q̇ = 0.
    JointCoulomb {
        /// Joint, 1..N.
        joint: usize,
        /// N m, ≥ 0.
        f: f64,
    },
    /// Every air-bearing puck feels −c v, v the inertial velocity of its point.
    PuckDrag {
        /// N s/m, ≥ 0.
        c: f64,
    },
    /// Uniform in-plane gravity in the Table frame; not sensed by the accelerometer.
    TableTilt {
        /// m/s².
        gx: f64,
        /// m/s².
        gy: f64,
    },
    /// The true torque constant of a joint (the parameters hold the nominal one).
    TorqueConstant {
        /// Joint, 1..N.
        joint: usize,
        /// N m/A, > 0.
        k_tau: f64,
    },
    /// Current readings saturate at ±i_max while the real current does not.
    CurrentClip {
        /// A, > 0.
        i_max: f64,
    },
    /// The true IMU position in link 0 (the parameters hold the nominal one).
    ImuOffset {
        /// m.
        x: f64,
        /// m.
        y: f64,
    },
    /// A constant added to the gyro field (field 5).
    GyroBias {
        /// deg/s.
        bias: f64,
    },
    /// The true I_zz of a link (link 0 = base).
    InertiaError {
        /// Link, 0..N.
        link: usize,
        /// kg m², > 0.
        inertia: f64,
    },
    /// The encoder fields (9–10) lag the other fields by this many lines.
    EncoderDelay {
        /// Lines, ≥ 0.
        samples: u32,
    },
    /// The true mass of a link (link 0 = base); its CM (in its own frame)
    /// and its I_zz about that CM stay as in the parameters unless another
    /// effect says otherwise.
    MassError {
        /// Link, 0..N.
        link: usize,
        /// kg, > 0.
        mass: f64,
    },
    /// A zero-calibration error: the encoder of the joint reads the true
    /// angle minus `angle`. The drive's own angle sensor is zeroed like the
    /// encoder (the independent simulator's reading of conventions.md), so
    /// the drive holds the joint at command + `angle` while the encoder
    /// reads the command; the true angle at rest before line 101 is
    /// q_start + `angle`. A locked joint's encoder reads its lock angle
    /// minus `angle`.
    JointOffset {
        /// Joint, 1..N.
        joint: usize,
        /// rad, |angle| < π.
        angle: f64,
    },
    /// Every thruster delivers k times its commanded force (along its
    /// nominal direction, at its nominal point); field 8 keeps the
    /// commanded force. (A logged commanded base wrench would be scaled
    /// alike; spacearm's recordings log the thruster force only.)
    ThrustScale {
        /// Dimensionless, > 0.
        k: f64,
    },
    /// The true position of a joint on the link before it (joint 1: the
    /// shoulder on the base), in that link's frame; the parameters hold the
    /// nominal one. (An entry spacearm adds to the conventions' vocabulary,
    /// in its style: another lab's arm is mounted where its drawings say,
    /// or not.)
    JointPosition {
        /// Joint, 1..N.
        joint: usize,
        /// m, in the frame of link `joint` − 1.
        x: f64,
        /// m.
        y: f64,
    },
    /// Friction between the base and the table: a force −c v_cm on the CM
    /// and a torque −c_rot θ̇ about it, as when the air bearings do not
    /// float the base freely (they are switching on, or a pad touches).
    /// (Added by spacearm to the vocabulary, in its style.)
    BaseFriction {
        /// N s/m, ≥ 0.
        c: f64,
        /// N m s/rad, ≥ 0.
        c_rot: f64,
    },
    /// One thruster (numbered as its lab numbers them, the `id` of the
    /// vehicle file's `[[thruster]]`) delivers k times its nominal force.
    ThrusterScale {
        /// Thruster number, from 1.
        thruster: u32,
        /// Dimensionless, > 0.
        k: f64,
    },
    /// The thrusters along one axis of link 0 deliver k times their
    /// nominal force (where single thrusters cannot be told apart).
    ThrustAxisScale {
        /// `x` or `y` of link 0.
        axis: ThrustAxis,
        /// Dimensionless, > 0.
        k: f64,
    },
    /// One air supply: with n thrusters open at once, each delivers its
    /// force × max(0, 1 − m (n − n0)) for n > n0.
    ThrustValveDecay {
        /// Fraction of the force lost per valve open beyond n0, in [0, 1].
        m: f64,
        /// Valves that can be open at once with no loss, ≥ 0.
        n0: f64,
    },
    /// In-plane gravity that varies over the table: g = (gx, gy) +
    /// [[gxx, gxy], [gyx, gyy]] r, r the system CM's Table-frame position
    /// (m); not sensed by the accelerometer. `table_tilt` is its constant
    /// part. The gradient terms may be left out (0).
    TableSlope {
        /// m/s².
        gx: f64,
        /// m/s².
        gy: f64,
        /// 1/s².
        #[serde(default)]
        gxx: f64,
        /// 1/s².
        #[serde(default)]
        gxy: f64,
        /// 1/s².
        #[serde(default)]
        gyx: f64,
        /// 1/s².
        #[serde(default)]
        gyy: f64,
    },
    /// The position system reports the point (x, y) of link 0, measured
    /// from the base CM along link 0's axes, not the CM itself.
    TrackedPoint {
        /// m.
        x: f64,
        /// m.
        y: f64,
    },
}

/// An axis of link 0, for [`Effect::ThrustAxisScale`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ThrustAxis {
    /// Link 0's x.
    X,
    /// Link 0's y.
    Y,
}

impl ThrustAxis {
    /// `x` or `y`.
    pub fn name(self) -> &'static str {
        match self {
            ThrustAxis::X => "x",
            ThrustAxis::Y => "y",
        }
    }
}

/// An effect as a truth file (or a diagnosis) reports it: its parameters
/// (the mean when they differ between runs) and, when they do, `spread`
/// (the 1σ of each varying parameter between runs) and `per_run` (each
/// run's values, by run name). Without a spread it serializes exactly as
/// the [`Effect`] alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectTruth {
    /// The effect with its mean parameters.
    #[serde(flatten)]
    pub effect: Effect,
    /// Per varying parameter, its 1σ between runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread: Option<Spread>,
    /// Per run (by run name), the varying parameters' values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_run: Option<BTreeMap<String, BTreeMap<String, f64>>>,
}

impl EffectTruth {
    /// The truth of `effects` over runs named `names` (run i drew
    /// `per_run[i]`, [`resolve_for_run`]).
    pub fn list(effects: &[Effect], spread: &[Spread], names: &[String], per_run: &[Vec<Effect>]) -> Vec<EffectTruth> {
        effects
            .iter()
            .enumerate()
            .map(|(k, e)| {
                let sp: Spread = spread
                    .get(k)
                    .map(|s| {
                        s.iter()
                            .filter(|(_, v)| **v > 0.0)
                            .map(|(n, v)| (n.clone(), *v))
                            .collect()
                    })
                    .unwrap_or_default();
                if sp.is_empty() {
                    return EffectTruth {
                        effect: *e,
                        spread: None,
                        per_run: None,
                    };
                }
                let runs = names
                    .iter()
                    .zip(per_run)
                    .map(|(name, effs)| {
                        let drawn = effs[k].real_parameters();
                        let vals = drawn
                            .into_iter()
                            .filter(|(n, _)| sp.contains_key(*n))
                            .map(|(n, v)| (n.to_string(), v))
                            .collect();
                        (name.clone(), vals)
                    })
                    .collect();
                EffectTruth {
                    effect: *e,
                    spread: Some(sp),
                    per_run: Some(runs),
                }
            })
            .collect()
    }
}

impl Effect {
    /// The conventions' identifier.
    pub fn id(&self) -> &'static str {
        match self {
            Effect::JointViscous { .. } => "joint_viscous",
            Effect::JointCoulomb { .. } => "joint_coulomb",
            Effect::PuckDrag { .. } => "puck_drag",
            Effect::TableTilt { .. } => "table_tilt",
            Effect::TorqueConstant { .. } => "torque_constant",
            Effect::CurrentClip { .. } => "current_clip",
            Effect::ImuOffset { .. } => "imu_offset",
            Effect::GyroBias { .. } => "gyro_bias",
            Effect::InertiaError { .. } => "inertia_error",
            Effect::EncoderDelay { .. } => "encoder_delay",
            Effect::MassError { .. } => "mass_error",
            Effect::JointOffset { .. } => "joint_offset",
            Effect::ThrustScale { .. } => "thrust_scale",
            Effect::JointPosition { .. } => "joint_position",
            Effect::BaseFriction { .. } => "base_friction",
            Effect::ThrusterScale { .. } => "thruster_scale",
            Effect::ThrustAxisScale { .. } => "thrust_axis_scale",
            Effect::ThrustValveDecay { .. } => "thrust_valve_decay",
            Effect::TableSlope { .. } => "table_slope",
            Effect::TrackedPoint { .. } => "tracked_point",
        }
    }

    /// The real-valued parameters of the effect, by name, in the order of
    /// conventions.md: what a `spread` may vary from run to run. Indices
    /// (`joint`, `link`, `thruster`, `axis`) and whole numbers (`samples`)
    /// are not among them.
    pub fn real_parameters(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Effect::JointViscous { b, .. } => vec![("b", b)],
            Effect::JointCoulomb { f, .. } => vec![("f", f)],
            Effect::PuckDrag { c } => vec![("c", c)],
            Effect::TableTilt { gx, gy } => vec![("gx", gx), ("gy", gy)],
            Effect::TorqueConstant { k_tau, .. } => vec![("k_tau", k_tau)],
            Effect::CurrentClip { i_max } => vec![("i_max", i_max)],
            Effect::ImuOffset { x, y } => vec![("x", x), ("y", y)],
            Effect::GyroBias { bias } => vec![("bias", bias)],
            Effect::InertiaError { inertia, .. } => vec![("inertia", inertia)],
            Effect::EncoderDelay { .. } => Vec::new(),
            Effect::MassError { mass, .. } => vec![("mass", mass)],
            Effect::JointOffset { angle, .. } => vec![("angle", angle)],
            Effect::ThrustScale { k } => vec![("k", k)],
            Effect::JointPosition { x, y, .. } => vec![("x", x), ("y", y)],
            Effect::BaseFriction { c, c_rot } => vec![("c", c), ("c_rot", c_rot)],
            Effect::ThrusterScale { k, .. } => vec![("k", k)],
            Effect::ThrustAxisScale { k, .. } => vec![("k", k)],
            Effect::ThrustValveDecay { m, n0 } => vec![("m", m), ("n0", n0)],
            Effect::TableSlope {
                gx,
                gy,
                gxx,
                gxy,
                gyx,
                gyy,
            } => vec![
                ("gx", gx),
                ("gy", gy),
                ("gxx", gxx),
                ("gxy", gxy),
                ("gyx", gyx),
                ("gyy", gyy),
            ],
            Effect::TrackedPoint { x, y } => vec![("x", x), ("y", y)],
        }
    }

    /// The effect with its real parameter `name` set to `value` (None when
    /// it has no such parameter).
    pub fn with_parameter(&self, name: &str, value: f64) -> Option<Effect> {
        let mut e = *self;
        let slot: &mut f64 = match (&mut e, name) {
            (Effect::JointViscous { b, .. }, "b") => b,
            (Effect::JointCoulomb { f, .. }, "f") => f,
            (Effect::PuckDrag { c }, "c") => c,
            (Effect::TableTilt { gx, .. }, "gx") => gx,
            (Effect::TableTilt { gy, .. }, "gy") => gy,
            (Effect::TorqueConstant { k_tau, .. }, "k_tau") => k_tau,
            (Effect::CurrentClip { i_max }, "i_max") => i_max,
            (Effect::ImuOffset { x, .. }, "x") => x,
            (Effect::ImuOffset { y, .. }, "y") => y,
            (Effect::GyroBias { bias }, "bias") => bias,
            (Effect::InertiaError { inertia, .. }, "inertia") => inertia,
            (Effect::MassError { mass, .. }, "mass") => mass,
            (Effect::JointOffset { angle, .. }, "angle") => angle,
            (Effect::ThrustScale { k }, "k") => k,
            (Effect::JointPosition { x, .. }, "x") => x,
            (Effect::JointPosition { y, .. }, "y") => y,
            (Effect::BaseFriction { c, .. }, "c") => c,
            (Effect::BaseFriction { c_rot, .. }, "c_rot") => c_rot,
            (Effect::ThrusterScale { k, .. }, "k") => k,
            (Effect::ThrustAxisScale { k, .. }, "k") => k,
            (Effect::ThrustValveDecay { m, .. }, "m") => m,
            (Effect::ThrustValveDecay { n0, .. }, "n0") => n0,
            (Effect::TableSlope { gx, .. }, "gx") => gx,
            (Effect::TableSlope { gy, .. }, "gy") => gy,
            (Effect::TableSlope { gxx, .. }, "gxx") => gxx,
            (Effect::TableSlope { gxy, .. }, "gxy") => gxy,
            (Effect::TableSlope { gyx, .. }, "gyx") => gyx,
            (Effect::TableSlope { gyy, .. }, "gyy") => gyy,
            (Effect::TrackedPoint { x, .. }, "x") => x,
            (Effect::TrackedPoint { y, .. }, "y") => y,
            _ => return None,
        };
        *slot = value;
        Some(e)
    }

    /// Check the parameter ranges against a vehicle with `n_joints` joints.
    pub fn check(&self, n_joints: usize) -> Result<(), String> {
        let finite_nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("`{name}` = {v}: expected a finite number ≥ 0"))
            }
        };
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("`{name}` = {v}: expected a positive, finite number"))
            }
        };
        let joint_ok = |j: usize| {
            if (1..=n_joints).contains(&j) {
                Ok(())
            } else {
                Err(format!("`joint` = {j}: the vehicle has joints 1..={n_joints}"))
            }
        };
        let link_ok = |l: usize| {
            if l <= n_joints {
                Ok(())
            } else {
                Err(format!("`link` = {l}: the vehicle has links 0..={n_joints}"))
            }
        };
        match *self {
            Effect::JointViscous { joint, b } => joint_ok(joint).and(finite_nonneg("b", b)),
            Effect::JointCoulomb { joint, f } => joint_ok(joint).and(finite_nonneg("f", f)),
            Effect::PuckDrag { c } => finite_nonneg("c", c),
            Effect::TableTilt { gx, gy } => {
                if gx.is_finite() && gy.is_finite() && gx.hypot(gy) < 1.0 {
                    Ok(())
                } else {
                    Err(format!(
                        "(gx, gy) = ({gx}, {gy}): expected an in-plane gravity below 1 m/s²"
                    ))
                }
            }
            Effect::TorqueConstant { joint, k_tau } => joint_ok(joint).and(positive("k_tau", k_tau)),
            Effect::CurrentClip { i_max } => positive("i_max", i_max),
            Effect::ImuOffset { x, y } => {
                if x.is_finite() && y.is_finite() {
                    Ok(())
                } else {
                    Err("`x`, `y` must be finite".into())
                }
            }
            Effect::GyroBias { bias } => {
                if bias.is_finite() {
                    Ok(())
                } else {
                    Err("`bias` must be finite".into())
                }
            }
            Effect::InertiaError { link, inertia } => link_ok(link).and(positive("inertia", inertia)),
            Effect::EncoderDelay { .. } => Ok(()),
            Effect::MassError { link, mass } => link_ok(link).and(positive("mass", mass)),
            Effect::JointOffset { joint, angle } => joint_ok(joint).and(if angle.is_finite() && angle.abs() < PI {
                Ok(())
            } else {
                Err(format!("`angle` = {angle}: expected a finite angle in (−π, π) rad"))
            }),
            Effect::ThrustScale { k } => positive("k", k),
            Effect::JointPosition { joint, x, y } => {
                joint_ok(joint).and(if x.is_finite() && y.is_finite() && x.hypot(y) < 10.0 {
                    Ok(())
                } else {
                    Err(format!("(x, y) = ({x}, {y}): expected a finite position within 10 m"))
                })
            }
            Effect::BaseFriction { c, c_rot } => finite_nonneg("c", c).and(finite_nonneg("c_rot", c_rot)),
            Effect::ThrusterScale { thruster, k } => {
                if thruster == 0 {
                    Err("`thruster` = 0: thrusters are numbered from 1, as their lab numbers them".into())
                } else {
                    positive("k", k)
                }
            }
            Effect::ThrustAxisScale { k, .. } => positive("k", k),
            Effect::ThrustValveDecay { m, n0 } => {
                if !(m.is_finite() && (0.0..=1.0).contains(&m)) {
                    Err(format!(
                        "`m` = {m}: expected the fraction of the force lost per extra valve, in [0, 1]"
                    ))
                } else {
                    finite_nonneg("n0", n0)
                }
            }
            Effect::TableSlope {
                gx,
                gy,
                gxx,
                gxy,
                gyx,
                gyy,
            } => {
                if !(gx.is_finite() && gy.is_finite() && gx.hypot(gy) < 1.0) {
                    Err(format!(
                        "(gx, gy) = ({gx}, {gy}): expected an in-plane gravity below 1 m/s²"
                    ))
                } else if let Some((k, v)) = [("gxx", gxx), ("gxy", gxy), ("gyx", gyx), ("gyy", gyy)]
                    .into_iter()
                    .find(|(_, v)| !(v.is_finite() && v.abs() < 1.0))
                {
                    Err(format!("`{k}` = {v}: expected a gradient below 1 m/s² per m (1/s²)"))
                } else {
                    Ok(())
                }
            }
            Effect::TrackedPoint { x, y } => {
                if x.is_finite() && y.is_finite() && x.hypot(y) < 1.0 {
                    Ok(())
                } else {
                    Err(format!(
                        "(x, y) = ({x}, {y}): expected a finite point of link 0 within 1 m of the base CM"
                    ))
                }
            }
        }
    }
}

/// The joint (viscous, Coulomb friction, torque constant) or link (inertia)
/// an effect belongs to; `None` for the effects of the whole vehicle.
pub fn term_index(e: &Effect) -> Option<usize> {
    match *e {
        Effect::JointViscous { joint, .. }
        | Effect::JointCoulomb { joint, .. }
        | Effect::TorqueConstant { joint, .. }
        | Effect::JointOffset { joint, .. }
        | Effect::JointPosition { joint, .. } => Some(joint),
        Effect::InertiaError { link, .. } | Effect::MassError { link, .. } => Some(link),
        Effect::ThrusterScale { thruster, .. } => Some(thruster as usize),
        _ => None,
    }
}

/// An effect's term: its identifier, with its joint, link, thruster or axis
/// in brackets when it has one (`joint_viscous[1]`, `inertia_error[0]`,
/// `thrust_axis_scale[x]`, `puck_drag`).
pub fn term_name(e: &Effect) -> String {
    if let Effect::ThrustAxisScale { axis, .. } = e {
        return format!("{}[{}]", e.id(), axis.name());
    }
    match term_index(e) {
        Some(i) => format!("{}[{i}]", e.id()),
        None => e.id().to_string(),
    }
}

/// Parameter names of an effect, in the conventions' order.
pub fn parameter_names(e: &Effect) -> Vec<String> {
    match e {
        Effect::JointViscous { .. } => vec!["b".into()],
        Effect::JointCoulomb { .. } => vec!["f".into()],
        Effect::PuckDrag { .. } => vec!["c".into()],
        Effect::TableTilt { .. } => vec!["gx".into(), "gy".into()],
        Effect::TorqueConstant { .. } => vec!["k_tau".into()],
        Effect::CurrentClip { .. } => vec!["i_max".into()],
        Effect::ImuOffset { .. } => vec!["x".into(), "y".into()],
        Effect::GyroBias { .. } => vec!["bias".into()],
        Effect::InertiaError { .. } => vec!["inertia".into()],
        Effect::EncoderDelay { .. } => vec!["samples".into()],
        Effect::MassError { .. } => vec!["mass".into()],
        Effect::JointOffset { .. } => vec!["angle".into()],
        Effect::ThrustScale { .. } => vec!["k".into()],
        Effect::JointPosition { .. } => vec!["x".into(), "y".into()],
        Effect::BaseFriction { .. } => vec!["c".into(), "c_rot".into()],
        Effect::ThrusterScale { .. } | Effect::ThrustAxisScale { .. } => vec!["k".into()],
        Effect::ThrustValveDecay { .. } => vec!["m".into(), "n0".into()],
        Effect::TableSlope { .. } => ["gx", "gy", "gxx", "gxy", "gyx", "gyy"].map(String::from).to_vec(),
        Effect::TrackedPoint { .. } => vec!["x".into(), "y".into()],
    }
}

#[cfg(test)]
mod tests;
