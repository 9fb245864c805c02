//! The experiment against its runs: the experiment inferred from the runs
//! when nothing says it ([`infer_kind`]), the warnings a few runs give
//! against an experiment ([`Experiment::check_sample`]) and the check of
//! each run ([`Experiment::check_run`]), and [`resolve`], which reads a
//! folder's experiment with them. It sits above `experiment.rs` (the types
//! and the file), which does not use it.

use std::path::{Path, PathBuf};

use super::Recording;
use super::columns::ColumnMap;
use super::experiment::{
    Described, EXPERIMENT_TOML, Experiment, ExperimentError, ExperimentKind, ExperimentOverrides, parse_file,
    resolve_parsed,
};

/// A run that does not fit its experiment (see [`Experiment::check_run`]).
/// The messages leave the run's file out: the folder readers put it first.
#[derive(Debug, thiserror::Error)]
pub enum RunMismatch {
    /// A locked (braced) joint moves.
    #[error(
        "joint {joint} is locked in the {kind} experiment (held at its recorded angle), but its encoder moves by {degrees:.1}° in this run; expected a locked joint to stay within {limit:.0}° (if it moves, it is not locked: give --experiment 2dof, or --lock for the joints that are)",
        limit = MOVING_JOINT_RAD.to_degrees()
    )]
    LockedJointMoves {
        /// The run.
        path: PathBuf,
        /// The joint (1-based).
        joint: usize,
        /// Its excursion (°).
        degrees: f64,
        /// The experiment's name.
        kind: &'static str,
    },
    /// The experiment fires thrusters, but the run records no thrust.
    #[error(
        "the {kind} experiment fires thruster(s) {thrusters} whenever thrust is recorded, but {field} is 0 on every line of the run; a thruster run records the thrust it fires (if no thruster fired, give --experiment 1dof or 2dof)"
    )]
    NoThrust {
        /// The run.
        path: PathBuf,
        /// The experiment's name.
        kind: &'static str,
        /// The thruster ids.
        thrusters: String,
        /// The thrust field, in words.
        field: String,
    },
}

/// Largest encoder excursion (rad) of a joint that counts as not moving:
/// 0.5°, a few hundred counts of a 4096-count encoder geared down, far
/// below the tens of degrees of a maneuver.
pub const STILL_JOINT_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// Smallest encoder excursion (rad) of a joint that counts as moving: 5°,
/// ten times [`STILL_JOINT_RAD`]. A locked joint that moves more than this
/// in a run makes the run unusable ([`Experiment::check_run`]).
pub const MOVING_JOINT_RAD: f64 = 10.0 * STILL_JOINT_RAD;

/// Runs read to infer the experiment and to check it against the runs.
pub const INFER_RUNS: usize = 3;

/// The first [`INFER_RUNS`] runs of `dir` that can be read (none when the
/// folder cannot be listed: the command's own reading reports why).
pub(super) fn sample_runs(dir: &Path, columns: &ColumnMap) -> Vec<Recording> {
    let Ok(paths) = super::list_runs_for(dir, columns) else {
        return Vec::new();
    };
    paths
        .iter()
        .filter_map(|p| super::read_run_in(dir, p, columns).ok())
        .take(INFER_RUNS)
        .collect()
}

/// Range (max − min) of the finite values of `q` (0 when there are none).
fn excursion(q: &[f64]) -> f64 {
    let (lo, hi) = q
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    if hi >= lo { hi - lo } else { 0.0 }
}

/// A run's file name, for messages: `run01.txt`, or `run01/Data.txt` for a
/// run in its own folder.
fn run_file(r: &Recording) -> String {
    let file = r
        .source
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    if file.eq_ignore_ascii_case(super::folder::DATA_TXT)
        && let Some(d) = r.source.parent().and_then(|p| p.file_name())
    {
        return format!("{}/{file}", d.to_string_lossy());
    }
    file
}

/// "run01.txt, run02.txt and run03.txt".
fn run_list(runs: &[Recording]) -> String {
    let names: Vec<String> = runs.iter().map(run_file).collect();
    match names.len() {
        0 => String::new(),
        1 => names[0].clone(),
        n => format!("{} and {}", names[..n - 1].join(", "), names[n - 1]),
    }
}

/// Per joint (0-based), the largest excursion over `runs`.
fn excursions(runs: &[Recording]) -> Vec<f64> {
    let n = runs.iter().map(|r| r.q.len()).max().unwrap_or(0);
    (0..n)
        .map(|j| {
            runs.iter()
                .filter_map(|r| r.q.get(j))
                .map(|q| excursion(q))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// "joint 1 by 41.3°, joint 2 by 0.02°".
fn describe_excursions(ex: &[f64]) -> String {
    ex.iter()
        .enumerate()
        .map(|(j, x)| format!("joint {} by {:.2}°", j + 1, x.to_degrees()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Infer which preset experiment the runs of `dir` come from, with the
/// reason in words: runs with another number of joints than the thesis's
/// two → `custom` (nothing locked, no thruster); thrust recorded in any run → `thruster`; joint 2 still
/// (within [`STILL_JOINT_RAD`]) in every run while joint 1 moves → `1dof`;
/// otherwise `2dof`, with the reason saying which joints move (or that
/// none does). `None` when no run can be read (the command's own reading
/// then reports why).
pub fn infer_kind(dir: &Path, columns: &ColumnMap) -> Option<(ExperimentKind, String)> {
    infer_from(&sample_runs(dir, columns))
}

pub(super) fn infer_from(runs: &[Recording]) -> Option<(ExperimentKind, String)> {
    let first = runs.first()?;
    if first.n_joints() != 2 {
        return Some((
            ExperimentKind::Custom,
            format!(
                "the runs have {} joint(s), and the presets (1dof, 2dof, thruster) are the thesis's two-joint experiments: nothing is locked and no thruster is fired (a base wrench the log records is used as it is)",
                first.n_joints()
            ),
        ));
    }
    if let Some(r) = runs
        .iter()
        .find(|r| r.thrust.iter().any(|f| f.is_finite() && *f != 0.0))
    {
        return Some((
            ExperimentKind::Thruster,
            format!("the thrust field is non-zero in {}", run_file(r)),
        ));
    }
    let ex = excursions(runs);
    let moving: Vec<usize> = (0..ex.len()).filter(|&j| ex[j] > MOVING_JOINT_RAD).collect();
    let of_runs = format!("in {} run(s) read ({})", runs.len(), run_list(runs));
    if ex.len() >= 2 && ex[1] <= STILL_JOINT_RAD && moving.contains(&0) {
        return Some((
            ExperimentKind::OneDof,
            format!(
                "joint 2 stays within {:.2}° {of_runs} while joint 1 moves by {:.1}°, and no thrust is recorded",
                ex[1].to_degrees(),
                ex[0].to_degrees()
            ),
        ));
    }
    let why = if moving.is_empty() {
        format!(
            "no thrust is recorded and no joint moves by more than {:.0}° {of_runs} ({}), so nothing points to 1dof or thruster",
            MOVING_JOINT_RAD.to_degrees(),
            describe_excursions(&ex)
        )
    } else if moving.len() == ex.len() {
        format!(
            "the joints move ({}) {of_runs} and no thrust is recorded",
            describe_excursions(&ex)
        )
    } else {
        format!(
            "only {} move(s) by more than {:.0}° ({}) {of_runs}, and no thrust is recorded",
            moving
                .iter()
                .map(|j| format!("joint {}", j + 1))
                .collect::<Vec<_>>()
                .join(", "),
            MOVING_JOINT_RAD.to_degrees(),
            describe_excursions(&ex)
        )
    };
    Some((ExperimentKind::TwoDof, why))
}

impl Experiment {
    /// The field that holds thrust, for messages ("field 8"), or why none does.
    fn thrust_field(&self) -> String {
        match self.columns.column(super::Quantity::Thrust, None) {
            Some(c) => format!("field {} (thrust)", c.index),
            None => "the thrust (the column map maps no thrust column, so it reads 0)".into(),
        }
    }

    /// What the runs `sample` (a few runs of the folder) say against this
    /// experiment, as warnings: no joint moves; a free joint that never
    /// moves while another does; thrust recorded that no thruster accounts
    /// for. (What makes a run unusable is an error of [`Self::check_run`].)
    pub fn check_sample(&self, sample: &[Recording]) -> Vec<String> {
        let mut w = Vec::new();
        if sample.is_empty() {
            return w;
        }
        let of_runs = format!("in the {} run(s) read ({})", sample.len(), run_list(sample));
        let ex = excursions(sample);
        let moving: Vec<usize> = (0..ex.len()).filter(|&j| ex[j] > MOVING_JOINT_RAD).collect();
        if moving.is_empty() {
            w.push(format!(
                "no joint moves by more than {:.0}° {of_runs} ({}): there is no maneuver, so the comparison is one of sensor noise",
                MOVING_JOINT_RAD.to_degrees(),
                describe_excursions(&ex)
            ));
        } else {
            for (j, x) in ex.iter().enumerate() {
                let joint = j + 1;
                if *x <= STILL_JOINT_RAD && !self.locks.iter().any(|l| l.joint == joint) {
                    let hint = if ex.len() == 2 {
                        format!("--lock {joint}, or --experiment 1dof for the thesis's brace of joint 2")
                    } else {
                        format!("--lock {joint}")
                    };
                    w.push(format!(
                        "joint {joint} is free in the {} experiment but stays within {:.2}° {of_runs} while another joint moves: if it was locked or braced, say so ({hint}), or its inertia is modelled wrong",
                        self.kind.name(),
                        x.to_degrees()
                    ));
                }
            }
        }
        if self.thrusters.is_empty()
            && let Some(r) = sample
                .iter()
                .find(|r| r.thrust.iter().any(|f| f.is_finite() && *f != 0.0))
        {
            w.push(format!(
                "{} records thrust in {}, but the {} experiment fires no thruster: the thrust is left out of the calculated accelerations (give --thrusters IDS, or --experiment thruster)",
                self.thrust_field(),
                run_file(r),
                self.kind.name()
            ));
        }
        w
    }

    /// Check one run against this experiment: a locked joint must not move
    /// (by more than [`MOVING_JOINT_RAD`]), and when the experiment fires
    /// thrusters the run must record thrust on some line.
    pub fn check_run(&self, rec: &Recording) -> Result<(), RunMismatch> {
        for l in &self.locks {
            if let Some(q) = l.joint.checked_sub(1).and_then(|j| rec.q.get(j)) {
                let x = excursion(q);
                if x > MOVING_JOINT_RAD {
                    return Err(RunMismatch::LockedJointMoves {
                        path: rec.source.clone(),
                        joint: l.joint,
                        degrees: x.to_degrees(),
                        kind: self.kind.name(),
                    });
                }
            }
        }
        if !self.thrusters.is_empty() && !rec.thrust.iter().any(|f| f.is_finite() && *f != 0.0) {
            return Err(RunMismatch::NoThrust {
                path: rec.source.clone(),
                kind: self.kind.name(),
                thrusters: self
                    .thrusters
                    .iter()
                    .map(|t| t.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                field: self.thrust_field(),
            });
        }
        Ok(())
    }
}

/// Resolve the experiment of the run folder `dir`: read `dir/experiment.toml`
/// if there is one, start from the preset of the experiment kind (flag, else
/// file, else inferred from the runs by [`infer_kind`] when neither says
/// anything of the experiment), apply the file's keys, then the overrides. Paths in
/// the file are relative to the file; paths in the overrides and
/// `default_params` are used as given. The parameter file is not read.
/// A few runs are read (see [`INFER_RUNS`]) to infer the experiment and to
/// check it against them ([`Experiment::warnings`]).
pub fn resolve(
    dir: &Path,
    overrides: &ExperimentOverrides,
    default_params: &Path,
) -> Result<Experiment, ExperimentError> {
    let file_path = dir.join(EXPERIMENT_TOML);
    let file = if crate::bundled::is_file(&file_path) {
        crate::io::register_input(&file_path);
        let text = crate::bundled::read_to_string(&file_path).map_err(|source| ExperimentError::Io {
            path: file_path.clone(),
            source,
        })?;
        Some(parse_file(&text, &file_path)?)
    } else {
        None
    };
    let said = |f: &Described| f.says_anything();
    let given = overrides.experiment.is_some()
        || overrides.thrusters.is_some()
        || overrides.locks.is_some()
        || file.as_ref().is_some_and(said);
    let mut e = resolve_parsed(file.as_ref(), dir, &file_path, overrides, default_params)?;
    let sample = sample_runs(dir, &e.columns);
    if !given && let Some((kind, why)) = infer_from(&sample) {
        if kind != e.kind {
            let o = ExperimentOverrides {
                experiment: Some(kind),
                ..overrides.clone()
            };
            e = resolve_parsed(file.as_ref(), dir, &file_path, &o, default_params)?;
        }
        e.inferred = Some(why);
    }
    let more = e.check_sample(&sample);
    e.warnings.extend(more);
    Ok(e)
}
