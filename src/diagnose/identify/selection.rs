//! The identification's first stage: what every stage shares (the runs,
//! the candidates, and how signals and rows are made from them), and the
//! selection repeated until the external forces' estimates that the drag's
//! regressors depend on settle, with the whole alternatives (an encoder
//! delay, a clip) judged in each round.

use super::Inputs;
use crate::diagnose::candidates::{Candidate, Kind, linear_candidates};
use crate::diagnose::rows::numeric::Steps;
use crate::diagnose::rows::{self, RowForm, RunRows, RunSignals};
use crate::diagnose::select::forward::{held_out_score, select_linear};
use crate::diagnose::select::hypothesis::Hypothesis;
use crate::diagnose::select::{self, Thresholds};
use crate::diagnose::{Clip, MAX_DELAY, detect_clip, signals};
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::{BasePath, ExternalModel};
use crate::recording::Recording;

/// A whole alternative (an encoder delay, a clip) must gain this many times
/// the selection's χ² margin (since issue 6's diagnosis, 6fccdec; the
/// report's "twice that margin").
const WHOLE_ALTERNATIVE_MARGIN: f64 = 2.0;

/// The external forces' estimates (drag, tilt) have settled when they move
/// by less than this fraction between rounds of the selection (a8fedd5).
const SETTLED: f64 = 0.01;

/// The drag (N s/m) and tilt (m/s²) below which [`SETTLED`] is taken of
/// these values instead: a force near zero settles in absolute terms
/// (a8fedd5).
const DRAG_SCALE: f64 = 0.05;
/// See [`DRAG_SCALE`].
const TILT_SCALE: f64 = 1e-3;

/// Most rounds of selection and external-force propagation (a8fedd5); the
/// bundled folders settle in fewer.
const MAX_EXTERNAL_ROUNDS: usize = 3;

/// Each run's CM velocity under an external model (None where it cannot
/// be propagated).
pub(super) type CmVelocities = Vec<Option<Vec<Vec2>>>;

/// What every stage of the identification shares.
pub(super) struct Setup<'a> {
    /// Runs with their models.
    pub runs: &'a [(Recording, Model)],
    /// The vehicle.
    pub params: &'a crate::params::Params,
    /// The experiment.
    pub experiment: &'a crate::recording::Experiment,
    /// Thresholds.
    pub th: &'a Thresholds,
    /// The experiment's thrusters.
    pub thrusters: &'a [u32],
    /// The linear candidates.
    pub cands: Vec<Candidate>,
    /// The numerical candidates' steps.
    steps: Steps,
    /// Columns of all candidates.
    pub ncol: usize,
    /// The runs' base paths.
    pub paths: Vec<BasePath>,
    /// The clip detected in the currents, a whole alternative.
    clip: Option<Clip>,
    /// The rows' form.
    pub form: RowForm,
}

impl<'a> Setup<'a> {
    /// The candidates of the vehicle and the runs' base paths.
    pub fn new(inp: &Inputs<'a>) -> Setup<'a> {
        let (runs, params) = (inp.runs, inp.params);
        let thrusters = &inp.experiment.thrusters;
        let model0 = &runs[0].1;
        let link_inertia: Vec<f64> = params.file.links.iter().map(|l| l.inertia).collect();
        let link_mass: Vec<f64> = params.file.links.iter().map(|l| l.mass).collect();
        let thrust_present = !thrusters.is_empty() && runs.iter().any(|(r, _)| r.thrust.iter().any(|f| *f != 0.0));
        let cands = linear_candidates(model0, &link_inertia, &link_mass, thrust_present);
        let steps = Steps::new(&cands, runs, params, inp.experiment);
        let ncol: usize = cands.iter().map(|c| c.columns()).sum();
        let paths: Vec<BasePath> = runs
            .iter()
            .map(|(r, m)| BasePath::from_recording(m, r, !thrusters.is_empty()))
            .collect();
        let recs: Vec<&Recording> = runs.iter().map(|r| &r.0).collect();
        let clip = detect_clip(model0, &recs);
        Setup {
            runs,
            params,
            experiment: inp.experiment,
            th: inp.thresholds,
            thrusters,
            cands,
            steps,
            ncol,
            paths,
            clip,
            form: RowForm::default(),
        }
    }

    /// The first run's model.
    pub fn model0(&self) -> &'a Model {
        &self.runs[0].1
    }

    /// Whether a thruster fires in some run.
    pub fn any_thrust(&self) -> bool {
        !self.thrusters.is_empty() && self.runs.iter().any(|(r, _)| r.thrust.iter().any(|f| *f != 0.0))
    }

    /// Each run's signals with `delay` and `clip` undone, with the CM
    /// velocities `v_cm`.
    pub fn signals(&self, delay: usize, clip: Option<Clip>, v_cm: &[Option<Vec<Vec2>>]) -> Vec<RunSignals> {
        use rayon::prelude::*;
        self.runs
            .par_iter()
            .enumerate()
            .map(|(k, (rec, m))| {
                let mut s = signals(m, rec, delay, clip);
                s.v_cm = v_cm[k].as_ref().map(|v| v[..s.t.len()].to_vec());
                s
            })
            .collect()
    }

    /// Each run's rows in `form`, with the numerical columns.
    pub fn rows(&self, sigs: &[RunSignals], form: &RowForm) -> Vec<RunRows> {
        use rayon::prelude::*;
        sigs.par_iter()
            .enumerate()
            .map(|(k, s)| self.run_rows(k, s, form))
            .collect()
    }

    /// Run `k`'s rows in `form` from its signals `s`, with the numerical columns.
    pub fn run_rows(&self, k: usize, s: &RunSignals, form: &RowForm) -> RunRows {
        let m = &self.runs[k].1;
        let mut r = rows::build(m, self.thrusters, s, &self.cands, form);
        crate::diagnose::rows::numeric::fill(&mut r, k, m, self.thrusters, s, &self.cands, form, &self.steps);
        r
    }

    /// Each run's CM velocity under the external model `ext`.
    fn cm_velocities(&self, ext: &ExternalModel) -> CmVelocities {
        use rayon::prelude::*;
        self.runs
            .par_iter()
            .zip(self.paths.par_iter())
            .map(|((_, m), p)| crate::momentum::cm_velocity(m, ext, p))
            .collect()
    }
}

/// The selection once the external forces have settled.
pub(super) struct Selection {
    /// The chosen hypothesis (a whole alternative's when one won).
    pub best: Hypothesis,
    /// The selection with no delay and no clip.
    pub base: Hypothesis,
    /// −2 ln L on held-out runs without and with the winning whole
    /// alternative (NaN when none won).
    pub alternative_cv: (f64, f64),
    /// The CM velocities the last round's rows were built with.
    pub v_cm: CmVelocities,
    /// The external model the last round's estimates imply.
    pub ext: ExternalModel,
}

/// Forward selection, then each whole alternative (every delay up to
/// [`MAX_DELAY`], the detected clip) against it, repeated with the CM
/// velocities the estimates imply until the drag and the tilt settle.
pub(super) fn select_settled(s: &Setup) -> Selection {
    let (th, form) = (s.th, &s.form);
    let mut ext = ExternalModel {
        thrusters: s.thrusters.to_vec(),
        ..Default::default()
    };
    // (kept across rounds: a later round in which no alternative wins keeps
    // the last winner's scores)
    let mut alternative_cv = (f64::NAN, f64::NAN);
    let mut rounds = 0;
    loop {
        let v_cm = s.cm_velocities(&ext);
        let base = select_linear(&s.cands, s.rows(&s.signals(0, None, &v_cm), form), th, true);
        let mut best = base.clone();
        let n_rows: usize = base.rows.iter().map(|r| r.rows.len()).sum();
        let mut alternatives: Vec<(usize, Option<Clip>)> = (1..=MAX_DELAY).map(|d| (d, None)).collect();
        if s.clip.is_some() {
            alternatives.push((0, s.clip));
        }
        let mut best_cv = held_out_score(&best, &s.cands);
        for (d, c) in alternatives {
            let mut h = select_linear(&s.cands, s.rows(&s.signals(d, c, &v_cm), form), th, false);
            h.delay = d;
            h.clip = c;
            let gain = (best.log_var_per_row - h.log_var_per_row) * n_rows as f64;
            let cv = held_out_score(&h, &s.cands);
            if gain > th.min_delta_chi2 * WHOLE_ALTERNATIVE_MARGIN && cv < best_cv {
                alternative_cv = (best_cv * n_rows as f64, cv * n_rows as f64);
                best = h;
                best_cv = cv;
            }
        }
        let new_ext = external_of(&s.cands, &best.chosen, &best.fit.beta, s.thrusters);
        rounds += 1;
        let settled = (new_ext.drag - ext.drag).abs() <= SETTLED * new_ext.drag.max(DRAG_SCALE)
            && (new_ext.tilt - ext.tilt).norm() <= SETTLED * new_ext.tilt.norm().max(TILT_SCALE);
        ext = new_ext;
        if settled || rounds >= MAX_EXTERNAL_ROUNDS {
            return Selection {
                best,
                base,
                alternative_cv,
                v_cm,
                ext,
            };
        }
    }
}

/// The external model the linear candidates' estimates imply.
pub(super) fn external_of(cands: &[Candidate], chosen: &[usize], beta: &[f64], thrusters: &[u32]) -> ExternalModel {
    let mut e = ExternalModel {
        thrusters: thrusters.to_vec(),
        ..Default::default()
    };
    let mut pos = 0;
    for &ci in chosen {
        let c = &cands[ci];
        match c.kind {
            Kind::PuckDrag => e.drag = beta[pos].max(0.0),
            Kind::TableTilt => e.tilt = crate::math::Vec2::new(beta[pos], beta[pos + 1]),
            Kind::ThrustScale => e.thrust_scale = (1.0 + beta[pos]).max(0.0),
            _ => {}
        }
        pos += c.columns();
    }
    e
}

/// The fit of no effect: the nominal model with the base selection's rows
/// and noise levels.
pub(super) fn nominal_hypothesis(base: &Hypothesis, ncol: usize, all: &[usize]) -> Hypothesis {
    let normals = select::normals(&base.rows, &base.sigma, ncol, &vec![0.0; ncol]);
    Hypothesis {
        delay: 0,
        clip: None,
        rows: base.rows.clone(),
        chosen: vec![],
        fit: select::fit(&normals, &[], all).expect("a fit of no columns always exists"),
        sigma: base.sigma.clone(),
        log: vec![],
        log_var_per_row: 0.0,
        beta_full: vec![0.0; ncol],
        forced: vec![],
    }
}
