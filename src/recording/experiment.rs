//! Experiment descriptions: what was done in a folder of runs.
//!
//! A folder may hold `experiment.toml`:
//!
//! ```toml
//! experiment = "1dof"                 # "1dof" | "2dof" | "thruster" | "custom"
//! params = "../../params/abv.toml"    # vehicle parameter file, relative to experiment.toml
//! thrusters = [3]                     # thruster ids fired when the thrust field is non-zero
//! columns = "columns.toml"            # optional column map, relative to experiment.toml
//! [[lock]]
//! joint = 2
//! angle = "recorded"                  # "recorded" (median of the encoder column) or a number (rad)
//! brace = "brace"                     # optional name of a [[brace]] in the parameter file
//! ```
//!
//! Every key is optional. Resolution order, later wins: the preset of the
//! experiment (conventions.md, "Experiments"), the file's keys, the
//! command-line flags ([`ExperimentOverrides`]). An `--experiment` that
//! names another experiment than the file's `experiment` replaces the
//! file's `thrusters` and `[[lock]]` too (they described the other one),
//! with a warning. The experiment is then checked against a few of its
//! runs: what cannot be true of a run (a locked joint that moves, a
//! thruster experiment with no thrust recorded) makes that run fail
//! ([`Experiment::check_run`]); what is merely suspicious (no joint moves,
//! a free joint that never moves, thrust that no thruster accounts for) is
//! a warning ([`Experiment::warnings`]). With neither a file nor
//! flags saying what was done (the experiment, its thrusters or its locks),
//! the experiment is inferred from the runs ([`infer_kind`]): thrust in
//! field 8 makes it `thruster`, a joint 2 that never moves while joint 1
//! does makes it `1dof`, anything else is `2dof`. The inference is recorded
//! in [`Experiment::inferred`] so that commands can say so.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::Recording;
use super::columns::{ColumnMap, ColumnMapError};

/// File name of an experiment description inside a run folder.
pub const EXPERIMENT_TOML: &str = "experiment.toml";

/// Errors from resolving an experiment. Each names the file (or the flag)
/// and the key.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// `experiment.toml` exists but could not be read.
    #[error("{path}: cannot read experiment description: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// TOML syntax error, unknown key or wrong type; the parser's message
    /// carries the line and key.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Parser message.
        message: String,
    },
    /// A key of `experiment.toml` with an impossible value.
    #[error("{path}: `{key}` = {value}: {expected}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key, e.g. `lock[0].angle` (0-based array positions).
        key: String,
        /// The offending value as written.
        value: String,
        /// What was expected instead.
        expected: String,
    },
    /// A command-line override with an impossible value.
    #[error("command line: {flag} {value}: {expected}")]
    InvalidFlag {
        /// The flag (or override field) name.
        flag: String,
        /// The offending value.
        value: String,
        /// What was expected instead.
        expected: String,
    },
    /// The column map named by the description (or a flag) is unusable; its
    /// message names the column map file.
    #[error("{source}")]
    Columns {
        /// The column map's error.
        source: ColumnMapError,
    },
}

/// The kind of experiment, which selects a preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ExperimentKind {
    /// Joint 1 moves, joint 2 braced at its recorded angle; no thrusters.
    OneDof,
    /// Joints 1 and 2 move; no thrusters.
    TwoDof,
    /// Joints 1 and 2 move; thruster 3 fired.
    Thruster,
    /// Nothing preset: whatever the file and flags say.
    Custom,
}

impl ExperimentKind {
    /// Every kind.
    pub const ALL: [ExperimentKind; 4] = [
        ExperimentKind::OneDof,
        ExperimentKind::TwoDof,
        ExperimentKind::Thruster,
        ExperimentKind::Custom,
    ];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ExperimentKind::OneDof => "1dof",
            ExperimentKind::TwoDof => "2dof",
            ExperimentKind::Thruster => "thruster",
            ExperimentKind::Custom => "custom",
        }
    }

    /// Look a kind up by its name.
    pub fn from_name(name: &str) -> Option<ExperimentKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The preset's thrusters and locks (conventions.md, "Experiments").
    pub fn preset(self) -> (Vec<u32>, Vec<LockSpec>) {
        match self {
            ExperimentKind::OneDof => (
                vec![],
                vec![LockSpec {
                    joint: 2,
                    angle: LockAngle::Recorded,
                    brace: Some("brace".into()),
                }],
            ),
            ExperimentKind::TwoDof | ExperimentKind::Custom => (vec![], vec![]),
            ExperimentKind::Thruster => (vec![3], vec![]),
        }
    }
}

impl std::fmt::Display for ExperimentKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ExperimentKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s).ok_or_else(|| format!("`{s}`: expected one of 1dof, 2dof, thruster, custom"))
    }
}

/// The angle a locked joint is held at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LockAngle {
    /// The median of that joint's encoder column, run by run.
    Recorded,
    /// A fixed angle (rad).
    Fixed(f64),
}

/// A locked (braced) joint.
#[derive(Debug, Clone, PartialEq)]
pub struct LockSpec {
    /// 1-based joint.
    pub joint: usize,
    /// The angle it is locked at.
    pub angle: LockAngle,
    /// Name of a `[[brace]]` of the parameter file attached while locked.
    pub brace: Option<String>,
}

/// Command-line overrides; `None` leaves the file's (or the preset's) value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExperimentOverrides {
    /// `--experiment`: selects the preset.
    pub experiment: Option<ExperimentKind>,
    /// `--params`: the vehicle parameter file (as given, relative to the
    /// working directory).
    pub params: Option<PathBuf>,
    /// `--thrusters`: thruster ids fired when the thrust field is non-zero.
    pub thrusters: Option<Vec<u32>>,
    /// `--columns`: a column map file (relative to the working directory).
    pub columns: Option<PathBuf>,
    /// `--lock`: the locked joints (replaces the whole list).
    pub locks: Option<Vec<LockSpec>>,
}

/// A resolved experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// The kind (its preset was the starting point).
    pub kind: ExperimentKind,
    /// The vehicle parameter file (not yet loaded).
    pub params_path: PathBuf,
    /// Thruster ids fired when the thrust field is non-zero.
    pub thrusters: Vec<u32>,
    /// Locked joints.
    pub locks: Vec<LockSpec>,
    /// The layout of the run files.
    pub columns: ColumnMap,
    /// When nothing said which experiment it is: the kind inferred from the
    /// runs, and why.
    pub inferred: Option<String>,
    /// What the runs read to resolve it say against it, for the user: no
    /// joint moves, a free joint that never moves, thrust recorded that no
    /// thruster accounts for ([`Experiment::check_sample`]).
    pub warnings: Vec<String>,
    /// The physically impossible samples the folder's runs had, taken out
    /// before any analysis ([`crate::recording::glitch`]), in run order;
    /// filled as the runs are read.
    pub glitches: Vec<crate::recording::glitch::Glitch>,
}

/// The file form of `experiment.toml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExperimentFile {
    #[serde(default)]
    experiment: Option<String>,
    #[serde(default)]
    params: Option<PathBuf>,
    #[serde(default)]
    thrusters: Option<Vec<u32>>,
    #[serde(default)]
    columns: Option<PathBuf>,
    #[serde(rename = "lock", default)]
    locks: Option<Vec<LockFile>>,
}

/// The file form of one `[[lock]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LockFile {
    joint: usize,
    #[serde(default)]
    angle: Option<toml::Value>,
    #[serde(default)]
    brace: Option<String>,
}

/// The typed content of an `experiment.toml` after checking its values.
#[derive(Debug)]
pub(super) struct Described {
    kind: Option<ExperimentKind>,
    params: Option<PathBuf>,
    thrusters: Option<Vec<u32>>,
    columns: Option<PathBuf>,
    locks: Option<Vec<LockSpec>>,
}

impl Described {
    /// Whether the file says anything of the experiment (its kind, its
    /// thrusters or its locks); otherwise the kind is inferred from the runs.
    pub(super) fn says_anything(&self) -> bool {
        self.kind.is_some() || self.thrusters.is_some() || self.locks.is_some()
    }
}

pub(super) fn parse_file(text: &str, path: &Path) -> Result<Described, ExperimentError> {
    let f: ExperimentFile = toml::from_str(text).map_err(|e| ExperimentError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let err = |key: String, value: String, expected: &str| ExperimentError::Invalid {
        path: path.to_path_buf(),
        key,
        value,
        expected: expected.to_string(),
    };
    let kind = match &f.experiment {
        None => None,
        Some(name) => Some(ExperimentKind::from_name(name).ok_or_else(|| {
            err(
                "experiment".into(),
                format!("\"{name}\""),
                "expected one of 1dof, 2dof, thruster, custom",
            )
        })?),
    };
    let locks = match &f.locks {
        None => None,
        Some(list) => {
            let mut out = Vec::with_capacity(list.len());
            for (i, l) in list.iter().enumerate() {
                let angle = match &l.angle {
                    None => LockAngle::Recorded,
                    Some(toml::Value::String(s)) if s == "recorded" => LockAngle::Recorded,
                    Some(toml::Value::Float(x)) if x.is_finite() => LockAngle::Fixed(*x),
                    Some(toml::Value::Integer(k)) => LockAngle::Fixed(*k as f64),
                    Some(v) => {
                        return Err(err(
                            format!("lock[{i}].angle"),
                            v.to_string(),
                            "expected \"recorded\" or a finite angle in rad",
                        ));
                    }
                };
                out.push(LockSpec {
                    joint: l.joint,
                    angle,
                    brace: l.brace.clone(),
                });
            }
            Some(out)
        }
    };
    if let Some(locks) = &locks {
        check_locks(locks, None, |i, key, value, expected| {
            err(format!("lock[{i}].{key}"), value, expected)
        })?;
    }
    if let Some(t) = &f.thrusters {
        check_thrusters(t, |i, value, expected| err(format!("thrusters[{i}]"), value, expected))?;
    }
    Ok(Described {
        kind,
        params: f.params,
        thrusters: f.thrusters,
        columns: f.columns,
        locks,
    })
}

/// Check lock joints (≥ 1, ≤ `n_joints` when known, unique), brace names
/// (non-empty) and fixed angles (finite).
fn check_locks<E>(
    locks: &[LockSpec],
    n_joints: Option<usize>,
    err: impl Fn(usize, &str, String, &str) -> E,
) -> Result<(), E> {
    for (i, l) in locks.iter().enumerate() {
        if l.joint == 0 {
            return Err(err(i, "joint", "0".into(), "expected a 1-based joint"));
        }
        if let Some(n) = n_joints
            && l.joint > n
        {
            return Err(err(
                i,
                "joint",
                l.joint.to_string(),
                &format!("the column map has {n} joint(s)"),
            ));
        }
        if locks[..i].iter().any(|o| o.joint == l.joint) {
            return Err(err(
                i,
                "joint",
                l.joint.to_string(),
                "each joint can be locked only once",
            ));
        }
        if let LockAngle::Fixed(a) = l.angle
            && !a.is_finite()
        {
            return Err(err(
                i,
                "angle",
                a.to_string(),
                "expected \"recorded\" or a finite angle in rad",
            ));
        }
        if l.brace.as_deref() == Some("") {
            return Err(err(
                i,
                "brace",
                "\"\"".into(),
                "expected the name of a [[brace]] of the parameter file",
            ));
        }
    }
    Ok(())
}

/// Check that thruster ids are unique.
fn check_thrusters<E>(ids: &[u32], err: impl Fn(usize, String, &str) -> E) -> Result<(), E> {
    for (i, id) in ids.iter().enumerate() {
        if ids[..i].contains(id) {
            return Err(err(i, id.to_string(), "thruster ids must be unique"));
        }
    }
    Ok(())
}

pub(super) fn resolve_parsed(
    file: Option<&Described>,
    dir: &Path,
    file_path: &Path,
    o: &ExperimentOverrides,
    default_params: &Path,
) -> Result<Experiment, ExperimentError> {
    let kind = o
        .experiment
        .or(file.and_then(|f| f.kind))
        .unwrap_or(ExperimentKind::TwoDof);
    let (mut thrusters, mut locks) = kind.preset();
    let mut params_path = default_params.to_path_buf();
    // Which source set the column map and the locks, for messages.
    let mut columns_path: Option<PathBuf> = None;
    let mut locks_from_file = false;

    let mut warnings = Vec::new();
    if let Some(f) = file {
        // `--experiment` naming another experiment than the file's replaces
        // the file's description of what was done (its thrusters and locks
        // belong to the other experiment); how to read the runs stays.
        let replaced = match (o.experiment, f.kind) {
            (Some(flag), Some(said)) if flag != said => {
                if f.thrusters.is_some() || f.locks.is_some() {
                    warnings.push(format!(
                        "--experiment {} replaces {}'s experiment = \"{}\", so its `thrusters` and [[lock]] are not used (the {} preset's are)",
                        flag.name(),
                        file_path.display(),
                        said.name(),
                        flag.name()
                    ));
                }
                true
            }
            _ => false,
        };
        if let Some(p) = &f.params {
            params_path = crate::bundled::join(dir, p);
        }
        if let Some(t) = f.thrusters.as_ref().filter(|_| !replaced) {
            thrusters = t.clone();
        }
        if let Some(c) = &f.columns {
            columns_path = Some(crate::bundled::join(dir, c));
        }
        if let Some(l) = f.locks.as_ref().filter(|_| !replaced) {
            locks = l.clone();
            locks_from_file = true;
        }
    }
    if let Some(p) = &o.params {
        params_path = p.clone();
    }
    if let Some(t) = &o.thrusters {
        check_thrusters(t, |_, value, expected| ExperimentError::InvalidFlag {
            flag: "--thrusters".into(),
            value,
            expected: expected.into(),
        })?;
        thrusters = t.clone();
    }
    if let Some(c) = &o.columns {
        columns_path = Some(c.clone());
    }
    let locks_from_flags = o.locks.is_some();
    if let Some(l) = &o.locks {
        locks = l.clone();
    }

    let columns = match &columns_path {
        Some(p) => ColumnMap::load(p).map_err(|source| ExperimentError::Columns { source })?,
        None => ColumnMap::data_txt(),
    };
    let n = Some(columns.joints());
    if locks_from_flags {
        check_locks(&locks, n, |i, key, value, expected| ExperimentError::InvalidFlag {
            flag: format!("--lock (entry {}, {key})", i + 1),
            value,
            expected: expected.into(),
        })?;
    } else if locks_from_file {
        check_locks(&locks, n, |i, key, value, expected| ExperimentError::Invalid {
            path: file_path.to_path_buf(),
            key: format!("lock[{i}].{key}"),
            value,
            expected: expected.into(),
        })?;
    } else if let Some(bad) = locks.iter().find(|l| l.joint > columns.joints()) {
        // The preset's lock (joint 2) against a map with fewer joints.
        let expected = format!(
            "the {} preset locks joint {} but the column map has {} joint(s); give [[lock]] explicitly",
            kind.name(),
            bad.joint,
            columns.joints()
        );
        return Err(if o.experiment.is_some() {
            ExperimentError::InvalidFlag {
                flag: "--experiment".into(),
                value: kind.name().into(),
                expected,
            }
        } else {
            ExperimentError::Invalid {
                path: file_path.to_path_buf(),
                key: "experiment".into(),
                value: format!("\"{}\"", kind.name()),
                expected,
            }
        });
    }
    Ok(Experiment {
        kind,
        params_path,
        thrusters,
        locks,
        columns,
        inferred: None,
        warnings,
        glitches: Vec::new(),
    })
}

/// Median of the finite values of `v` (NaN when there are none).
pub use crate::stats::robust::median;

impl Experiment {
    /// Load the vehicle parameters and check that this experiment fits
    /// them (its thrusters, locked joints and braces exist), so that a
    /// mismatch is one error about the folder, not one per run.
    pub fn load_params(&self, dir: &Path) -> anyhow::Result<crate::params::Params> {
        use anyhow::Context;
        let params = crate::params::Params::load(&self.params_path)
            .with_context(|| format!("{}: cannot load the vehicle parameters", dir.display()))?;
        let source = if crate::bundled::is_file(&dir.join(EXPERIMENT_TOML)) {
            format!("{}", dir.join("experiment.toml").display())
        } else {
            "the command-line flags".to_string()
        };
        let fail = |what: String| {
            anyhow::anyhow!(
                "{}: {what} (the experiment is from {source}; the vehicle from {})",
                dir.display(),
                self.params_path.display()
            )
        };
        let ids: Vec<u32> = params.file.thrusters.iter().map(|t| t.id).collect();
        for t in &self.thrusters {
            if !ids.contains(t) {
                return Err(fail(format!(
                    "`thrusters` names thruster {t}, which the parameter file does not define (it has {ids:?})"
                )));
            }
        }
        let n = params.n_joints();
        for l in &self.locks {
            if l.joint == 0 || l.joint > n {
                return Err(fail(format!(
                    "a lock names joint {}, but the vehicle has joints 1..={n}",
                    l.joint
                )));
            }
            if let Some(b) = &l.brace
                && !params.file.braces.iter().any(|x| x.name.as_deref() == Some(b.as_str()))
            {
                return Err(fail(format!(
                    "the lock of joint {} names brace \"{b}\", which the parameter file has no [[brace]] of",
                    l.joint
                )));
            }
        }
        Ok(params)
    }

    /// The lock angle of each locked joint in run `rec`: `(joint (1-based),
    /// angle (rad), brace)`. For [`LockAngle::Recorded`] it is the median of
    /// that joint's encoder column; NaN if the recording has no such joint.
    pub fn lock_angles(&self, rec: &Recording) -> Vec<(usize, f64, Option<String>)> {
        self.locks
            .iter()
            .map(|l| {
                let angle = match l.angle {
                    LockAngle::Fixed(a) => a,
                    LockAngle::Recorded => match l.joint.checked_sub(1).and_then(|j| rec.q.get(j)) {
                        Some(q) => median(q),
                        None => f64::NAN,
                    },
                };
                (l.joint, angle, l.brace.clone())
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert_eq!(median(&[f64::NAN, 5.0]), 5.0);
    }

    #[test]
    fn kinds_round_trip_their_names() {
        for k in ExperimentKind::ALL {
            assert_eq!(k.name().parse::<ExperimentKind>().unwrap(), k);
        }
        assert!("3dof".parse::<ExperimentKind>().is_err());
    }

    #[test]
    fn bad_lock_angle_names_the_key() {
        let e = parse_file("[[lock]]\njoint = 2\nangle = \"measured\"\n", Path::new("e.toml")).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("e.toml") && s.contains("lock[0].angle"), "{s}");
    }

    #[test]
    fn duplicate_thrusters_are_rejected() {
        let e = parse_file("thrusters = [3, 3]\n", Path::new("e.toml")).unwrap_err();
        assert!(e.to_string().contains("thrusters[1]"), "{e}");
    }
}
