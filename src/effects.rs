//! The vocabulary of unmodelled effects (conventions.md, "Unmodelled effects:
//! one vocabulary"). The simulator's effects file, the `truth.json` beside
//! simulated runs and the missing-physics report all use these identifiers
//! and parameters, in SI units unless stated. Joints are numbered 1..N and
//! links 0..N (0 = base).

use serde::{Deserialize, Serialize};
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
            Effect::InertiaError { link, inertia } => {
                if link > n_joints {
                    Err(format!("`link` = {link}: the vehicle has links 0..={n_joints}"))
                } else {
                    positive("inertia", inertia)
                }
            }
            Effect::EncoderDelay { .. } => Ok(()),
        }
    }
}

/// Load and check an effects file:
///
/// ```toml
/// [[effect]]
/// id = "joint_viscous"
/// joint = 1
/// b = 0.1
/// ```
pub fn load(path: &Path, n_joints: usize) -> Result<Vec<Effect>, EffectsError> {
    crate::io::register_input(path);
    let text = std::fs::read_to_string(path).map_err(|source| EffectsError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path, n_joints)
}

/// Parse and check effects text (`path` for messages).
pub fn parse(text: &str, path: &Path, n_joints: usize) -> Result<Vec<Effect>, EffectsError> {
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
    Ok(f.effect)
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
    }
}
