//! The vocabulary of unmodelled effects (conventions.md, "Unmodelled effects:
//! one vocabulary"). The simulator's effects file, the `truth.json` beside
//! simulated runs and the missing-physics report all use these identifiers
//! and parameters, in SI units unless stated. Joints are numbered 1..N and
//! links 0..N (0 = base).

use crate::sim::extras::Extra;
use serde::{Deserialize, Serialize};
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
    #[error("{path}: effect[{index}] ({id}): {message}")]
    Invalid {
        /// File.
        path: std::path::PathBuf,
        /// 0-based index in the file.
        index: usize,
        /// Effect id.
        id: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EffectsFile {
    #[serde(default)]
    effect: Vec<Effect>,
    #[serde(default)]
    extra: Vec<Extra>,
}

/// An effects file: the effects of the vocabulary (`[[effect]]`) and the
/// simulator-only physics outside it (`[[extra]]`, [`crate::sim::extras`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EffectsSpec {
    /// `[[effect]]` tables.
    pub effects: Vec<Effect>,
    /// `[[extra]]` tables.
    pub extras: Vec<Extra>,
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
        }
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
        }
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
    parse(&read(path)?, path, n_joints)
}

fn read(path: &Path) -> Result<String, EffectsError> {
    crate::io::register_input(path);
    std::fs::read_to_string(path).map_err(|source| EffectsError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Load and check an effects file with its `[[effect]]` and `[[extra]]` tables.
pub fn load_with_extras(path: &Path, n_joints: usize) -> Result<EffectsSpec, EffectsError> {
    parse_with_extras(&read(path)?, path, n_joints)
}

/// Parse and check effects text of the vocabulary only (`path` for messages).
pub fn parse(text: &str, path: &Path, n_joints: usize) -> Result<Vec<Effect>, EffectsError> {
    let spec = parse_with_extras(text, path, n_joints)?;
    if let Some(x) = spec.extras.first() {
        return Err(EffectsError::ExtraNotAllowed {
            path: path.to_path_buf(),
            index: 0,
            id: x.id().into(),
        });
    }
    Ok(spec.effects)
}

/// Parse and check effects text with `[[extra]]` tables (`path` for messages).
pub fn parse_with_extras(text: &str, path: &Path, n_joints: usize) -> Result<EffectsSpec, EffectsError> {
    let f: EffectsFile = toml::from_str(text).map_err(|e| EffectsError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    for (i, e) in f.effect.iter().enumerate() {
        e.check(n_joints).map_err(|message| EffectsError::Invalid {
            path: path.to_path_buf(),
            index: i,
            id: e.id().into(),
            message,
        })?;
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
        effects: f.effect,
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
}
