//! Batch comparison of parameter variants across folders of runs (issue 7).
//!
//! A lab never knows its parameters exactly; the thesis itself carries two
//! total masses, masses that do not give its μᵢ, an estimated base inertia
//! and two sets of joint offsets. A sweep scores every variant of the
//! parameters on every run, at two levels, and ranks them:
//!
//! * **acceleration level** (chapter 4, [`crate::analysis`]): per run and
//!   channel (⁰ẍ_cm, ⁰ÿ_cm, θ̈, q̈ⱼ), the RMS difference between the observed
//!   and the calculated accelerations, ü = H⁺⁻¹([0; τ] + J_S⁺ᵀ[f; n] − C⁺),
//!   and their correlation and slope, with the analysis's default options.
//!   The differencing of encoders and gyro and the filtered observed angular
//!   channels are computed once per run ([`crate::analysis::prepared`]);
//!   per variant only the model per sample (H⁺, C⁺, the forward dynamics and
//!   the IMU's ⁰ρ̈ for the observed CM channel) and the filter are redone,
//!   all of a run's samples at once through the batched model ([`accel`],
//!   [`crate::model::batch`]; [`Engine::Scalar`] keeps the sample-by-sample
//!   path, the reference it is tested against);
//! * **position level** (§4.6, [`position`]): the equations of motion
//!   integrated from line 101 with the torque law held fixed (fitted once per
//!   run under the nominal parameters), scored by the RMS errors of the base
//!   position, the attitude and the joint angles (the joint angles only when
//!   the torque law was not fitted to them; see [`position`]).
//!
//! # The score
//!
//! For variant v, run r and channel c, the ratio
//! ρ_vrc = e_vrc / e_0rc of the variant's RMS error to the nominal's (the
//! RMS difference at the acceleration level, the RMS position error at the
//! position level). Per run, the level's score is the mean of ρ over the
//! run's scored channels, A_vr and P_vr; the run's score is
//! S_vr = (1 − w) A_vr + w P_vr, with w the position weight (0.5 by default)
//! when both levels run, and the level that ran otherwise. The variant's
//! score is the mean over runs, S_v = mean_r S_vr: every run counts equally,
//! and within a run every channel does. The nominal scores exactly 1;
//! S_v = 0.9 means residuals 10 % smaller on average. Lower is better, and
//! variants are ranked by S_v (ties by file order). A channel whose nominal
//! error is zero or undefined is left out for every variant; a variant whose
//! model cannot be built, or whose integration fails, on any run scores +∞.
//!
//! How much better the winner is than another variant is the paired
//! difference of the run scores, mean_r(S_wr − S_xr) with its standard error
//! over the runs, and the number of runs on which the winner is better.
//!
//! # Reuse
//!
//! A variant's model is rebuilt only when the variant changes it: when the
//! overrides leave the parameter file as it is, or give a model whose
//! dynamics (masses, inertias, barycentric vectors, dyadic coefficients,
//! joint offsets, IMU point, base origin, the experiment's thrusters and the
//! torque constants) equal the nominal's for a run's assembly (a brace mass
//! on a folder without the brace), the nominal's results are reused for
//! those runs without evaluating anything.
//!
//! # Determinism
//!
//! Monte Carlo draws come from per-draw generators; variants are evaluated
//! in parallel with rayon but collected in order, and every sum is taken in
//! a fixed order, so results do not depend on the number of threads.

pub mod accel;
pub mod data;
pub mod output;
pub mod position;
pub mod score;
pub mod variants;

use crate::analysis::prepared::{Fit, Scratch};
use crate::integrate::IntegrateOptions;
use crate::integrate::folder::Choice;
use crate::model::Model;
use crate::params::{Params, ParamsError};
use accel::AccelScratch;
use data::{SweepData, build_model};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use variants::{Variant, VariantSet};

/// Errors of a sweep's variants file and of its variants' overrides.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The variants file could not be read.
    #[error("{path}: cannot read the variants file: {error}")]
    Io {
        /// The variants file.
        path: PathBuf,
        /// The underlying error (in the message, not chained, so that it is
        /// printed once).
        error: std::io::Error,
    },
    /// TOML syntax error, unknown field, missing field or wrong type in the
    /// variants file (the parser's message carries the line and key).
    #[error("{path}: {message}")]
    Syntax {
        /// The variants file.
        path: PathBuf,
        /// Parser message.
        message: String,
    },
    /// An entry of the variants file is malformed.
    #[error("{path}: {entry}: `{key}`: {message}")]
    Entry {
        /// The variants file.
        path: PathBuf,
        /// The entry, e.g. `grid "base inertia"` or `monte_carlo.param[1]`.
        entry: String,
        /// The offending key or field.
        key: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A variant's overrides do not give a valid parameter file.
    #[error("{path}: {entry}: `{key}`: {message} (overriding {params})")]
    Override {
        /// The variants file.
        path: PathBuf,
        /// The variant, e.g. `variant "brace heavier (1.0 kg)"`.
        entry: String,
        /// The override key at fault.
        key: String,
        /// The parameter file being overridden.
        params: PathBuf,
        /// What is wrong and what was expected.
        message: String,
    },
}

/// Which levels a sweep scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// Both when there are at most 500 variants (`AUTO_POSITION_LIMIT`), else the acceleration level only.
    Auto,
    /// The chapter-4 acceleration fit only.
    Accel,
    /// The integrated-position fit only.
    Position,
    /// Both levels.
    Both,
}

/// Largest sweep for which `--level auto` includes the position level
/// (about 15 ms of integration per variant for 30 runs).
pub const AUTO_POSITION_LIMIT: usize = 500;

impl Level {
    /// The levels that run for `n_variants` variants: (acceleration, position).
    pub fn resolve(self, n_variants: usize) -> (bool, bool) {
        match self {
            Level::Auto => (true, n_variants <= AUTO_POSITION_LIMIT),
            Level::Accel => (true, false),
            Level::Position => (false, true),
            Level::Both => (true, true),
        }
    }
}

/// Settings of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepOptions {
    /// Score the acceleration level.
    pub accel: bool,
    /// Score the position level.
    pub position: bool,
    /// Torque law of the position level (fixed across variants).
    pub torque: Choice,
    /// Weight w of the position level in the score when both run.
    pub position_weight: f64,
    /// Integration settings of the position level.
    pub integrate: IntegrateOptions,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            accel: true,
            position: true,
            torque: Choice::Fitted,
            position_weight: 0.5,
            integrate: IntegrateOptions::default(),
        }
    }
}

/// The parameters of every variant for every parameter file of the data:
/// `params[v][p]`, `None` where the overrides leave file p as it is.
#[derive(Debug, Clone)]
pub struct VariantParams {
    /// Per variant, per parameter file.
    pub params: Vec<Vec<Option<Params>>>,
}

fn override_error(set: &VariantSet, v: &Variant, params: &std::path::Path, e: ParamsError) -> SweepError {
    let keys = || {
        v.overrides
            .iter()
            .map(|(k, _)| k.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (key, message) = match e {
        ParamsError::Override { key, message, .. } => (key, message),
        ParamsError::Invalid {
            key, value, expected, ..
        } => (key.clone(), format!("gives `{key}` = {value}: {expected}")),
        ParamsError::Syntax { message, .. } => (keys(), message),
        ParamsError::Io { source, .. } => (keys(), source.to_string()),
    };
    let entry = match v.group {
        variants::Group::Named => format!("variant \"{}\"", v.name),
        variants::Group::Grid(g) => format!("grid \"{}\", point \"{}\"", set.grids[g].name, v.name),
        variants::Group::MonteCarlo => format!("monte_carlo draw \"{}\"", v.name),
    };
    SweepError::Override {
        path: set.path.clone(),
        entry,
        key,
        params: params.to_path_buf(),
        message,
    }
}

/// Apply every variant's overrides to every parameter file of `data`
/// through [`crate::params::apply_override`] and validate the result as a
/// parameter file is validated. The first failure, in variant order, is
/// returned: it names the variants file, the variant, the key and the
/// problem. In parallel; `progress` is called once per variant.
pub fn validate(set: &VariantSet, data: &SweepData, progress: &(dyn Fn() + Sync)) -> Result<VariantParams, SweepError> {
    let results: Vec<Result<Vec<Option<Params>>, SweepError>> = set
        .variants
        .par_iter()
        .map(|v| {
            let out = data
                .params
                .iter()
                .map(|src| {
                    if v.overrides.is_empty() {
                        return Ok(None);
                    }
                    let mut table = src.table.clone();
                    for (key, value) in &v.overrides {
                        crate::params::apply_override(&mut table, key, value.clone()).map_err(|message| {
                            override_error(
                                set,
                                v,
                                &src.path,
                                ParamsError::Override {
                                    path: src.path.clone(),
                                    key: key.clone(),
                                    message,
                                },
                            )
                        })?;
                    }
                    let p = from_table_fast(table, &src.path).map_err(|e| override_error(set, v, &src.path, e))?;
                    Ok(if p.file == src.nominal.file { None } else { Some(p) })
                })
                .collect();
            progress();
            out
        })
        .collect();
    let mut params = Vec::with_capacity(results.len());
    for r in results {
        params.push(r?);
    }
    Ok(VariantParams { params })
}

/// [`Params::from_table`] without its detour through text: the table is
/// deserialized as a value and validated; only when that fails is it
/// handed to `from_table`, whose re-parse gives the error its key path.
/// The same parameters either way (a table's numbers round-trip exactly
/// through TOML text), about three times faster, which matters at 10⁵
/// variants.
fn from_table_fast(table: toml::Table, path: &std::path::Path) -> Result<Params, ParamsError> {
    let fast = toml::Value::Table(table.clone())
        .try_into::<crate::params::ParamsFile>()
        .ok()
        .map(|file| Params {
            source: path.to_path_buf(),
            file,
        })
        .filter(|p| p.revalidate().is_ok());
    match fast {
        Some(p) => Ok(p),
        None => Params::from_table(table, path),
    }
}

/// True when two models of the same assembly have the same dynamics for a
/// run with `thrusters`: every quantity the acceleration and position
/// levels read.
pub fn same_dynamics(a: &Model, b: &Model, thrusters: &[u32]) -> bool {
    a.nb == b.nb
        && a.mass == b.mass
        && a.inertia == b.inertia
        && a.total_mass == b.total_mass
        && a.vstar == b.vstar
        && a.d_diag == b.d_diag
        && a.alpha == b.alpha
        && a.beta == b.beta
        && a.offset == b.offset
        && a.free_joints() == b.free_joints()
        && a.imu() == b.imu()
        && a.base_origin() == b.base_origin()
        && a.drives().len() == b.drives().len()
        && a.drives()
            .iter()
            .zip(b.drives())
            .all(|(x, y)| x.torque_constant == y.torque_constant)
        && thrusters.iter().all(|id| a.thruster(*id) == b.thruster(*id))
}

/// The results of one variant on every run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantResult {
    /// Acceleration level, every run's channels one after another
    /// (offsets in [`Layout::accel`]); empty when the level did not run.
    pub accel: Vec<Fit>,
    /// Position level RMS errors, every run's channels one after another
    /// (offsets in [`Layout::position`]); empty when the level did not run.
    pub position: Vec<f64>,
    /// Runs whose results were the nominal's, reused without evaluation.
    pub reused: usize,
    /// Runs evaluated.
    pub evaluated: usize,
    /// Problems (a model that cannot be built, an integration that failed).
    pub failures: Vec<String>,
}

/// Where each run's channels sit in a [`VariantResult`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Layout {
    /// Acceleration level: (offset, channel count) per run.
    pub accel: Vec<(usize, usize)>,
    /// Position level: (offset, channel count) per run (count 0 for a run without it).
    pub position: Vec<(usize, usize)>,
}

impl Layout {
    fn new(data: &SweepData, opts: &SweepOptions) -> Layout {
        let mut accel = Vec::new();
        let mut position = Vec::new();
        let (mut a, mut p) = (0, 0);
        for r in &data.runs {
            let na = if opts.accel { r.accel.n_channels() } else { 0 };
            accel.push((a, na));
            a += na;
            let np = match (&r.position, opts.position) {
                (Some(pr), true) => pr.channels.len(),
                _ => 0,
            };
            position.push((p, np));
            p += np;
        }
        Layout { accel, position }
    }

    fn sizes(&self) -> (usize, usize) {
        let a = self.accel.last().map(|(o, n)| o + n).unwrap_or(0);
        let p = self.position.last().map(|(o, n)| o + n).unwrap_or(0);
        (a, p)
    }
}

/// A whole sweep's raw results.
#[derive(Debug, Clone)]
pub struct SweepResults {
    /// The settings.
    pub options: SweepOptions,
    /// Where each run's channels sit.
    pub layout: Layout,
    /// One per variant, in the order of the variant set.
    pub variants: Vec<VariantResult>,
}

fn evaluate_variant(
    vp: &[Option<Params>],
    data: &SweepData,
    layout: &Layout,
    nominal: Option<&VariantResult>,
    scratch: &mut EvalScratch,
    parallel_runs: bool,
    engine: Engine,
) -> VariantResult {
    let (na, np) = layout.sizes();
    let mut res = VariantResult {
        accel: vec![Fit::NAN; na],
        position: vec![f64::NAN; np],
        reused: 0,
        evaluated: 0,
        failures: Vec::new(),
    };
    let reuse = |res: &mut VariantResult, nom: &VariantResult, runs: &[usize]| {
        for &r in runs {
            let (o, n) = layout.accel[r];
            res.accel[o..o + n].copy_from_slice(&nom.accel[o..o + n]);
            let (o, n) = layout.position[r];
            res.position[o..o + n].copy_from_slice(&nom.position[o..o + n]);
            res.reused += 1;
        }
    };
    for folder in &data.folders {
        let pv = vp.get(folder.params).and_then(|p| p.as_ref());
        for group in &folder.groups {
            let built;
            let model: &Model = match (pv, nominal) {
                (None, Some(nom)) => {
                    reuse(&mut res, nom, &group.runs);
                    continue;
                }
                (None, None) => &group.nominal_model,
                (Some(p), _) => match build_model(p, &group.locks) {
                    Ok(m) => {
                        if let Some(nom) = nominal
                            && same_dynamics(&m, &group.nominal_model, &folder.experiment.thrusters)
                        {
                            reuse(&mut res, nom, &group.runs);
                            continue;
                        }
                        built = m;
                        &built
                    }
                    Err(e) => {
                        res.failures
                            .push(format!("{}: the model cannot be built: {e}", folder.dir.display()));
                        continue;
                    }
                },
            };
            // The batched model of this assembly (the runs of a group share
            // the experiment's thrusters and the options).
            let batch = match (engine, group.runs.first()) {
                (Engine::Batch, Some(&r)) => accel::batch_model(model, &data.runs[r].accel),
                _ => None,
            };
            // One run: (acceleration fits, position errors), each possibly failed.
            type RunOut = (Option<Result<Vec<Fit>, String>>, Option<Result<Vec<f64>, String>>);
            let one = |scratch: &mut EvalScratch, r: usize| -> RunOut {
                let run = &data.runs[r];
                let a = (layout.accel[r].1 > 0).then(|| {
                    match &batch {
                        Some(b) => accel::fits(&run.accel, model, b, &mut scratch.batch),
                        None => run.accel.fits(model, &mut scratch.scalar),
                    }
                    .map_err(|e| e.to_string())
                });
                let p = match (&run.position, layout.position[r].1 > 0) {
                    (Some(pr), true) => Some(pr.errors(model, &run.recording)),
                    _ => None,
                };
                (a, p)
            };
            let outs: Vec<RunOut> = if parallel_runs {
                group
                    .runs
                    .par_iter()
                    .map_init(EvalScratch::default, |s, &r| one(s, r))
                    .collect()
            } else {
                group.runs.iter().map(|&r| one(scratch, r)).collect()
            };
            for (&r, (a, p)) in group.runs.iter().zip(outs) {
                let label = &data.runs[r].label;
                res.evaluated += 1;
                let (o, n) = layout.accel[r];
                match a {
                    Some(Ok(f)) => res.accel[o..o + n].copy_from_slice(&f),
                    Some(Err(e)) => res.failures.push(format!("{label}: {e}")),
                    None => {}
                }
                let (o, n) = layout.position[r];
                match p {
                    Some(Ok(e)) => res.position[o..o + n].copy_from_slice(&e),
                    Some(Err(e)) => res.failures.push(format!("{label}: {e}")),
                    None => {}
                }
            }
        }
    }
    res
}

/// How the acceleration level evaluates the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// The batched model ([`crate::model::batch`]) for chains of up to three
    /// joints, the scalar path for longer ones (the default).
    Batch,
    /// The scalar [`crate::model::Workspace`], sample by sample (the reference).
    Scalar,
}

/// Per-thread buffers of both engines.
#[derive(Debug, Default)]
struct EvalScratch {
    scalar: Scratch,
    batch: AccelScratch,
}

/// Evaluate every variant on every run, in parallel (rayon's current pool):
/// across variants, and also across the runs of each variant when there
/// are fewer than 8 variants per thread (and always for the nominal, which
/// is evaluated first because the others reuse it). Results are collected
/// in order, so they do not depend on the number of threads. `progress` is
/// called once per variant. The acceleration level goes through the
/// batched model ([`Engine::Batch`]).
pub fn run(
    set: &VariantSet,
    params: &VariantParams,
    data: &SweepData,
    opts: &SweepOptions,
    progress: &(dyn Fn() + Sync),
) -> SweepResults {
    run_with(set, params, data, opts, Engine::Batch, progress)
}

/// [`run`] with the model evaluated by `engine`.
pub fn run_with(
    set: &VariantSet,
    params: &VariantParams,
    data: &SweepData,
    opts: &SweepOptions,
    engine: Engine,
    progress: &(dyn Fn() + Sync),
) -> SweepResults {
    let layout = Layout::new(data, opts);
    let mut scratch = EvalScratch::default();
    // Few variants: spread the runs of each variant over the threads too.
    let parallel_runs = set.variants.len() < 8 * rayon::current_num_threads();
    let nominal = evaluate_variant(
        &params.params[set.nominal],
        data,
        &layout,
        None,
        &mut scratch,
        true,
        engine,
    );
    progress();
    let variants: Vec<VariantResult> = set
        .variants
        .par_iter()
        .map_init(EvalScratch::default, |scratch, v| {
            if v.index == set.nominal {
                return nominal.clone();
            }
            let r = evaluate_variant(
                &params.params[v.index],
                data,
                &layout,
                Some(&nominal),
                scratch,
                parallel_runs,
                engine,
            );
            progress();
            r
        })
        .collect();
    SweepResults {
        options: *opts,
        layout,
        variants,
    }
}
