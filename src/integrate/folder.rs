//! The alternate analysis of every run of a folder, for every torque choice.

use super::fit::{FitResult, current_noise_envelopes, fit_pd_auto, fit_torque_scale};
use super::{
    IntegrateOptions, PdLaw, PdVariant, Prepared, TorqueLaw, Trajectory, fill_gaps, integrate_run, prepare, thesis_pd,
};
use crate::recording::{Experiment, ExperimentOverrides, list_runs_for, read_run_in, resolve};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The torque choices of `--torque`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Choice {
    /// Recorded currents × k_τ.
    Measured,
    /// The thesis's PD law.
    Pd,
    /// PD gains (and torque limits when the data saturates) fitted to the run.
    Fitted,
}

impl Choice {
    /// Name.
    pub fn name(self) -> &'static str {
        match self {
            Choice::Measured => "measured",
            Choice::Pd => "pd",
            Choice::Fitted => "fitted",
        }
    }
}

/// Settings of a folder run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// Integration settings.
    pub options: IntegrateOptions,
    /// Torque choices to run.
    pub choices: Vec<Choice>,
    /// The thesis PD gains, (k_d, k_p) per joint.
    pub pd_gains: Vec<(f64, f64)>,
    /// Which τ₂ of the thesis.
    pub pd_variant: PdVariant,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            options: IntegrateOptions::default(),
            choices: vec![Choice::Measured, Choice::Pd, Choice::Fitted],
            pd_gains: super::THESIS_GAINS.to_vec(),
            pd_variant: PdVariant::Corrected,
        }
    }
}

/// One torque choice on one run.
#[derive(Debug, Clone, Serialize)]
pub struct ChoiceResult {
    /// Which.
    pub choice: Choice,
    /// The law used.
    pub law: TorqueLaw,
    /// The trajectory.
    pub trajectory: Trajectory,
    /// RMS error per channel over the lines from t = 0: base x, base y (m), θ (rad), joints (rad).
    pub rms: Vec<(String, f64)>,
    /// RMS over the joints (rad).
    pub rms_joints: f64,
}

/// One run.
#[derive(Debug, Clone, Serialize)]
pub struct RunIntegration {
    /// Name.
    pub name: String,
    /// Time from line 101 (s).
    pub t: Vec<f64>,
    /// Recorded base x, y, θ with dropouts filled linearly (for plots and comparison).
    pub base_filled: [Vec<f64>; 3],
    /// Which lines were filled.
    pub filled: Vec<bool>,
    /// Recorded free joint angles.
    pub q: Vec<Vec<f64>>,
    /// 1-based free joints.
    pub free_joints: Vec<usize>,
    /// Steady-state angles (rad).
    pub q_ss: Vec<f64>,
    /// One result per choice.
    pub results: Vec<ChoiceResult>,
    /// The PD fit, if `fitted` ran.
    pub fit: Option<FitResult>,
    /// Whether the fit kept a torque limit.
    pub fit_limited: bool,
    /// The fitted scale of the recorded torques, if `measured` ran.
    pub torque_scale: Option<FitResult>,
    /// Joint-angle RMS error (rad) that the current sensors' noise alone
    /// explains for the measured torques, if `measured` ran.
    pub noise_envelope: Option<f64>,
    /// The same per channel (base_x, base_y in m; theta, `q<j>` in rad), if
    /// `measured` ran.
    pub noise_envelopes: Vec<(String, f64)>,
}

/// A folder.
#[derive(Debug, Clone)]
pub struct FolderIntegration {
    /// Folder.
    pub dir: PathBuf,
    /// Experiment.
    pub experiment: Experiment,
    /// Runs.
    pub runs: Vec<RunIntegration>,
    /// Bad runs.
    pub failures: Vec<(PathBuf, String)>,
}

fn rms_errors(
    p: &Prepared,
    base_filled: &[Vec<f64>; 3],
    traj: &Trajectory,
    names: &[usize],
) -> (Vec<(String, f64)>, f64) {
    let mut out = Vec::new();
    let rms = |a: &[f64], b: &[f64]| -> f64 {
        let v: Vec<f64> = a
            .iter()
            .zip(b)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| (x - y).powi(2))
            .collect();
        (v.iter().sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    for (c, name) in ["base_x", "base_y", "theta"].iter().enumerate() {
        out.push((name.to_string(), rms(&base_filled[c][traj.first..], &traj.base[c])));
    }
    let mut sj = 0.0;
    for (k, j) in names.iter().enumerate() {
        let e = rms(&p.q[k][traj.first..], &traj.q[k]);
        sj += e * e;
        out.push((format!("q{j}"), e));
    }
    (out, (sj / names.len().max(1) as f64).sqrt())
}

/// The alternate analysis of one recording.
pub fn integrate_recording(
    model: &crate::model::Model,
    thrusters: &[u32],
    rec: &crate::recording::Recording,
    s: &Settings,
) -> anyhow::Result<RunIntegration> {
    // Measured torques are k_τ × the recorded current: a log without
    // currents has none to integrate with. Whether another torque law can
    // be integrated depends on the state before the maneuver: a run aligned
    // on the arm's power-on (SPOT) has no joint angle before it, so none
    // can, and advising one would only move the failure.
    let no_initial_state = rec.align > 0 && rec.q.iter().any(|q| q[..rec.align].iter().all(|v| v.is_nan()));
    anyhow::ensure!(
        rec.current_recorded || !s.choices.contains(&Choice::Measured),
        "{}: the log records no motor current (the column map maps no current column), so there are no measured torques (k_τ × current) to integrate with; {}",
        rec.source.display(),
        if no_initial_state {
            "and no joint angle before the alignment line (the run is aligned on the arm's power-on, before which the servos report none), so there is no state before the maneuver to integrate any torque law from: this run cannot be integrated (`spacearm diagnose` audits such runs by their momentum instead)"
        } else {
            "leave `measured` out of --torque (e.g. --torque fitted)"
        }
    );
    // A span longer than the recording before the command would silently
    // be cut to it.
    let c = rec.align.min(rec.len().saturating_sub(1));
    let before = rec.t[c] - rec.t[0];
    anyhow::ensure!(
        s.options.span <= before,
        "{}: the span of {} s for the initial state (--span) is longer than the {before:.3} s this run records before line {}, its alignment line, where the maneuver starts; expected at most {before:.3} s (the default is 0.3 s)",
        rec.source.display(),
        s.options.span,
        c + 1
    );
    let p = prepare(model, thrusters, rec, &s.options)?;
    let tol = s.options.tolerances();
    let free = model.free_joints().to_vec();
    let mut base_filled = [Vec::new(), Vec::new(), Vec::new()];
    let mut filled = vec![false; rec.len()];
    for c in 0..3 {
        let (v, f) = fill_gaps(&p.base[c]);
        base_filled[c] = v;
        for (a, b) in filled.iter_mut().zip(f) {
            *a |= b;
        }
    }
    let mut results = Vec::new();
    let mut fit = None;
    let mut fit_limited = false;
    let mut torque_scale = None;
    let mut noise_envelope = None;
    let mut noise_envelopes = Vec::new();
    for &choice in &s.choices {
        let law = match choice {
            Choice::Measured => {
                torque_scale = Some(fit_torque_scale(model, &p, &tol));
                let env = current_noise_envelopes(model, &p, &tol, 6, 7);
                let joints = &env[3..];
                noise_envelope = Some((joints.iter().map(|e| e * e).sum::<f64>() / joints.len().max(1) as f64).sqrt());
                let names = ["base_x".to_string(), "base_y".into(), "theta".into()]
                    .into_iter()
                    .chain(free.iter().map(|j| format!("q{j}")));
                noise_envelopes = names.zip(env).collect();
                TorqueLaw::Measured { scale: 1.0 }
            }
            Choice::Pd => TorqueLaw::Pd(thesis_pd(&s.pd_gains, &p.q_ss, s.pd_variant)),
            Choice::Fitted => {
                let (law, f, limited): (PdLaw, FitResult, bool) = fit_pd_auto(model, &p, &tol);
                fit = Some(f);
                fit_limited = limited;
                TorqueLaw::Pd(law)
            }
        };
        let trajectory = integrate_run(model, &p, &law, &tol)
            .map_err(|e| anyhow::anyhow!("{}: {} torques: {e}", rec.source.display(), choice.name()))?;
        let (rms, rms_joints) = rms_errors(&p, &base_filled, &trajectory, &free);
        results.push(ChoiceResult {
            choice,
            law,
            trajectory,
            rms,
            rms_joints,
        });
    }
    Ok(RunIntegration {
        name: rec.name.clone(),
        t: p.t.clone(),
        base_filled,
        filled,
        q: p.q.clone(),
        free_joints: free,
        q_ss: p.q_ss.clone(),
        results,
        fit,
        fit_limited,
        torque_scale,
        noise_envelope,
        noise_envelopes,
    })
}

/// Resolve, read and integrate a folder in parallel.
pub fn integrate_folder(
    dir: &Path,
    overrides: &ExperimentOverrides,
    default_params: &Path,
    s: &Settings,
    strict: bool,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<FolderIntegration> {
    let mut experiment = resolve(dir, overrides, default_params)?;
    let params = experiment.load_params(dir)?;
    let (paths, copies) = crate::recording::folder::distinct_runs(&list_runs_for(dir, &experiment.columns)?);
    type Read = (RunIntegration, Vec<crate::recording::glitch::Glitch>);
    let results: Vec<(PathBuf, Result<Read, String>)> = paths
        .par_iter()
        .map(|p| {
            let r = (|| -> Result<Read, String> {
                let mut rec = read_run_in(dir, p, &experiment.columns).map_err(|e| e.to_string())?;
                let (model, _) = crate::analysis::run_model_repaired(&params, &experiment, &mut rec)?;
                integrate_recording(&model, &experiment.thrusters, &rec, s)
                    .map(|i| (i, rec.glitches))
                    .map_err(|e| format!("{e:#}"))
            })();
            progress();
            (p.clone(), r)
        })
        .collect();
    let mut runs = Vec::new();
    let mut failures = copies;
    for (p, r) in results {
        match r {
            Ok((a, g)) => {
                runs.push(a);
                experiment.glitches.extend(g);
            }
            Err(e) => failures.push((p, e)),
        }
    }
    crate::recording::check_run_failures(dir, &failures, runs.len(), strict, "integrated")?;
    Ok(FolderIntegration {
        dir: dir.to_path_buf(),
        experiment,
        runs,
        failures,
    })
}
