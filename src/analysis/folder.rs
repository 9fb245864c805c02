//! A folder of runs: resolve the experiment, read every run, analyse them in
//! parallel. A bad run is reported and skipped (or refused with `strict`).
//! A run that records no motor current but a commanded base wrench (SPOT)
//! gets the thrust check of [`crate::thrusters::measure`] instead of failing.

use super::stats::{ChannelStats, run_stats};
use super::{AnalysisError, AnalysisOptions, RunAnalysis, analyze_run, run_model_repaired};
use crate::params::Params;
use crate::recording::{Experiment, ExperimentKind, ExperimentOverrides, list_runs_for, read_run_in, resolve};
use crate::thrusters::measure::{FolderThrust, RunThrust, ThrustOptions, analyze_run_thrust};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The analysis of a folder.
#[derive(Debug, Clone)]
pub struct FolderAnalysis {
    /// The folder.
    pub dir: PathBuf,
    /// How its runs were read.
    pub experiment: Experiment,
    /// The vehicle.
    pub params: Params,
    /// The options used.
    pub options: AnalysisOptions,
    /// Analysed runs, in file order.
    pub runs: Vec<RunAnalysis>,
    /// Statistics of every run and channel.
    pub stats: Vec<ChannelStats>,
    /// Runs that could not be read or analysed, with the reason.
    pub failures: Vec<(PathBuf, String)>,
    /// The thrust check of the runs without currents but with a commanded
    /// base wrench (None when there is no such run).
    pub thrust: Option<FolderThrust>,
}

impl FolderAnalysis {
    /// A title for tables and figures, e.g. "2-DOF (data/2dof)".
    pub fn title(&self) -> String {
        format!("{} ({})", experiment_label(&self.experiment), self.dir.display())
    }
}

/// "1-DOF", "2-DOF", "2-DOF with thruster actuation", or "custom".
pub fn experiment_label(e: &Experiment) -> String {
    match e.kind {
        ExperimentKind::OneDof => "1-DOF".into(),
        ExperimentKind::TwoDof => "2-DOF".into(),
        ExperimentKind::Thruster => "2-DOF with thruster actuation".into(),
        ExperimentKind::Custom => "custom experiment".into(),
    }
}

/// Resolve, read and analyse a folder. `progress` is called once per run.
pub fn analyze_folder(
    dir: &Path,
    overrides: &ExperimentOverrides,
    default_params: &Path,
    options: &AnalysisOptions,
    strict: bool,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<FolderAnalysis> {
    let mut experiment = resolve(dir, overrides, default_params)?;
    let params = experiment.load_params(dir)?;
    let (paths, copies) = crate::recording::folder::distinct_runs(&list_runs_for(dir, &experiment.columns)?);
    let thrust_options = ThrustOptions::default();
    type Read = (Outcome, Vec<crate::recording::glitch::Glitch>);
    let results: Vec<(PathBuf, Result<Read, String>)> = paths
        .par_iter()
        .map(|p| {
            let r = (|| -> Result<Read, String> {
                let mut rec = read_run_in(dir, p, &experiment.columns).map_err(|e| e.to_string())?;
                let (model, locks) = run_model_repaired(&params, &experiment, &mut rec)?;
                let glitches = std::mem::take(&mut rec.glitches);
                match analyze_run(&model, &locks, &experiment.thrusters, &rec, options) {
                    Ok(a) => Ok((Outcome::Chapter4(Box::new(a)), glitches)),
                    // No current, but the commanded thrust: the thrust check.
                    Err(AnalysisError::NoCurrent { .. }) if rec.wrench.is_some() => Ok((
                        Outcome::Thrust(Box::new(analyze_run_thrust(&model, &rec, &thrust_options))),
                        glitches,
                    )),
                    Err(e) => Err(crate::recording::run_error(p, e)),
                }
            })();
            progress();
            (p.clone(), r)
        })
        .collect();
    let mut runs = Vec::new();
    let mut thrust_runs = Vec::new();
    let mut failures = copies;
    for (p, r) in results {
        match r {
            Ok((Outcome::Chapter4(a), g)) => {
                runs.push(*a);
                experiment.glitches.extend(g);
            }
            Ok((Outcome::Thrust(t), g)) => {
                thrust_runs.push(*t);
                experiment.glitches.extend(g);
            }
            Err(e) => failures.push((p, e)),
        }
    }
    crate::recording::check_run_failures(dir, &failures, runs.len() + thrust_runs.len(), strict, "analysed")?;
    let stats = runs.iter().flat_map(run_stats).collect();
    let thrust = (!thrust_runs.is_empty()).then(|| FolderThrust::new(thrust_runs, &thrust_options));
    Ok(FolderAnalysis {
        dir: dir.to_path_buf(),
        experiment,
        params,
        options: *options,
        runs,
        stats,
        failures,
        thrust,
    })
}

/// What came of one run.
enum Outcome {
    /// The chapter-4 analysis.
    Chapter4(Box<RunAnalysis>),
    /// The thrust check (no current, a commanded base wrench).
    Thrust(Box<RunThrust>),
}
