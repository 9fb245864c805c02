//! The vocabulary of unmodelled effects (conventions.md, "Unmodelled effects:
//! one vocabulary"). The simulator's effects file, the `truth.json` beside
//! simulated runs and the missing-physics report all use these identifiers
//! and parameters, in SI units unless stated. Joints are numbered 1..N and
//! links 0..N (0 = base).

use crate::sim::extras::Extra;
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

/// Errors in an effects file.
#[derive(Debug, thiserror::Error)]
pub enum EffectsError {
    /// Cannot read.
    #[error("{path}: cannot read effects file: {source}")]
    Io {
        /// File.
        path: std::path::PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Not valid TOML or an unknown effect / parameter.
    #[error("{path}: {message}")]
    Syntax {
        /// File.
        path: std::path::PathBuf,
        /// Parser message, with line and key.
        message: String,
    },
    /// An `[[extra]]` table where only effects of the vocabulary are read.
    #[error(
        "{path}: extra[{index}] ({id}) is physics outside the vocabulary, which only `spacearm simulate` reads; keep [[extra]] tables out of this file"
    )]
    ExtraNotAllowed {
        /// File.
        path: std::path::PathBuf,
        /// 0-based index among the extras.
        index: usize,
        /// Extra id.
        id: String,
    },
    /// An extra's parameter outside its physical range.
    #[error("{path}: extra[{index}] ({id}): {message}")]
    InvalidExtra {
        /// File.
        path: std::path::PathBuf,
        /// 0-based index among the extras.
        index: usize,
        /// Extra id.
        id: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter outside its physical range.
    #[error("{path}, line {line}: effect[{index}] ({id}): {message}")]
    Invalid {
        /// File.
        path: std::path::PathBuf,
        /// 1-based line of the effect's `[[effect]]` (0 when unknown).
        line: usize,
        /// 0-based index in the file.
        index: usize,
        /// Effect id.
        id: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter of the wrong type (a string where a number belongs).
    #[error("{path}, line {line}: effect[{index}] ({id}): {param}: expected {expected}")]
    Field {
        /// File.
        path: std::path::PathBuf,
        /// 1-based line of the parameter.
        line: usize,
        /// 0-based index of the effect in the file.
        index: usize,
        /// Effect id.
        id: String,
        /// The parameter and its value as written: `` `b` = "lots" ``.
        param: String,
        /// What was expected.
        expected: String,
    },
    /// The same effect twice (on the same joint or link).
    #[error(
        "{path}, line {line}: effect[{index}] ({what}) repeats effect[{first}] on line {first_line}; each effect appears once (once per joint or link), with its parameters in one place"
    )]
    Duplicate {
        /// File.
        path: std::path::PathBuf,
        /// 1-based line of the repeat.
        line: usize,
        /// 0-based index of the repeat.
        index: usize,
        /// The effect, e.g. `joint_viscous of joint 1`.
        what: String,
        /// 0-based index of the first.
        first: usize,
        /// 1-based line of the first.
        first_line: usize,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EffectsFile {
    #[serde(default)]
    effect: Vec<EffectEntry>,
    #[serde(default)]
    extra: Vec<Extra>,
}

/// One `[[effect]]` table: the effect, and optionally its run-to-run
/// `spread`.
#[derive(Deserialize)]
struct EffectEntry {
    #[serde(default)]
    spread: Option<SpreadSpec>,
    #[serde(flatten)]
    effect: Effect,
}

/// `spread = 0.1` (an effect with one real parameter) or
/// `spread = { gx = 0.002, gy = 0.001 }` (per parameter).
#[derive(Deserialize)]
#[serde(untagged)]
enum SpreadSpec {
    One(f64),
    Each(BTreeMap<String, f64>),
}

/// The run-to-run spread of one effect: for each real parameter that
/// varies (by name, [`Effect::real_parameters`]), its 1σ between runs, in
/// the parameter's unit. Empty: the effect is the same in every run.
pub type Spread = BTreeMap<String, f64>;

/// An effects file: the effects of the vocabulary (`[[effect]]`) and the
/// simulator-only physics outside it (`[[extra]]`, [`crate::sim::extras`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EffectsSpec {
    /// `[[effect]]` tables: the effects with their mean parameters.
    pub effects: Vec<Effect>,
    /// The `spread` of each effect (parallel to `effects`; empty maps for
    /// the effects without one).
    pub spread: Vec<Spread>,
    /// `[[extra]]` tables.
    pub extras: Vec<Extra>,
}

impl EffectsSpec {
    /// The effects of run `run_index` (0-based) of a simulation seeded
    /// `seed`: [`resolve_for_run`].
    pub fn resolve_for_run(&self, run_index: usize, seed: u64) -> Result<Vec<Effect>, String> {
        resolve_for_run(&self.effects, &self.spread, run_index, seed)
    }
}

/// The stream of a run's seed from which the spread of effect `k` is drawn
/// (far from the simulators' sensor and maneuver streams).
const SPREAD_STREAM: u64 = 0x5EED_0000;

/// The effects of run `run_index` (0-based) of a simulation seeded `seed`,
/// the one rule every simulator follows for `spread` (conventions.md): each
/// parameter with a spread σ is drawn as mean + σ z, z standard normal from
/// the run's own seed ([`crate::sim::run_seed`]), one stream per effect, so
/// that the other effects' draws and every other stream of the run stay as
/// they are. A draw outside the parameter's physical range (a negative
/// friction, a mass at or below zero) is drawn again (a normal truncated to
/// the range). Effects without a spread come back unchanged, and `spread`
/// may be empty or shorter than `effects` (no spread).
pub fn resolve_for_run(
    effects: &[Effect],
    spread: &[Spread],
    run_index: usize,
    seed: u64,
) -> Result<Vec<Effect>, String> {
    let run_seed = crate::sim::run_seed(seed, run_index);
    effects
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let Some(sp) = spread.get(k).filter(|s| s.values().any(|&v| v > 0.0)) else {
                return Ok(*e);
            };
            let mut rng = crate::rng::Rng::derive(run_seed, SPREAD_STREAM + k as u64);
            for _ in 0..1000 {
                let mut drawn = *e;
                for (name, mean) in e.real_parameters() {
                    if let Some(&sd) = sp.get(name).filter(|&&sd| sd > 0.0) {
                        drawn = drawn.with_parameter(name, mean + sd * rng.normal()).expect("a real parameter");
                    }
                }
                // Joint and link numbers were checked when the file was
                // read; only the drawn values are checked here.
                if drawn.check(usize::MAX).is_ok() {
                    return Ok(drawn);
                }
            }
            Err(format!(
                "effect[{k}] ({}): its spread {sp:?} puts 1000 draws in a row outside the parameters' physical range; give a smaller spread",
                e.id()
            ))
        })
        .collect()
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

/// Load and check an effects file of the vocabulary only:
///
/// ```toml
/// [[effect]]
/// id = "joint_viscous"
/// joint = 1
/// b = 0.1
/// ```
///
/// A file with `[[extra]]` tables is refused ([`load_with_extras`] reads them).
pub fn load(path: &Path, n_joints: usize) -> Result<Vec<Effect>, EffectsError> {
    load_for_run(path, n_joints, None)
}

/// [`load`], and check the effects against runs of `run_lines` lines
/// (an `encoder_delay` must leave the encoders the maneuver).
pub fn load_for_run(path: &Path, n_joints: usize, run_lines: Option<usize>) -> Result<Vec<Effect>, EffectsError> {
    parse_for_run(&read(path)?, path, n_joints, run_lines)
}

fn read(path: &Path) -> Result<String, EffectsError> {
    crate::io::register_input(path);
    crate::bundled::read_to_string(path).map_err(|source| EffectsError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Load and check an effects file with its `[[effect]]` and `[[extra]]` tables.
pub fn load_with_extras(path: &Path, n_joints: usize) -> Result<EffectsSpec, EffectsError> {
    load_with_extras_for_run(path, n_joints, None)
}

/// [`load_with_extras`], checked against runs of `run_lines` lines.
pub fn load_with_extras_for_run(
    path: &Path,
    n_joints: usize,
    run_lines: Option<usize>,
) -> Result<EffectsSpec, EffectsError> {
    parse_spec(&read(path)?, path, n_joints, run_lines)
}

/// Parse and check effects text of the vocabulary only (`path` for messages).
pub fn parse(text: &str, path: &Path, n_joints: usize) -> Result<Vec<Effect>, EffectsError> {
    parse_for_run(text, path, n_joints, None)
}

/// Parse and check effects text with `[[extra]]` tables (`path` for messages).
pub fn parse_with_extras(text: &str, path: &Path, n_joints: usize) -> Result<EffectsSpec, EffectsError> {
    parse_spec(text, path, n_joints, None)
}

/// 1-based line of byte `offset` of `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The spans of the `[[effect]]` tables of `text`: per effect, its line
/// and, per parameter, `(key, value as written, line)`.
type EffectSpans = Vec<(usize, Vec<(String, String, usize)>)>;

fn effect_spans(text: &str) -> EffectSpans {
    use toml::de::{DeTable, DeValue};
    let Ok(doc) = DeTable::parse(text) else {
        return Vec::new();
    };
    let Some((_, effects)) = doc.get_ref().iter().find(|(k, _)| k.get_ref() == "effect") else {
        return Vec::new();
    };
    let DeValue::Array(items) = effects.get_ref() else {
        return Vec::new();
    };
    items
        .iter()
        .map(|item| {
            let mut params = Vec::new();
            if let DeValue::Table(t) = item.get_ref() {
                for (k, v) in t.iter() {
                    let raw = text.get(v.span()).unwrap_or_default().to_string();
                    params.push((k.get_ref().to_string(), raw, line_of(text, v.span().start)));
                }
            }
            // The table's span starts at its first key; its header is the
            // last `[[effect]]` line before it.
            let first = line_of(text, item.span().start);
            let header = text
                .lines()
                .take(first)
                .enumerate()
                .filter(|(_, l)| l.trim_start().starts_with("[[effect]]"))
                .map(|(i, _)| i + 1)
                .last()
                .unwrap_or(first);
            (header, params)
        })
        .collect()
}

/// Parameters that are whole numbers (a joint, a link, a number of lines);
/// every other parameter of the vocabulary is a real number.
fn whole_number_key(key: &str) -> Option<&'static str> {
    match key {
        "joint" => Some("a joint number, a whole number from 1"),
        "link" => Some("a link number, a whole number from 0 (the base)"),
        "samples" => Some("a whole number of lines, 0 or more"),
        "thruster" => Some("a thruster number, a whole number from 1"),
        _ => None,
    }
}

/// The error for effects text that does not deserialize: a parameter of
/// the wrong type named with its line, value and the type expected, or
/// the parser's own message (which names the line) when it is something
/// else (an unknown effect or key, a missing parameter, bad syntax).
fn explain(text: &str, path: &Path, e: toml::de::Error) -> EffectsError {
    for (index, (_, params)) in effect_spans(text).iter().enumerate() {
        let id = params
            .iter()
            .find(|(k, _, _)| k == "id")
            .map(|(_, v, _)| v.trim_matches('"').to_string())
            .unwrap_or_else(|| "no id".into());
        for (key, raw, line) in params.iter().filter(|(k, _, _)| k != "id" && k != "spread") {
            if key == "axis" {
                if !matches!(raw.trim(), "\"x\"" | "\"y\"" | "'x'" | "'y'") {
                    return EffectsError::Field {
                        path: path.to_path_buf(),
                        line: *line,
                        index,
                        id,
                        param: format!("`{key}` = {raw}"),
                        expected: "\"x\" or \"y\" (an axis of link 0)".into(),
                    };
                }
                continue;
            }
            let digits = raw.replace('_', "");
            let is_int = !digits.is_empty()
                && digits
                    .trim_start_matches(['+', '-'])
                    .chars()
                    .all(|c| c.is_ascii_digit());
            let is_number = is_int || digits.parse::<f64>().is_ok();
            let expected = match whole_number_key(key) {
                Some(what) if !is_int || raw.starts_with('-') => Some(what.to_string()),
                None if !is_number => Some(format!("a number (the {key} of {id}, in the units of conventions.md)")),
                _ => None,
            };
            if let Some(expected) = expected {
                return EffectsError::Field {
                    path: path.to_path_buf(),
                    line: *line,
                    index,
                    id,
                    param: format!("`{key}` = {raw}"),
                    expected,
                };
            }
        }
    }
    // An unknown parameter: name the line of its key (the parser, reading
    // an `[[effect]]` with its `spread` apart, points at the table).
    if let Some(rest) = e.message().strip_prefix("unknown field `")
        && let Some((key, expected)) = rest.split_once('`')
    {
        for (index, (_, params)) in effect_spans(text).iter().enumerate() {
            if let Some((_, raw, line)) = params.iter().find(|(k, _, _)| k == key) {
                let id = params
                    .iter()
                    .find(|(k, _, _)| k == "id")
                    .map(|(_, v, _)| v.trim_matches('"').to_string())
                    .unwrap_or_else(|| "no id".into());
                return EffectsError::Field {
                    path: path.to_path_buf(),
                    line: *line,
                    index,
                    id: id.clone(),
                    param: format!("`{key}` = {raw}"),
                    expected: {
                        let known = expected.trim_start_matches(',').trim();
                        let known = known.strip_prefix("expected").unwrap_or(known).trim();
                        let known = known.strip_prefix("one of").unwrap_or(known).trim();
                        format!("a parameter of {id} ({known})")
                    },
                };
            }
        }
    }
    EffectsError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    }
}

/// What identifies an effect for the duplicate check: its id and the
/// joint or link it acts on.
fn identity(e: &Effect) -> String {
    let v = serde_json::to_value(e).unwrap_or_default();
    let mut s = e.id().to_string();
    for k in ["joint", "link", "thruster", "axis"] {
        if let Some(n) = v.get(k) {
            s.push_str(&format!(" of {k} {n}"));
        }
    }
    s
}

/// An effect's `spread` as written, checked against its parameters: a
/// scalar only for an effect with one real parameter, a table naming real
/// parameters only, each σ finite and ≥ 0.
fn check_spread(e: &Effect, spread: Option<SpreadSpec>) -> Result<Spread, String> {
    let names: Vec<&str> = e.real_parameters().iter().map(|(n, _)| *n).collect();
    let list = || names.join(", ");
    let sp: Spread = match spread {
        None => return Ok(Spread::new()),
        Some(SpreadSpec::One(v)) => match names[..] {
            [one] => [(one.to_string(), v)].into_iter().collect(),
            [] => {
                return Err(format!(
                    "`spread` = {v}: {} has no real-valued parameter that could differ between runs",
                    e.id()
                ));
            }
            _ => {
                return Err(format!(
                    "`spread` = {v}: {} has {} parameters ({}); give each varying one its own, e.g. spread = {{ {} = {v} }}",
                    e.id(),
                    names.len(),
                    list(),
                    names[0]
                ));
            }
        },
        Some(SpreadSpec::Each(m)) => m,
    };
    for (k, v) in &sp {
        if !names.contains(&k.as_str()) {
            return Err(format!(
                "`spread` names `{k}`, which is not a real-valued parameter of {} (it has {})",
                e.id(),
                if names.is_empty() { "none".to_string() } else { list() }
            ));
        }
        if !(v.is_finite() && *v >= 0.0) {
            return Err(format!(
                "`spread.{k}` = {v}: expected the 1σ between runs, a finite number ≥ 0"
            ));
        }
    }
    Ok(sp)
}

/// Check an effect against runs of `lines` lines: an `encoder_delay`
/// must be shorter than the part of the run after the command on line 101.
fn check_run_length(e: &Effect, lines: usize) -> Result<(), String> {
    if let Effect::EncoderDelay { samples } = *e {
        let after = lines.saturating_sub(crate::recording::COMMAND_LINE + 1);
        if samples as usize >= after {
            return Err(format!(
                "`samples` = {samples}: a run has {lines} lines, {after} after the command on line 101, so a delay of {samples} lines would leave the encoders without the maneuver; expected fewer than {after}"
            ));
        }
    }
    Ok(())
}

/// [`parse`], and check the effects against runs of `run_lines` lines.
pub fn parse_for_run(
    text: &str,
    path: &Path,
    n_joints: usize,
    run_lines: Option<usize>,
) -> Result<Vec<Effect>, EffectsError> {
    let spec = parse_spec(text, path, n_joints, run_lines)?;
    if let Some(x) = spec.extras.first() {
        return Err(EffectsError::ExtraNotAllowed {
            path: path.to_path_buf(),
            index: 0,
            id: x.id().into(),
        });
    }
    if let Some(i) = spec.spread.iter().position(|s| !s.is_empty()) {
        let spans = effect_spans(text);
        return Err(EffectsError::Invalid {
            path: path.to_path_buf(),
            line: spans.get(i).map(|s| s.0).unwrap_or(0),
            index: i,
            id: spec.effects[i].id().into(),
            message: "`spread` (parameters that differ between runs) is read by `spacearm simulate` only; this reader takes one value per parameter".into(),
        });
    }
    Ok(spec.effects)
}

/// Parse and check effects and extras, against runs of `run_lines` lines.
fn parse_spec(text: &str, path: &Path, n_joints: usize, run_lines: Option<usize>) -> Result<EffectsSpec, EffectsError> {
    let f: EffectsFile = toml::from_str(text).map_err(|e| explain(text, path, e))?;
    let spans = effect_spans(text);
    let line = |i: usize| spans.get(i).map(|s| s.0).unwrap_or(0);
    let mut seen: Vec<String> = Vec::new();
    let mut spreads: Vec<Spread> = Vec::with_capacity(f.effect.len());
    let mut effects: Vec<Effect> = Vec::with_capacity(f.effect.len());
    for (i, entry) in f.effect.into_iter().enumerate() {
        let e = &entry.effect;
        let invalid = |message| EffectsError::Invalid {
            path: path.to_path_buf(),
            line: line(i),
            index: i,
            id: e.id().into(),
            message,
        };
        e.check(n_joints).map_err(invalid)?;
        if let Some(lines) = run_lines {
            check_run_length(e, lines).map_err(invalid)?;
        }
        let who = identity(e);
        if let Some(first) = seen.iter().position(|s| *s == who) {
            return Err(EffectsError::Duplicate {
                path: path.to_path_buf(),
                line: line(i),
                index: i,
                what: who,
                first,
                first_line: line(first),
            });
        }
        seen.push(who);
        spreads.push(check_spread(e, entry.spread).map_err(invalid)?);
        effects.push(entry.effect);
    }
    for (i, x) in f.extra.iter().enumerate() {
        x.check(n_joints).map_err(|message| EffectsError::InvalidExtra {
            path: path.to_path_buf(),
            index: i,
            id: x.id().into(),
            message,
        })?;
    }
    Ok(EffectsSpec {
        effects,
        spread: spreads,
        extras: f.extra,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_vocabulary_and_round_trips_json() {
        let text = r#"
[[effect]]
id = "joint_viscous"
joint = 1
b = 0.1
[[effect]]
id = "table_tilt"
gx = 0.002
gy = -0.001
[[effect]]
id = "encoder_delay"
samples = 2
"#;
        let e = parse(text, Path::new("e.toml"), 2).unwrap();
        assert_eq!(e.len(), 3);
        let j = serde_json::to_string(&e[0]).unwrap();
        assert_eq!(j, r#"{"id":"joint_viscous","joint":1,"b":0.1}"#);
        let back: Effect = serde_json::from_str(&j).unwrap();
        assert_eq!(back, e[0]);
    }

    #[test]
    fn bad_effects_are_refused_with_key() {
        let e = parse(
            "[[effect]]\nid = \"joint_viscous\"\njoint = 3\nb = 0.1\n",
            Path::new("e.toml"),
            2,
        )
        .unwrap_err();
        assert!(e.to_string().contains("joint"), "{e}");
        let e = parse("[[effect]]\nid = \"slosh\"\n", Path::new("e.toml"), 2).unwrap_err();
        assert!(e.to_string().contains("slosh"), "{e}");
        let e = parse("[[effect]]\nid = \"puck_drag\"\nc = -1\n", Path::new("e.toml"), 2).unwrap_err();
        assert!(e.to_string().contains("`c`"), "{e}");
        let e = parse(
            "[[effect]]\nid = \"mass_error\"\nlink = 3\nmass = 1.0\n",
            Path::new("e.toml"),
            2,
        )
        .unwrap_err();
        assert!(e.to_string().contains("`link` = 3"), "{e}");
        let e = parse(
            "[[effect]]\nid = \"joint_offset\"\njoint = 1\nangle = 4.0\n",
            Path::new("e.toml"),
            2,
        )
        .unwrap_err();
        assert!(e.to_string().contains("`angle` = 4"), "{e}");
        let e = parse("[[effect]]\nid = \"thrust_scale\"\nk = 0\n", Path::new("e.toml"), 2).unwrap_err();
        assert!(e.to_string().contains("`k` = 0"), "{e}");
        let e = parse(
            "[[effect]]\nid = \"thrust_scale\"\nscale = 0.9\n",
            Path::new("e.toml"),
            2,
        )
        .unwrap_err();
        assert!(e.to_string().contains("scale"), "{e}");
    }

    #[test]
    fn new_vocabulary_entries_parse() {
        let e = parse(
            "[[effect]]\nid = \"mass_error\"\nlink = 0\nmass = 15.11\n[[effect]]\nid = \"joint_offset\"\njoint = 1\nangle = 0.02\n[[effect]]\nid = \"thrust_scale\"\nk = 0.85\n",
            Path::new("e.toml"),
            2,
        )
        .unwrap();
        assert_eq!(e[0], Effect::MassError { link: 0, mass: 15.11 });
        assert_eq!(e[1], Effect::JointOffset { joint: 1, angle: 0.02 });
        assert_eq!(
            serde_json::to_string(&e[2]).unwrap(),
            r#"{"id":"thrust_scale","k":0.85}"#
        );
    }

    #[test]
    fn extras_are_read_apart_from_effects() {
        let text = "[[effect]]\nid = \"puck_drag\"\nc = 0.3\n[[extra]]\nid = \"tether\"\nanchor = [0.0, 0.0]\nat = [-0.121, 0.0]\nk = 0.5\n";
        let s = parse_with_extras(text, Path::new("e.toml"), 2).unwrap();
        assert_eq!(s.effects, vec![Effect::PuckDrag { c: 0.3 }]);
        assert_eq!(s.extras.len(), 1);
        assert_eq!(s.extras[0].id(), "tether");
        let e = parse(text, Path::new("e.toml"), 2).unwrap_err();
        assert!(e.to_string().contains("extra[0] (tether)"), "{e}");
        let e = parse_with_extras(
            "[[extra]]\nid = \"joint_spring\"\njoint = 3\nk = 0.1\nq0 = 0.0\n",
            Path::new("e.toml"),
            2,
        )
        .unwrap_err();
        assert!(e.to_string().contains("extra[0] (joint_spring): `joint` = 3"), "{e}");
        let e = parse_with_extras("[[extra]]\nid = \"slosh\"\n", Path::new("e.toml"), 2).unwrap_err();
        assert!(e.to_string().contains("slosh"), "{e}");
        let e = parse_with_extras("[[effect]]\nid = \"tether\"\nk = 1.0\n", Path::new("e.toml"), 2).unwrap_err();
        assert!(e.to_string().contains("tether"), "an extra is not an effect: {e}");
    }

    #[test]
    fn a_wrong_type_is_named_with_its_line_and_value() {
        let text = "# c\n\n[[effect]]\nid = \"puck_drag\"\nc = 0.1\n\n[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = \"lots\"\n";
        let e = parse(text, Path::new("e.toml"), 2).unwrap_err().to_string();
        assert!(
            e.starts_with("e.toml, line 10: effect[1] (joint_viscous): `b` = \"lots\": expected a number"),
            "{e}"
        );
        let e = parse(
            "[[effect]]\nid = \"joint_viscous\"\njoint = 1.5\nb = 0.1\n",
            Path::new("e.toml"),
            2,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("line 3") && e.contains("`joint` = 1.5") && e.contains("whole number"),
            "{e}"
        );
    }

    #[test]
    fn the_thruster_slope_and_tracked_point_entries_parse_and_round_trip() {
        let text = r#"
[[effect]]
id = "thruster_scale"
thruster = 3
k = 0.8
[[effect]]
id = "thrust_axis_scale"
axis = "y"
k = 0.9
[[effect]]
id = "thrust_valve_decay"
m = 0.1
n0 = 2
[[effect]]
id = "table_slope"
gx = 0.001
gy = -0.002
gxy = 0.0005
[[effect]]
id = "tracked_point"
x = 0.02
y = -0.01
"#;
        let e = parse(text, Path::new("e.toml"), 3).unwrap();
        assert_eq!(e[0], Effect::ThrusterScale { thruster: 3, k: 0.8 });
        assert_eq!(
            e[1],
            Effect::ThrustAxisScale {
                axis: ThrustAxis::Y,
                k: 0.9
            }
        );
        assert_eq!(e[2], Effect::ThrustValveDecay { m: 0.1, n0: 2.0 });
        assert_eq!(
            e[3],
            Effect::TableSlope {
                gx: 0.001,
                gy: -0.002,
                gxx: 0.0,
                gxy: 0.0005,
                gyx: 0.0,
                gyy: 0.0
            }
        );
        assert_eq!(e[4], Effect::TrackedPoint { x: 0.02, y: -0.01 });
        let json: Vec<String> = e.iter().map(|x| serde_json::to_string(x).unwrap()).collect();
        assert_eq!(json[0], r#"{"id":"thruster_scale","thruster":3,"k":0.8}"#);
        assert_eq!(json[1], r#"{"id":"thrust_axis_scale","axis":"y","k":0.9}"#);
        assert_eq!(json[2], r#"{"id":"thrust_valve_decay","m":0.1,"n0":2.0}"#);
        assert_eq!(
            json[3],
            r#"{"id":"table_slope","gx":0.001,"gy":-0.002,"gxx":0.0,"gxy":0.0005,"gyx":0.0,"gyy":0.0}"#
        );
        assert_eq!(json[4], r#"{"id":"tracked_point","x":0.02,"y":-0.01}"#);
        for (j, x) in json.iter().zip(&e) {
            assert_eq!(serde_json::from_str::<Effect>(j).unwrap(), *x);
        }
        // The same thruster twice is a duplicate; two thrusters are two effects.
        let two = "[[effect]]\nid = \"thruster_scale\"\nthruster = 1\nk = 0.9\n[[effect]]\nid = \"thruster_scale\"\nthruster = 2\nk = 0.9\n";
        assert_eq!(parse(two, Path::new("e.toml"), 3).unwrap().len(), 2);
        let dup = two.replace("thruster = 2", "thruster = 1");
        let err = parse(&dup, Path::new("e.toml"), 3).unwrap_err().to_string();
        assert!(err.contains("thruster_scale of thruster 1"), "{err}");
    }

    #[test]
    fn bad_thruster_slope_and_tracked_point_values_are_refused() {
        let p = Path::new("e.toml");
        let cases = [
            (
                "[[effect]]\nid = \"thruster_scale\"\nthruster = 0\nk = 0.8\n",
                "`thruster` = 0",
            ),
            (
                "[[effect]]\nid = \"thruster_scale\"\nthruster = 2\nk = -1\n",
                "`k` = -1",
            ),
            (
                "[[effect]]\nid = \"thrust_axis_scale\"\naxis = \"z\"\nk = 0.8\n",
                "\"x\" or \"y\"",
            ),
            (
                "[[effect]]\nid = \"thrust_valve_decay\"\nm = 1.5\nn0 = 2\n",
                "`m` = 1.5",
            ),
            (
                "[[effect]]\nid = \"thrust_valve_decay\"\nm = 0.1\nn0 = -1\n",
                "`n0` = -1",
            ),
            (
                "[[effect]]\nid = \"table_slope\"\ngx = 0.0\ngy = 0.0\ngyy = 3.0\n",
                "`gyy` = 3",
            ),
            ("[[effect]]\nid = \"tracked_point\"\nx = 2.0\ny = 0.0\n", "within 1 m"),
        ];
        for (text, want) in cases {
            let e = parse(text, p, 3).unwrap_err().to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
    }

    #[test]
    fn a_spread_is_read_per_parameter_or_as_one_number() {
        let p = Path::new("e.toml");
        let text = "[[effect]]\nid = \"puck_drag\"\nc = 0.3\nspread = 0.06\n[[effect]]\nid = \"table_tilt\"\ngx = 0.01\ngy = 0.0\nspread = { gx = 0.002 }\n[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\n";
        let s = parse_with_extras(text, p, 2).unwrap();
        assert_eq!(s.effects.len(), 3);
        assert_eq!(s.spread[0], [("c".to_string(), 0.06)].into_iter().collect::<Spread>());
        assert_eq!(s.spread[1], [("gx".to_string(), 0.002)].into_iter().collect::<Spread>());
        assert!(s.spread[2].is_empty());
        // The vocabulary-only reader takes one value per parameter.
        let e = parse(text, p, 2).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("spacearm simulate"), "{e}");
        let bad = [
            (
                "[[effect]]\nid = \"table_tilt\"\ngx = 0.01\ngy = 0.0\nspread = 0.1\n",
                "has 2 parameters (gx, gy)",
            ),
            (
                "[[effect]]\nid = \"puck_drag\"\nc = 0.3\nspread = { b = 0.1 }\n",
                "`spread` names `b`",
            ),
            (
                "[[effect]]\nid = \"puck_drag\"\nc = 0.3\nspread = -0.1\n",
                "`spread.c` = -0.1",
            ),
            (
                "[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\nspread = { joint = 1 }\n",
                "`spread` names `joint`",
            ),
            (
                "[[effect]]\nid = \"encoder_delay\"\nsamples = 2\nspread = 1\n",
                "no real-valued parameter",
            ),
        ];
        for (t, want) in bad {
            let e = parse_with_extras(t, p, 2).unwrap_err().to_string();
            assert!(e.contains(want), "{t}: {e}");
        }
    }

    #[test]
    fn runs_draw_their_own_values_from_their_seed_and_nothing_else_moves() {
        let effects = vec![
            Effect::PuckDrag { c: 0.3 },
            Effect::JointViscous { joint: 1, b: 0.1 },
            Effect::MassError { link: 2, mass: 0.1 },
        ];
        let spread: Vec<Spread> = vec![
            [("c".to_string(), 0.06)].into_iter().collect(),
            Spread::new(),
            [("mass".to_string(), 0.2)].into_iter().collect(),
        ];
        let n = 4000;
        let runs: Vec<Vec<Effect>> = (0..n)
            .map(|i| resolve_for_run(&effects, &spread, i, 9).unwrap())
            .collect();
        // Deterministic, and the effect without a spread is untouched.
        assert_eq!(runs[7], resolve_for_run(&effects, &spread, 7, 9).unwrap());
        assert_ne!(runs[7], resolve_for_run(&effects, &spread, 7, 10).unwrap());
        assert!(runs.iter().all(|r| r[1] == effects[1]));
        // The drag's values: mean 0.3 and 1σ 0.06 (a normal barely touched
        // by its truncation at 0, 5σ away).
        let c: Vec<f64> = runs.iter().map(|r| r[0].real_parameters()[0].1).collect();
        let mean = c.iter().sum::<f64>() / n as f64;
        let sd = (c.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        assert!((mean - 0.3).abs() < 4.0 * 0.06 / (n as f64).sqrt(), "{mean}");
        assert!((sd - 0.06).abs() < 0.004, "{sd}");
        // The mass is drawn again below zero: every value is physical.
        assert!(runs.iter().all(|r| r[2].check(2).is_ok()));
        // No spread: the effects as given.
        assert_eq!(resolve_for_run(&effects, &[], 3, 1).unwrap(), effects);
    }

    #[test]
    fn a_truth_without_spread_is_the_effect_alone_and_with_one_carries_its_runs() {
        let e = Effect::TableTilt { gx: 0.01, gy: 0.0 };
        let plain = EffectTruth::list(&[e], &[], &["run01.txt".into()], &[vec![e]]);
        assert_eq!(
            serde_json::to_string(&plain[0]).unwrap(),
            serde_json::to_string(&e).unwrap()
        );
        let sp: Vec<Spread> = vec![[("gx".to_string(), 0.002)].into_iter().collect()];
        let names = vec!["run01.txt".to_string(), "run02.txt".to_string()];
        let per_run = vec![
            vec![Effect::TableTilt { gx: 0.011, gy: 0.0 }],
            vec![Effect::TableTilt { gx: 0.009, gy: 0.0 }],
        ];
        let t = EffectTruth::list(&[e], &sp, &names, &per_run);
        let j = serde_json::to_string(&t[0]).unwrap();
        assert_eq!(
            j,
            r#"{"id":"table_tilt","gx":0.01,"gy":0.0,"spread":{"gx":0.002},"per_run":{"run01.txt":{"gx":0.011},"run02.txt":{"gx":0.009}}}"#
        );
        let back: EffectTruth = serde_json::from_str(&j).unwrap();
        assert_eq!(back, t[0]);
    }

    #[test]
    fn duplicates_and_delays_longer_than_the_run_are_refused() {
        let text = "[[effect]]\nid = \"puck_drag\"\nc = 0.1\n\n[[effect]]\nid = \"puck_drag\"\nc = 0.2\n";
        let e = parse(text, Path::new("e.toml"), 2).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("repeats effect[0] on line 1"), "{e}");
        // The same effect on two joints is two effects.
        let two = "[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\n[[effect]]\nid = \"joint_viscous\"\njoint = 2\nb = 0.1\n";
        assert_eq!(parse(two, Path::new("e.toml"), 2).unwrap().len(), 2);
        let delay = "[[effect]]\nid = \"encoder_delay\"\nsamples = 100000\n";
        assert!(parse(delay, Path::new("e.toml"), 2).is_ok());
        let e = parse_for_run(delay, Path::new("e.toml"), 2, Some(433))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`samples` = 100000") && e.contains("433 lines"), "{e}");
        assert!(parse_for_run(&delay.replace("100000", "3"), Path::new("e.toml"), 2, Some(433)).is_ok());
    }
}
