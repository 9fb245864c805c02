//! The recordings of a sweep, read once and prepared for every variant:
//! folders resolved as `spacearm analyze` resolves them, runs read in
//! parallel (a bad run is reported and skipped unless `strict`), runs with
//! the same assembly grouped so that a variant's model is built once per
//! group, and the parameter-independent part of both analyses done once.
//!
//! A run's model depends on the parameters and on the experiment's locks at
//! that run's angles (`1dof` locks joint 2 at its recorded median); runs of
//! a folder whose lock angles are bitwise equal share one model.

use super::position::PositionRun;
use crate::analysis::AnalysisOptions;
use crate::analysis::folder::experiment_label;
use crate::analysis::prepared::PreparedRun;
use crate::integrate::IntegrateOptions;
use crate::integrate::folder::Choice;
use crate::model::{Assembly, Lock, Model, ModelError};
use crate::params::Params;
use crate::recording::{Experiment, ExperimentOverrides, Recording, list_runs_for, read_run_in, resolve};
use anyhow::{Context, bail};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// One vehicle parameter file used by the folders.
#[derive(Debug, Clone)]
pub struct ParamsSource {
    /// The file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// Parsed, before any override.
    pub table: toml::Table,
    /// Validated, no override.
    pub nominal: Params,
}

/// Runs of a folder with the same assembly (lock angles and braces).
#[derive(Debug, Clone)]
pub struct LockGroup {
    /// (joint, angle, brace) of each lock.
    pub locks: Vec<(usize, f64, Option<String>)>,
    /// Indices into [`SweepData::runs`].
    pub runs: Vec<usize>,
    /// The nominal model of this assembly.
    pub nominal_model: Model,
}

/// One folder of runs.
#[derive(Debug, Clone)]
pub struct Folder {
    /// The folder.
    pub dir: PathBuf,
    /// Short name for tables (`2dof`, or `clean-2dof` where names clash).
    pub short: String,
    /// Title, e.g. "2-DOF (data/2dof)".
    pub title: String,
    /// How its runs are read.
    pub experiment: Experiment,
    /// Index into [`SweepData::params`].
    pub params: usize,
    /// Its runs, grouped by assembly.
    pub groups: Vec<LockGroup>,
    /// Runs that could not be read or prepared, with the reason.
    pub failures: Vec<(PathBuf, String)>,
}

/// One run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Index into [`SweepData::folders`].
    pub folder: usize,
    /// Index into the folder's groups.
    pub group: usize,
    /// `folder/run`, e.g. `2dof/run01`.
    pub label: String,
    /// The recording.
    pub recording: Recording,
    /// The chapter-4 analysis, parameter-independent part.
    pub accel: PreparedRun,
    /// The alternate analysis with the torque law held fixed, when the
    /// position level runs.
    pub position: Option<PositionRun>,
}

/// Everything a sweep reads.
#[derive(Debug, Clone)]
pub struct SweepData {
    /// The parameter files, one per distinct file.
    pub params: Vec<ParamsSource>,
    /// The folders.
    pub folders: Vec<Folder>,
    /// Every run, folder by folder.
    pub runs: Vec<Run>,
    /// The chapter-4 options.
    pub analysis: AnalysisOptions,
    /// Folders left out because they could not be used (missing, no runs,
    /// an experiment that does not fit its vehicle), with why.
    pub skipped_folders: Vec<(PathBuf, String)>,
}

/// The model of `params` with `locks` (as [`crate::analysis::run_model`] builds it).
pub fn build_model(params: &Params, locks: &[(usize, f64, Option<String>)]) -> Result<Model, ModelError> {
    let assembly = Assembly {
        locks: locks.iter().map(|&(joint, angle, _)| Lock { joint, angle }).collect(),
        braces: locks.iter().filter_map(|(_, _, b)| b.clone()).collect(),
    };
    Model::new(params, &assembly)
}

/// Output names for folders: the last component, or the last two joined by
/// `-` where two folders share a last component.
pub fn short_names(dirs: &[PathBuf]) -> Vec<String> {
    let last = |p: &PathBuf| {
        p.file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "runs".into())
    };
    dirs.iter()
        .map(|d| {
            if dirs.iter().filter(|o| last(o) == last(d)).count() > 1 {
                match d.parent().and_then(|q| q.file_name()) {
                    Some(pp) => format!("{}-{}", pp.to_string_lossy(), last(d)),
                    None => last(d),
                }
            } else {
                last(d)
            }
        })
        .collect()
}

fn same_locks(a: &[(usize, f64, Option<String>)], b: &[(usize, f64, Option<String>)]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.0 == y.0 && x.1.to_bits() == y.1.to_bits() && x.2 == y.2)
}

/// The folders that can be used (their experiment resolves, their vehicle
/// loads and they hold runs), and those left out with why; with `strict`
/// the first that cannot be used ends the sweep.
#[allow(clippy::type_complexity)]
fn usable_folders(
    dirs: &[PathBuf],
    overrides: &ExperimentOverrides,
    default_params: &Path,
    strict: bool,
) -> anyhow::Result<(Vec<PathBuf>, Vec<(PathBuf, String)>)> {
    let mut skipped_folders = Vec::new();
    let mut usable = Vec::new();
    for dir in dirs {
        let check = resolve(dir, overrides, default_params)
            .map_err(anyhow::Error::from)
            .and_then(|e| {
                e.load_params(dir)?;
                list_runs_for(dir, &e.columns).map(|_| ()).map_err(anyhow::Error::from)
            });
        match check {
            Ok(()) => usable.push(dir.clone()),
            Err(e) if strict => return Err(e),
            Err(e) => skipped_folders.push((dir.clone(), format!("{e:#}"))),
        }
    }
    if usable.is_empty() {
        bail!(
            "no folder could be used:\n  {}",
            skipped_folders
                .iter()
                .map(|(_, e)| e.as_str())
                .collect::<Vec<_>>()
                .join("\n  ")
        );
    }
    Ok((usable, skipped_folders))
}

/// The index in `params` of the folder's vehicle file, read and added the
/// first time a folder names it (files compared by their canonical path).
fn params_index(params: &mut Vec<ParamsSource>, experiment: &Experiment, dir: &Path) -> anyhow::Result<usize> {
    let canon = std::fs::canonicalize(&experiment.params_path).unwrap_or_else(|_| experiment.params_path.clone());
    if let Some(i) = params
        .iter()
        .position(|p| std::fs::canonicalize(&p.path).unwrap_or_else(|_| p.path.clone()) == canon)
    {
        return Ok(i);
    }
    let path = experiment.params_path.clone();
    let text = crate::bundled::read_to_string(&path).with_context(|| {
        format!(
            "{}: cannot read the vehicle parameters {}",
            dir.display(),
            path.display()
        )
    })?;
    let nominal = Params::from_str(&text, &path)
        .with_context(|| format!("{}: cannot load the vehicle parameters", dir.display()))?;
    let table: toml::Table = text
        .parse()
        .with_context(|| format!("{}: cannot parse {}", dir.display(), path.display()))?;
    params.push(ParamsSource {
        path,
        text,
        table,
        nominal,
    });
    Ok(params.len() - 1)
}

/// One run read, repaired and prepared for the acceleration level.
type Prepared = (Recording, Vec<(usize, f64, Option<String>)>, Model, PreparedRun);

/// Read run `p` of folder `dir`, take out its physically impossible
/// samples, check it against the experiment, build its model (with the
/// run's lock angles) and prepare it; the error names the run.
fn prepare_run(
    dir: &Path,
    p: &Path,
    experiment: &Experiment,
    nominal: &Params,
    analysis: &AnalysisOptions,
) -> Result<Prepared, String> {
    let mut rec = read_run_in(dir, p, &experiment.columns).map_err(|e| e.to_string())?;
    // Physically impossible samples are taken out first.
    crate::recording::glitch::repair_channels(&mut rec, nominal, &experiment.columns).map_err(|e| e.to_string())?;
    experiment
        .check_run(&rec)
        .map_err(|e| crate::recording::run_error(p, e))?;
    let locks = experiment.lock_angles(&rec);
    let model = build_model(nominal, &locks).map_err(|e| crate::recording::run_error(p, e))?;
    crate::recording::glitch::repair_pose(&mut rec, &model, nominal, &experiment.columns).map_err(|e| e.to_string())?;
    let short_locks: Vec<(usize, f64)> = locks.iter().map(|l| (l.0, l.1)).collect();
    let prepared = PreparedRun::new(&model, &short_locks, &experiment.thrusters, &rec, analysis)
        .map_err(|e| crate::recording::run_error(p, e))?;
    Ok((rec, locks, model, prepared))
}

/// The index of the group of runs with these locks, added when new.
fn group_of(groups: &mut Vec<LockGroup>, locks: Vec<(usize, f64, Option<String>)>, model: Model) -> usize {
    match groups.iter().position(|g| same_locks(&g.locks, &locks)) {
        Some(g) => g,
        None => {
            groups.push(LockGroup {
                locks,
                runs: Vec::new(),
                nominal_model: model,
            });
            groups.len() - 1
        }
    }
}

/// Read and prepare the folders `dirs` for the acceleration level.
/// `progress` is called once per run read.
pub fn load(
    dirs: &[PathBuf],
    overrides: &ExperimentOverrides,
    default_params: &Path,
    analysis: &AnalysisOptions,
    strict: bool,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<SweepData> {
    if dirs.is_empty() {
        bail!("no folder of runs given");
    }
    // A folder that cannot be used at all is reported and left out (the
    // others are still compared); with --strict it ends the sweep.
    let (usable, skipped_folders) = usable_folders(dirs, overrides, default_params, strict)?;
    let dirs = &usable[..];
    let mut params: Vec<ParamsSource> = Vec::new();
    let mut folders = Vec::new();
    let mut runs: Vec<Run> = Vec::new();
    let shorts = short_names(dirs);
    for (dir, short) in dirs.iter().zip(shorts) {
        let mut experiment = resolve(dir, overrides, default_params)?;
        // The experiment must fit its vehicle (thrusters, locks, braces).
        experiment.load_params(dir)?;
        let pidx = params_index(&mut params, &experiment, dir)?;
        let nominal = &params[pidx].nominal;
        let (paths, copies) = crate::recording::folder::distinct_runs(&list_runs_for(dir, &experiment.columns)?);
        let read: Vec<(PathBuf, Result<Prepared, String>)> = paths
            .par_iter()
            .map(|p| {
                let r = prepare_run(dir, p, &experiment, nominal, analysis);
                progress();
                (p.clone(), r)
            })
            .collect();
        let mut failures = copies;
        let mut groups: Vec<LockGroup> = Vec::new();
        let fidx = folders.len();
        for (p, r) in read {
            match r {
                Ok((rec, locks, model, prepared)) => {
                    let g = group_of(&mut groups, locks, model);
                    groups[g].runs.push(runs.len());
                    experiment.glitches.extend(rec.glitches.iter().cloned());
                    runs.push(Run {
                        folder: fidx,
                        group: g,
                        label: format!("{short}/{}", rec.name),
                        recording: rec,
                        accel: prepared,
                        position: None,
                    });
                }
                Err(e) => failures.push((p, e)),
            }
        }
        let good: usize = groups.iter().map(|g| g.runs.len()).sum();
        crate::recording::check_run_failures(dir, &failures, good, strict, "read")?;
        folders.push(Folder {
            dir: dir.clone(),
            short,
            title: format!("{} ({})", experiment_label(&experiment), dir.display()),
            experiment,
            params: pidx,
            groups,
            failures,
        });
    }
    Ok(SweepData {
        params,
        folders,
        runs,
        analysis: *analysis,
        skipped_folders,
    })
}

impl SweepData {
    /// Prepare the position level: per run, the initial state and the
    /// torque law under the nominal parameters (for `fitted`, PD gains
    /// fitted to the run, which takes about 0.1 s a run), in parallel. A run
    /// that cannot be prepared is reported and gets no position level.
    /// `progress` is called once per run.
    pub fn prepare_position(
        &mut self,
        torque: Choice,
        options: &IntegrateOptions,
        progress: &(dyn Fn() + Sync),
    ) -> Vec<(String, String)> {
        let folders = &self.folders;
        let prepared: Vec<Result<PositionRun, String>> = self
            .runs
            .par_iter()
            .map(|r| {
                let f = &folders[r.folder];
                let model = &f.groups[r.group].nominal_model;
                let out = PositionRun::new(model, &f.experiment.thrusters, &r.recording, torque, options)
                    .map_err(|e| format!("{e:#}"));
                progress();
                out
            })
            .collect();
        let mut failures = Vec::new();
        for (r, p) in self.runs.iter_mut().zip(prepared) {
            match p {
                Ok(p) => r.position = Some(p),
                Err(e) => failures.push((r.label.clone(), e)),
            }
        }
        failures
    }

    /// Total number of runs.
    pub fn n_runs(&self) -> usize {
        self.runs.len()
    }
}
