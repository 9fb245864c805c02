//! Vehicle parameter files (TOML).
//!
//! A parameter file describes a planar chain: link 0 is the free-floating
//! base, links 1..N follow it through revolute joints 1..N. Every length is
//! in metres, every vector is `[x, y]` in the frame of the link that owns it
//! (conventions.md, "Frames and angles"):
//!
//! * link 0's frame has its origin at the geometric centre of the base and x
//!   toward joint 1;
//! * link k's frame (k ≥ 1) has its origin on the axis of joint k, x along
//!   the link, and is parallel to link k−1's frame when q_k = 0; or, with
//!   `zero = a` in the joint's `[[joint]]` (rad, default 0), rotated by a
//!   from link k−1's frame when the recorded q_k is 0 (an extension of the
//!   conventions for logs whose joint zero is not along the previous link,
//!   such as SPOT's shoulder at π/2). Link 0's x need not point at joint 1:
//!   `next` of link 0 may be any point.
//!
//! Loading is `text → toml table → overrides → typed struct → validation`;
//! the override step is what parameter sweeps use (see [`apply_override`]).

pub mod prior;
mod schema;
mod validate;

/// Most bodies (base + links) a vehicle may have. Fixed so that the model's
/// per-sample evaluation uses stack arrays only (`model` re-exports it).
pub const MAX_BODIES: usize = 8;

pub use schema::{BodySpec, ImuSpec, JointSpec, LinkSpec, ParamsFile, PointSpec, ThrusterSpec};

use std::path::{Path, PathBuf};

/// Errors from reading or checking a parameter file. Each names the file and
/// the key so that the user can go straight to the offending line.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// The file could not be read at all.
    #[error("{path}: cannot read parameter file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// TOML syntax error, unknown key, missing field or wrong type. The
    /// message from the TOML parser carries the line, column and key.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Parser message (with line and key).
        message: String,
    },
    /// A value that parses but is physically impossible.
    #[error("{path}: `{key}` = {value}: {expected}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key, e.g. `link[1].mass`.
        key: String,
        /// The offending value as written.
        value: String,
        /// What was expected instead.
        expected: String,
    },
    /// An override (from a sweep variant) names a key that does not exist or
    /// has the wrong type.
    #[error("{path}: override `{key}`: {message}")]
    Override {
        /// The file being overridden.
        path: PathBuf,
        /// The override key.
        key: String,
        /// Why it cannot be applied.
        message: String,
    },
}

/// Validated vehicle parameters: the typed content of a parameter file,
/// guaranteed physically meaningful (positive masses and inertias, finite
/// vectors, one joint per moving link, ...).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Params {
    /// Where the parameters came from (for messages).
    pub source: PathBuf,
    /// The file's content.
    pub file: ParamsFile,
}

impl Params {
    /// Read, parse and validate a parameter file.
    pub fn load(path: &Path) -> Result<Params, ParamsError> {
        Self::load_with_overrides(path, &[])
    }

    /// Read a parameter file, apply `overrides` (dotted key, TOML value), then
    /// parse and validate.
    pub fn load_with_overrides(path: &Path, overrides: &[(String, toml::Value)]) -> Result<Params, ParamsError> {
        crate::io::register_input(path);
        let text = crate::bundled::read_to_string(path).map_err(|source| ParamsError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str_with_overrides(&text, path, overrides)
    }

    /// Parse and validate parameter text; `path` is used in messages only.
    pub fn from_str(text: &str, path: &Path) -> Result<Params, ParamsError> {
        Self::from_str_with_overrides(text, path, &[])
    }

    /// Parse text, apply overrides, validate.
    pub fn from_str_with_overrides(
        text: &str,
        path: &Path,
        overrides: &[(String, toml::Value)],
    ) -> Result<Params, ParamsError> {
        if overrides.is_empty() {
            // Straight from the text, so that messages carry the line number.
            let file: ParamsFile = toml::from_str(text).map_err(|e| ParamsError::Syntax {
                path: path.to_path_buf(),
                message: e.to_string().trim_end().to_string(),
            })?;
            validate::validate(&file, path)?;
            prior::validate(&file, path)?;
            prior::validate(&file, path)?;
            return Ok(Params {
                source: path.to_path_buf(),
                file,
            });
        }
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| ParamsError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        for (key, value) in overrides {
            apply_override(&mut table, key, value.clone()).map_err(|message| ParamsError::Override {
                path: path.to_path_buf(),
                key: key.clone(),
                message,
            })?;
        }
        Self::from_table(table, path)
    }

    /// Deserialize and validate an already parsed table.
    pub fn from_table(table: toml::Table, path: &Path) -> Result<Params, ParamsError> {
        let file: ParamsFile = ParamsFile::deserialize_table(table).map_err(|message| ParamsError::Syntax {
            path: path.to_path_buf(),
            message,
        })?;
        validate::validate(&file, path)?;
        prior::validate(&file, path)?;
        Ok(Params {
            source: path.to_path_buf(),
            file,
        })
    }

    /// Re-validate after a programmatic change (used by effects and sweeps
    /// that edit the typed struct directly).
    pub fn revalidate(&self) -> Result<(), ParamsError> {
        validate::validate(&self.file, &self.source)?;
        prior::validate(&self.file, &self.source)
    }

    /// Number of moving links (= joints) N.
    pub fn n_joints(&self) -> usize {
        self.file.links.len() - 1
    }

    /// Total mass of the links, the extra bodies, but no brace (kg).
    pub fn total_mass(&self) -> f64 {
        self.file.links.iter().map(|l| l.mass).sum::<f64>() + self.file.extra_bodies.iter().map(|b| b.mass).sum::<f64>()
    }

    /// Find a thruster by its id.
    pub fn thruster(&self, id: u32) -> Option<&ThrusterSpec> {
        self.file.thrusters.iter().find(|t| t.id == id)
    }

    /// Find a brace by its name.
    pub fn brace(&self, name: &str) -> Option<&BodySpec> {
        self.file.braces.iter().find(|b| b.name.as_deref() == Some(name))
    }
}

/// Apply one override to a parsed TOML table.
///
/// Keys are dotted paths with optional array indices, as a user would write
/// them in a sweep variant: `link[0].inertia`, `link.2.cm`, `joint[1].torque_constant`,
/// `thruster[2].force`. The key must already exist (a typo must not silently
/// add a new key), and the new value must have the same TOML type, except
/// that an integer may replace a float.
pub fn apply_override(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts = split_key(key)?;
    let (last, init) = parts.split_last().ok_or_else(|| "empty key".to_string())?;
    let mut cur: &mut toml::Value = table
        .get_mut(match &init.first() {
            Some(KeyPart::Name(n)) => n.as_str(),
            Some(KeyPart::Index(_)) => return Err("a key must start with a name".into()),
            None => match last {
                KeyPart::Name(n) => n.as_str(),
                KeyPart::Index(_) => return Err("a key must start with a name".into()),
            },
        })
        .ok_or_else(|| format!("no key `{}` in the parameter file", first_name(&parts)))?;
    if init.is_empty() {
        return replace_checked(cur, value);
    }
    for part in &init[1..] {
        cur = step(cur, part)?;
    }
    let target = step(cur, last)?;
    replace_checked(target, value)
}

fn first_name(parts: &[KeyPart]) -> String {
    match parts.first() {
        Some(KeyPart::Name(n)) => n.clone(),
        _ => String::new(),
    }
}

fn step<'a>(cur: &'a mut toml::Value, part: &KeyPart) -> Result<&'a mut toml::Value, String> {
    match part {
        KeyPart::Name(n) => match cur {
            toml::Value::Table(t) => t.get_mut(n).ok_or_else(|| format!("no key `{n}` here")),
            _ => Err(format!("`{n}`: the parent is not a table")),
        },
        KeyPart::Index(i) => match cur {
            toml::Value::Array(a) => {
                let len = a.len();
                a.get_mut(*i)
                    .ok_or_else(|| format!("index {i} is out of range (the array has {len} entries)"))
            }
            _ => Err(format!("[{i}]: the parent is not an array")),
        },
    }
}

fn replace_checked(target: &mut toml::Value, value: toml::Value) -> Result<(), String> {
    use toml::Value as V;
    let ok = matches!(
        (&*target, &value),
        (V::Float(_), V::Float(_))
            | (V::Float(_), V::Integer(_))
            | (V::Integer(_), V::Integer(_))
            | (V::String(_), V::String(_))
            | (V::Boolean(_), V::Boolean(_))
            | (V::Array(_), V::Array(_))
    );
    if !ok {
        return Err(format!(
            "type mismatch: the file has {} there, the override gives {}",
            target.type_str(),
            value.type_str()
        ));
    }
    *target = match (&*target, value) {
        (V::Float(_), V::Integer(i)) => V::Float(i as f64),
        (_, v) => v,
    };
    Ok(())
}

#[derive(Debug)]
enum KeyPart {
    Name(String),
    Index(usize),
}

fn split_key(key: &str) -> Result<Vec<KeyPart>, String> {
    let mut parts = Vec::new();
    for seg in key.split('.') {
        if seg.is_empty() {
            return Err(format!("malformed key `{key}`"));
        }
        // `name[3]`, `[3]`, `3` and `name` are all accepted.
        let (name, rest) = match seg.find('[') {
            Some(p) => (&seg[..p], &seg[p..]),
            None => (seg, ""),
        };
        if !name.is_empty() {
            if let Ok(i) = name.parse::<usize>() {
                parts.push(KeyPart::Index(i));
            } else {
                parts.push(KeyPart::Name(name.to_string()));
            }
        }
        let mut rest = rest;
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| format!("malformed key `{key}`"))?;
            let idx: usize = rest[1..close]
                .parse()
                .map_err(|_| format!("malformed index in `{key}`"))?;
            parts.push(KeyPart::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("malformed key `{key}`"));
            }
        }
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = r#"
[[link]]
mass = 10.0
inertia = 0.2
cm = [0.0, 0.0]
next = [0.2, 0.0]
[[link]]
mass = 2.0
inertia = 0.01
cm = [0.1, 0.0]
next = [0.2, 0.0]
[[joint]]
torque_constant = 6.0
current_limit = 0.9
[imu]
at = [-0.1, 0.0]
"#;

    #[test]
    fn override_replaces_nested_float() {
        let mut t: toml::Table = MINI.parse().unwrap();
        apply_override(&mut t, "link[1].mass", toml::Value::Float(3.0)).unwrap();
        apply_override(&mut t, "link.0.inertia", toml::Value::Integer(1)).unwrap();
        let p = Params::from_table(t, Path::new("mini.toml")).unwrap();
        assert_eq!(p.file.links[1].mass, 3.0);
        assert_eq!(p.file.links[0].inertia, 1.0);
    }

    #[test]
    fn override_of_unknown_key_is_refused() {
        let mut t: toml::Table = MINI.parse().unwrap();
        let e = apply_override(&mut t, "link[1].masss", toml::Value::Float(3.0)).unwrap_err();
        assert!(e.contains("masss"), "{e}");
        let e = apply_override(&mut t, "link[7].mass", toml::Value::Float(3.0)).unwrap_err();
        assert!(e.contains("out of range"), "{e}");
        let e = apply_override(&mut t, "link[0].mass", toml::Value::String("x".into())).unwrap_err();
        assert!(e.contains("type mismatch"), "{e}");
    }
}
