//! A folder of runs: resolve the experiment, read every run, analyse them in
//! parallel. A bad run is reported and skipped (or refused with `strict`).

use super::stats::{ChannelStats, run_stats};
use super::{AnalysisOptions, RunAnalysis, analyze_run, run_model};
use crate::params::Params;
use crate::recording::{Experiment, ExperimentKind, ExperimentOverrides, list_runs_for, read_run_in, resolve};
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
    let experiment = resolve(dir, overrides, default_params)?;
    let params = experiment.load_params(dir)?;
    let paths = list_runs_for(dir, &experiment.columns)?;
    let results: Vec<(PathBuf, Result<RunAnalysis, String>)> = paths
        .par_iter()
        .map(|p| {
            let r = (|| -> Result<RunAnalysis, String> {
                let rec = read_run_in(dir, p, &experiment.columns).map_err(|e| e.to_string())?;
                let (model, locks) =
                    run_model(&params, &experiment, &rec).map_err(|e| crate::recording::run_error(p, e))?;
                analyze_run(&model, &locks, &experiment.thrusters, &rec, options)
                    .map_err(|e| crate::recording::run_error(p, e))
            })();
            progress();
            (p.clone(), r)
        })
        .collect();
    let mut runs = Vec::new();
    let mut failures = Vec::new();
    for (p, r) in results {
        match r {
            Ok(a) => runs.push(a),
            Err(e) => failures.push((p, e)),
        }
    }
    crate::recording::check_run_failures(dir, &failures, runs.len(), strict, "analysed")?;
    let stats = runs.iter().flat_map(run_stats).collect();
    Ok(FolderAnalysis {
        dir: dir.to_path_buf(),
        experiment,
        params,
        options: *options,
        runs,
        stats,
        failures,
    })
}
