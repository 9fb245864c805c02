//! Finding the missing physics.
//!
//! When the model and the recordings disagree, spacearm locates the
//! mismatch, names the effect from the vocabulary of conventions.md, fits
//! its parameters and shows the fit improve on runs it did not fit.
//!
//! 1. **Equations that do not amplify noise** ([`rows`]): Lagrange's
//!    equations in momentum form over 0.1-s windows (no q̈), the
//!    accelerometer integrated once, the CM position from vision and the
//!    attitude from vision against the integrated gyro. Every effect of the
//!    dictionary ([`candidates`]) adds columns linear in its parameters.
//! 2. **Evidence** ([`select`]): forward selection by the drop in χ²
//!    (beyond an information-criterion penalty), physical sign constraints,
//!    significance, and leave-one-run-out cross-validation. Two effects are
//!    not linear and are chosen by comparing whole fits: an encoder delay
//!    (0–4 lines) and clipped current readings (a plateau below the
//!    controller's limit).
//! 3. **Noise**: each row group's noise level is re-estimated from the
//!    residuals of the chosen model, so that significance is measured
//!    against the noise the data shows.
//! 4. **Output error** ([`refine`], opt-in): the motion effects refitted by
//!    integrating the augmented model against the recorded positions,
//!    adopted only if it predicts held-out runs clearly better.

pub use crate::stats::linfit;
// The stages, in the pipeline's order; a stage uses only the stages above
// it (tests/suite/house.rs checks it).
pub mod augment;
pub mod candidates;
pub mod characterise;
pub mod checks;
pub mod evidence;
pub mod identify;
pub mod refine;
pub mod report;
pub mod rows;
pub mod select;

use crate::effects::Effect;
use crate::model::Model;
use crate::recording::Recording;
use crate::signal::{Differencing, Stencil};
use augment::locate;
pub use checks::Check;
pub use evidence::{Ambiguous, Found};
pub use identify::{Identification, Inputs, identify};
use rows::RunSignals;
use select::Thresholds;
pub use select::hypothesis::Hypothesis;
use serde::Serialize;

/// Longest encoder delay tried (lines).
pub const MAX_DELAY: usize = 4;

/// The current readings' clip, as detected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clip {
    /// The plateau level (A): the middle of the band of clipped readings.
    pub i_max: f64,
    /// Readings at or above this magnitude (A) are taken as clipped: the
    /// plateau's band, a few ADC counts wide, because a saturated amplifier
    /// still shows the ADC's jitter.
    pub threshold: f64,
}

/// Signals of a run for the rows, with the encoders advanced by `delay`
/// lines (undoing an encoder lag). With a clip, a reading in the clip's
/// band is censored: the true current is only known to lie between the
/// band and what the drive can deliver, and the signals hold that
/// interval's middle with its half-width in `censor`.
pub fn signals(model: &Model, rec: &Recording, delay: usize, clip: Option<Clip>) -> RunSignals {
    let free = model.free_joints().to_vec();
    let len = rec.len().saturating_sub(delay);
    let cut = |v: &[f64]| v[..len].to_vec();
    let t: Vec<f64> = rec.realigned_time()[..len].to_vec();
    let q: Vec<Vec<f64>> = free
        .iter()
        .map(|&j| rec.q[j - 1][delay..delay + len].to_vec())
        .collect();
    let st = Stencil::new(&rec.t[..len], Differencing::Exact);
    let qd: Vec<Vec<f64>> = q.iter().map(|v| st.apply(v)).collect();
    let mut current: Vec<Vec<f64>> = free.iter().map(|&j| cut(&rec.current[j - 1])).collect();
    // A reading within one ADC step of the controller's current limit is the
    // limit: the drive saturates there, and the ADC's rounding would
    // otherwise bias every saturated torque by up to half a step, in the
    // direction of the current, which looks like friction.
    for (k, cur) in current.iter_mut().enumerate() {
        let lim = model.drives()[k].current_limit;
        let lsb = adc_step(cur);
        if lsb > 0.0 {
            for c in cur.iter_mut() {
                if (c.abs() - lim).abs() < lsb {
                    *c = c.signum() * lim;
                }
            }
        }
    }
    let mut imputed = vec![vec![false; len]; free.len()];
    let mut censor = vec![vec![0.0; len]; free.len()];
    if let Some(c) = clip {
        for (k, cur) in current.iter_mut().enumerate() {
            let d = &model.drives()[k];
            for i in 0..len {
                if cur[i].is_finite() && cur[i].abs() >= c.threshold {
                    let s = cur[i].signum();
                    let mut hi = d.current_limit;
                    if let (Some(is), Some(w0)) = (d.stall_current, d.no_load_speed)
                        && qd[k][i].is_finite()
                    {
                        hi = hi.min(is * (1.0 - s * qd[k][i] / w0));
                    }
                    let lo = c.threshold;
                    let hi = hi.max(lo);
                    cur[i] = s * 0.5 * (lo + hi);
                    censor[k][i] = 0.5 * (hi - lo);
                    imputed[k][i] = true;
                }
            }
        }
    }
    RunSignals {
        imputed,
        censor,
        v_cm: None,
        name: rec.name.clone(),
        align: rec.align,
        t,
        q,
        qd,
        gyro: cut(&rec.gyro_rate),
        current,
        thrust: cut(&rec.thrust),
        accel: [cut(&rec.accel_x), cut(&rec.accel_y)],
        base: [
            cut(&rec.base_x),
            cut(&rec.base_y),
            cut(&crate::math::unwrap_angles(&rec.theta)),
        ],
    }
}

/// The smallest non-zero step between readings (the ADC resolution).
/// A step counts above 1e-9 A (currents are logged with 1e-4 A or coarser
/// resolution); 0 when there is none.
pub(crate) fn adc_step(v: &[f64]) -> f64 {
    crate::stats::robust::smallest_step(v, false, |d, _| d > 1e-9)
        .0
        .unwrap_or(0.0)
}

/// ADC counts of the band searched for a clipped plateau.
pub const CLIP_BAND_COUNTS: f64 = 2.0;
/// Fewest readings in a plateau's band: a held level, not one spike (a
/// design bound; samples2's current_clip-2dof holds hundreds per run).
pub const CLIP_MIN_READINGS: usize = 6;
/// A plateau's band holds at least this many times the readings of the
/// band just below it: a pile-up, not the tail of a smooth distribution.
pub const CLIP_PILE_UP: usize = 2;
/// A plateau within this many ADC steps of the controller's limit is the
/// limit (the drive saturating), not a sensor's clip.
pub const CLIP_LIMIT_MARGIN_COUNTS: f64 = 3.0;
/// A plateau at or below this many ADC steps is the ADC's rest jitter.
pub const CLIP_MIN_COUNTS: f64 = 8.0;
/// The censoring threshold sits this many of the plateau's own σ below
/// it, and at least [`CLIP_THRESHOLD_COUNTS`] ADC steps: a reading above
/// is taken as clipped.
pub const CLIP_THRESHOLD_SIGMAS: f64 = 3.0;
/// See [`CLIP_THRESHOLD_SIGMAS`].
pub const CLIP_THRESHOLD_COUNTS: f64 = 1.5;

/// Clipped current readings: a pile-up of readings in a band a few ADC
/// counts wide at the largest magnitude, at least twice as dense as the
/// band just below it (a proposal only: the clip must then win as a whole
/// alternative, by likelihood and on held-out runs), clearly below the controller's current limit, and in at
/// least half the runs (a clip is a property of the sensor). The band's
/// width follows the jitter the readings show there.
pub fn detect_clip(model: &Model, recs: &[&Recording]) -> Option<Clip> {
    let mut levels = Vec::new();
    let mut spreads = Vec::new();
    let mut lsbs = Vec::new();
    let mut runs_with = 0;
    for rec in recs {
        let mut any = false;
        for (k, &j) in model.free_joints().iter().enumerate() {
            let cur: Vec<f64> = rec.current[j - 1]
                .iter()
                .map(|c| c.abs())
                .filter(|c| c.is_finite())
                .collect();
            let lsb = adc_step(&rec.current[j - 1]).max(1e-6);
            let m = cur.iter().fold(0.0f64, |a, b| a.max(*b));
            let band = CLIP_BAND_COUNTS * lsb;
            let top: Vec<f64> = cur.iter().copied().filter(|c| *c >= m - band).collect();
            let below = cur.iter().filter(|c| **c >= m - 2.0 * band && **c < m - band).count();
            let limit = model.drives()[k].current_limit;
            if top.len() >= CLIP_MIN_READINGS
                && top.len() >= CLIP_PILE_UP * below.max(1)
                && m < limit - CLIP_LIMIT_MARGIN_COUNTS * lsb
                && m > CLIP_MIN_COUNTS * lsb
            {
                let mean = top.iter().sum::<f64>() / top.len() as f64;
                let sd = (top.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / top.len() as f64).sqrt();
                levels.push(mean);
                spreads.push(sd);
                lsbs.push(lsb);
                any = true;
            }
        }
        runs_with += any as usize;
    }
    if runs_with * 2 < recs.len().max(1) || levels.is_empty() {
        return None; // a plateau in a few runs only is not a property of the sensor
    }
    let median = |v: &mut Vec<f64>| crate::stats::robust::upper_median_in_place(v);
    let i_max = median(&mut levels);
    let sd = median(&mut spreads);
    let lsb = median(&mut lsbs);
    Some(Clip {
        i_max,
        threshold: i_max - (CLIP_THRESHOLD_SIGMAS * sd).max(CLIP_THRESHOLD_COUNTS * lsb),
    })
}

/// A located mismatch must exceed this fraction of the channel's RMS
/// (of the accelerometers' for the CM channels): below it, a window's
/// excess is the differencing's, not physics (recordings without noise).
pub const LOCATE_FLOOR: f64 = 0.01;

pub use crate::effects::{parameter_names, term_index, term_name};

/// Options of a diagnosis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Options {
    /// Selection thresholds.
    pub thresholds: Thresholds,
    /// Refine the motion effects by output error ([`refine`]); off by
    /// default: with measured torques the open-loop integration drifts with
    /// the current noise, and on the bundled data the refinement did not
    /// predict held-out runs better.
    pub output_error: bool,
}

/// A whole diagnosis of a folder.
#[derive(Debug, Clone)]
pub struct Diagnosis {
    /// Folder.
    pub dir: std::path::PathBuf,
    /// Experiment.
    pub experiment: crate::recording::Experiment,
    /// Vehicle.
    pub params: crate::params::Params,
    /// Runs used.
    pub runs: Vec<String>,
    /// Bad runs skipped.
    pub failures: Vec<(std::path::PathBuf, String)>,
    /// The identification.
    pub identification: Identification,
    /// Mismatches of the nominal model.
    pub located: Vec<locate::Span>,
    /// Mismatches that remain with the effects found.
    pub unexplained: Vec<locate::Span>,
    /// Conservation and consistency checks of the nominal model.
    pub checks: Vec<Check>,
    /// The output-error refinement of the motion effects, when any was found.
    pub refinement: Option<refine::Refinement>,
    /// Held-out chapter-4 residuals before and after.
    pub accelerations: Vec<augment::BeforeAfter>,
    /// Held-out integrated-position residuals before and after.
    pub positions: Vec<augment::BeforeAfter>,
    /// Per-run comparisons (held out), for figures.
    pub comparisons: Vec<augment::RunComparison>,
    /// The options used.
    pub options: Options,
    /// Things the user should know about the input (thrust recorded with no
    /// thruster configured, and so on).
    pub warnings: Vec<String>,
}

/// A folder's runs, read, with their models.
pub struct Folder {
    /// The experiment.
    pub experiment: crate::recording::Experiment,
    /// The nominal vehicle.
    pub params: crate::params::Params,
    /// Runs read.
    pub runs: Vec<(Recording, Model)>,
    /// Runs skipped, with the reason.
    pub failures: Vec<(std::path::PathBuf, String)>,
}

/// Read a folder's runs for a diagnosis (in parallel); a run that cannot
/// be read is skipped with its reason, or fails the folder with `strict`.
pub fn read_folder(
    dir: &std::path::Path,
    overrides: &crate::recording::ExperimentOverrides,
    default_params: &std::path::Path,
    strict: bool,
) -> anyhow::Result<Folder> {
    use rayon::prelude::*;
    let mut experiment = crate::recording::resolve(dir, overrides, default_params)?;
    let params = experiment.load_params(dir)?;
    // A run copied under two names is one run: used once (issue 20).
    let (paths, copies) =
        crate::recording::folder::distinct_runs(&crate::recording::list_runs_for(dir, &experiment.columns)?);
    type ReadRun = (std::path::PathBuf, Result<(Recording, Model), String>);
    let read: Vec<ReadRun> = paths
        .par_iter()
        .map(|p| {
            let r = (|| -> Result<(Recording, Model), String> {
                let mut rec = crate::recording::read_run_in(dir, p, &experiment.columns).map_err(|e| e.to_string())?;
                // Physically impossible samples are taken out first.
                let (m, _) = crate::analysis::run_model_repaired(&params, &experiment, &mut rec)?;
                Ok((rec, m))
            })();
            (p.clone(), r)
        })
        .collect();
    let mut runs = Vec::new();
    let mut failures = copies;
    for (p, r) in read {
        match r {
            Ok(x) => {
                experiment.glitches.extend(x.0.glitches.iter().cloned());
                runs.push(x)
            }
            Err(e) => failures.push((p, e)),
        }
    }
    // Only the --strict rule here: the diagnosis's own minimum (two good
    // runs, with the skipped ones listed) is checked by the caller.
    if strict {
        crate::recording::check_run_failures(dir, &failures, runs.len(), true, "read")?;
    }
    anyhow::ensure!(
        runs.len() >= 2,
        "{}: a diagnosis needs at least two good runs (cross-validation holds one out); found {}{}",
        dir.display(),
        runs.len(),
        // Runs skipped for one reason (the copies of a run) share a line.
        crate::recording::folder::group_failures(&failures)
            .iter()
            .map(|f| format!("\n  skipped {f}"))
            .collect::<String>()
    );
    Ok(Folder {
        experiment,
        params,
        runs,
        failures,
    })
}

/// What a diagnosis of a folder found: the full one (the runs record
/// currents) or the momentum audit's (they do not).
#[derive(Debug, Clone)]
pub enum Outcome {
    /// Lagrange's equations, the sensors and the audit.
    Full(Box<Diagnosis>),
    /// The momentum audit only.
    TorqueFree(Box<crate::torque_free::TorqueFree>),
}

impl Outcome {
    /// The effects named.
    pub fn effects(&self) -> Vec<Effect> {
        match self {
            Outcome::Full(d) => d.identification.found.iter().map(|f| f.effect).collect(),
            Outcome::TorqueFree(d) => d.effects(),
        }
    }
    /// The folder.
    pub fn dir(&self) -> &std::path::Path {
        match self {
            Outcome::Full(d) => &d.dir,
            Outcome::TorqueFree(d) => &d.dir,
        }
    }
    /// The experiment.
    pub fn experiment(&self) -> &crate::recording::Experiment {
        match self {
            Outcome::Full(d) => &d.experiment,
            Outcome::TorqueFree(d) => &d.experiment,
        }
    }
    /// The runs skipped.
    pub fn failures(&self) -> &[(std::path::PathBuf, String)] {
        match self {
            Outcome::Full(d) => &d.failures,
            Outcome::TorqueFree(d) => &d.failures,
        }
    }
    /// Runs used.
    pub fn run_count(&self) -> usize {
        match self {
            Outcome::Full(d) => d.runs.len(),
            Outcome::TorqueFree(d) => d.runs.len(),
        }
    }
}

/// Why an effect is not named when the nominal model shows no mismatch.
pub const NO_MISMATCH: &str = "the nominal model shows no mismatch for it to explain: every physics check and every chapter-4 residual is at its sensors' noise";

/// Diagnose a folder: in full when its runs record currents, by the
/// momentum audit when none does.
pub fn diagnose_any(
    dir: &std::path::Path,
    overrides: &crate::recording::ExperimentOverrides,
    default_params: &std::path::Path,
    opt: &Options,
    strict: bool,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<Outcome> {
    let f = read_folder(dir, overrides, default_params, strict)?;
    if crate::torque_free::fit::torque_free(&f.runs) {
        let d = crate::torque_free::diagnose(dir, f.experiment, f.params, &f.runs, f.failures);
        f.runs.iter().for_each(|_| progress());
        return Ok(Outcome::TorqueFree(Box::new(d)));
    }
    Ok(Outcome::Full(Box::new(diagnose_read(dir, f, opt, progress)?)))
}

/// Diagnose a folder of runs (that record currents).
pub fn diagnose_folder(
    dir: &std::path::Path,
    overrides: &crate::recording::ExperimentOverrides,
    default_params: &std::path::Path,
    opt: &Options,
    strict: bool,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<Diagnosis> {
    let f = read_folder(dir, overrides, default_params, strict)?;
    diagnose_read(dir, f, opt, progress)
}

fn diagnose_read(
    dir: &std::path::Path,
    f: Folder,
    opt: &Options,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<Diagnosis> {
    use anyhow::Context;
    use rayon::prelude::*;
    let Folder {
        experiment,
        params,
        runs,
        failures,
    } = f;
    let mut id = identify(&Inputs {
        runs: &runs,
        params: &params,
        experiment: &experiment,
        thresholds: &opt.thresholds,
    });
    let refinement = if opt.output_error {
        refine::refine(&runs, &params, &experiment, &id.found)
    } else {
        None
    };
    if let Some(r) = &refinement {
        r.apply(&mut id.found);
    }
    let any_thrust = runs.iter().any(|(r, _)| r.thrust.iter().any(|f| *f != 0.0)) && !experiment.thrusters.is_empty();
    let checks = id.nominal_checks.clone();
    let _ = any_thrust;

    // Held out: for each run, the chosen effects' parameters refitted without it.
    let comparisons: Vec<anyhow::Result<augment::RunComparison>> = (0..runs.len())
        .into_par_iter()
        .map(|r| {
            let mut effects = id.held_out_effects(r, params.file.imu.at).context("held-out fit")?;
            if let Some(rf) = &refinement {
                effects = rf.held_out_effects(r, &effects);
            }
            let aug = augment::Augmented::new(&params, &effects);
            let c = augment::compare_run(&params, &aug, &experiment, &runs[r].0);
            progress();
            c
        })
        .collect();
    let comparisons = comparisons.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
    let nominal_analyses: Vec<crate::analysis::RunAnalysis> = comparisons.iter().map(|c| c.nominal.clone()).collect();
    let augmented_analyses: Vec<crate::analysis::RunAnalysis> =
        comparisons.iter().map(|c| c.augmented.clone()).collect();
    // Noise in motion that the quiet span cannot show, and a floor for
    // noise-free recordings (1 % of the accelerometer's and of each
    // angular channel's RMS in motion).
    let quant: Vec<Vec<f64>> = runs
        .par_iter()
        .map(|(rec, m)| {
            let locks: Vec<(usize, f64)> = experiment.lock_angles(rec).iter().map(|l| (l.0, l.1)).collect();
            locate::quantization_noise(m, &locks, &experiment.thrusters, rec)
        })
        .collect();
    let nch = nominal_analyses.first().map(|a| a.channels.len()).unwrap_or(0);
    let pooled: Vec<f64> = (0..nch)
        .map(|c| (quant.iter().filter_map(|q| q.get(c)).map(|v| v * v).sum::<f64>() / quant.len().max(1) as f64).sqrt())
        .collect();
    let accel_rms = {
        let v: Vec<f64> = runs
            .iter()
            .flat_map(|(r, _)| r.accel_x.iter().chain(r.accel_y.iter()).copied())
            .filter(|x| x.is_finite())
            .collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    let floors: Vec<f64> = (0..nch)
        .map(|c| {
            let id = &nominal_analyses[0].channels[c].id;
            if id.starts_with("cm_") {
                LOCATE_FLOOR * accel_rms
            } else {
                let v: Vec<f64> = nominal_analyses
                    .iter()
                    .flat_map(|a| a.channels[c].observed.iter().copied())
                    .filter(|x| x.is_finite())
                    .collect();
                LOCATE_FLOOR * (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
            }
        })
        .collect();
    let located = locate::locate(&nominal_analyses, &pooled, &floors);
    let unexplained = locate::locate(&augmented_analyses, &pooled, &floors);
    // Nothing is named for a mismatch within the noise (issue 20): when
    // the nominal model passes every physics check and leaves no chapter-4
    // residual above the noise, an effect significant in the pooled rows
    // has nothing to explain, and is reported, not named.
    if !id.found.is_empty() && checks.iter().all(|c| c.pass) && located.is_empty() {
        for f in std::mem::take(&mut id.found) {
            id.ambiguous.push(evidence::Ambiguous {
                found: f,
                reasons: vec![NO_MISMATCH.into()],
                alternatives: Vec::new(),
            });
        }
    }
    let (accelerations, positions) = augment::summarize(&comparisons);
    let mut warnings = Vec::new();
    let thrusting: Vec<String> = runs
        .iter()
        .filter(|(r, _)| r.thrust.iter().any(|f| f.is_finite() && *f != 0.0))
        .map(|(r, _)| r.name.clone())
        .collect();
    if experiment.thrusters.is_empty() && !thrusting.is_empty() {
        warnings.push(format!(
            "field 8 records thrust in {} run(s) ({}) but no thruster is configured, so the model leaves the thrust out and it will look like missing physics; give --thrusters or --experiment thruster",
            thrusting.len(),
            thrusting.join(", ")
        ));
    }
    Ok(Diagnosis {
        dir: dir.to_path_buf(),
        experiment,
        params,
        runs: runs.iter().map(|(r, _)| r.name.clone()).collect(),
        failures,
        identification: id,
        located,
        unexplained,
        checks,
        refinement,
        accelerations,
        positions,
        comparisons,
        options: *opt,
        warnings,
    })
}
