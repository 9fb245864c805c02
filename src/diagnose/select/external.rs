//! The exact refit of the effects that act on the base from outside: puck
//! drag, a table tilt, a thrust that is not what was commanded.
//!
//! The equation-error rows fit these effects through regressors built from
//! the recorded state. Here they are refitted by output error instead: the
//! base is propagated along each run's recorded joint path with the
//! effects in the model ([`crate::momentum`]), and the propagated attitude
//! and base position are fitted to the camera's. The propagation is linear
//! in the tilt, the thrust scale and the run's initial state (attitude,
//! angular momentum, CM position and velocity), so for a given drag those
//! are solved exactly; the drag is found on a grid refined by a parabola.
//! Each run's initial state is its own unknown, so a held-out run is
//! predicted from the others' effects with only its own initial state
//! fitted: the position-level evidence the diagnosis demands of these
//! effects, and the veto against an effect that only absorbs another's
//! model error (a tilt beside strong drag).

use crate::diagnose::select::forcing::{self, Forcing};
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::{BasePath, ExternalModel, R, Span, held_joints, origin_offsets, propagate};
use crate::stats::linfit::difference_noise;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// An external effect's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum ExtParam {
    /// Puck drag c.
    Drag,
    /// Table tilt (gx, gy).
    Tilt,
    /// Thrust scale k.
    ThrustScale,
}

/// Per run and drag value: the run's normal equations in the global
/// parameters (thrust scale, gx, gy, then one per forcing column) after
/// its own initial state is projected out.
#[derive(Debug, Clone)]
struct RunNormals {
    a: DMatrix<f64>,
    b: DVector<f64>,
    yy: f64,
}

/// The exact refit of a folder's external effects.
#[derive(Debug, Clone, Serialize)]
pub struct ExternalFit {
    /// The parameters fitted.
    pub params: Vec<ExtParam>,
    /// Drag (N s/m).
    pub drag: f64,
    /// Tilt (m/s²).
    pub tilt: [f64; 2],
    /// Thrust scale.
    pub thrust_scale: f64,
    /// The coefficients of the forcing columns (1 for each column's unit
    /// forcing), always fitted.
    pub forcing: Vec<f64>,
    /// Σ over runs of the χ² of the camera's attitude and position.
    pub chi2: f64,
    /// Per run: χ² of the run predicted from the others' effects (its own
    /// initial state fitted).
    pub held_out: Vec<f64>,
}

/// Everything the refits need, computed once: each run's propagations on a
/// grid of drag values.
pub struct ExternalProblem {
    grid: Vec<f64>,
    /// [run][grid] normals.
    normals: Vec<Vec<RunNormals>>,
    thrust_present: bool,
    /// Forcing columns (globals after the three of the vocabulary).
    n_forcing: usize,
}

/// The vocabulary's globals: thrust scale, gx, gy.
const VOCAB: usize = 3;

const NUISANCE: usize = 6;

/// The camera's noise (m, rad) never reads below this, so that a
/// noise-free recording still weighs its rows finitely (a guard, far below
/// the camera noise of any recording here).
pub const POSE_NOISE_FLOOR: f64 = 1e-7;
/// The external refit's grid in the drag c reaches at least this (N s/m),
/// whatever the selection's estimate (a design bound, so that a zero or
/// tiny estimate still has a grid to refine).
pub const DRAG_GRID_MIN: f64 = 0.2;
/// Steps of the grid in c (refined by a parabola through the best node and
/// its neighbours).
pub const DRAG_GRID_STEPS: usize = 8;

/// Build a run's normals for drag `c`, with the forcing columns `forcing`.
fn run_normals(model: &Model, thrusters: &[u32], p: &BasePath, c: f64, forcing: &[Forcing]) -> Option<RunNormals> {
    let len = p.t.len();
    let span = Span {
        start: 0,
        end: len,
        motion_start: 0,
        motion_end: len,
    };
    let q = held_joints(p, &span);
    if q.iter().any(|v| v.iter().any(|x| !x.is_finite())) {
        return None;
    }
    let theta_ref = crate::integrate::fill_gaps(&p.pose[2]).0;
    if theta_ref.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let base = ExternalModel {
        drag: c,
        tilt: Vec2::zeros(),
        thrusters: thrusters.to_vec(),
        thrust_scale: 0.0,
        base_friction: (0.0, 0.0),
    };
    let zero = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
    let t = &p.t;
    let run = |ext: &ExternalModel, init, path| propagate(model, ext, t, &q, &p.thrust, &theta_ref, init, path);
    let path = run(&base, zero, true);
    let thr = run(
        &ExternalModel {
            thrust_scale: 1.0,
            ..base.clone()
        },
        zero,
        false,
    );
    let gx = run(
        &ExternalModel {
            tilt: Vec2::new(1.0, 0.0),
            ..base.clone()
        },
        zero,
        false,
    );
    let gy = run(
        &ExternalModel {
            tilt: Vec2::new(0.0, 1.0),
            ..base.clone()
        },
        zero,
        false,
    );
    let rl = run(&base, (0.0, 1.0, Vec2::zeros(), Vec2::zeros()), false);
    let rx = run(&base, (0.0, 0.0, Vec2::zeros(), Vec2::new(1.0, 0.0)), false);
    let ry = run(&base, (0.0, 0.0, Vec2::zeros(), Vec2::new(0.0, 1.0)), false);
    let forced: Vec<(Vec<f64>, Vec<Vec2>, Vec<Vec2>)> = forcing
        .iter()
        .map(|f| forcing::response(model, c, t, &q, &theta_ref, f))
        .collect();
    let ng = VOCAB + forced.len();
    let offs = origin_offsets(model, &q);
    let nt = difference_noise(&p.pose[2]).max(POSE_NOISE_FLOOR);
    let np = (0.5 * (difference_noise(&p.pose[0]) + difference_noise(&p.pose[1]))).max(POSE_NOISE_FLOOR);
    // Rows: nuisance (θ0, L0, r0x, r0y, v0x, v0y), globals (k, gx, gy), y.
    let mut nu: Vec<[f64; NUISANCE]> = Vec::new();
    let mut gl: Vec<Vec<f64>> = Vec::new();
    let mut y: Vec<f64> = Vec::new();
    for i in 0..len {
        if !p.pose[2][i].is_finite() {
            continue;
        }
        nu.push([1.0 / nt, rl.theta[i] / nt, 0.0, 0.0, rx.theta[i] / nt, ry.theta[i] / nt]);
        let mut g = vec![thr.theta[i] / nt, gx.theta[i] / nt, gy.theta[i] / nt];
        g.extend(forced.iter().map(|f| f.0[i] / nt));
        gl.push(g);
        y.push((p.pose[2][i] - path.theta[i]) / nt);
        for cc in 0..2 {
            if !p.pose[cc][i].is_finite() {
                continue;
            }
            let comp = |v: Vec2| if cc == 0 { v.x } else { v.y };
            let mut n = [0.0; NUISANCE];
            n[1] = comp(rl.cm[i]) / np;
            n[2 + cc] = 1.0 / np;
            n[4] = comp(rx.cm[i]) / np;
            n[5] = comp(ry.cm[i]) / np;
            nu.push(n);
            let mut g = vec![comp(thr.cm[i]) / np, comp(gx.cm[i]) / np, comp(gy.cm[i]) / np];
            g.extend(forced.iter().map(|f| comp(f.1[i]) / np));
            gl.push(g);
            y.push((p.pose[cc][i] - comp(path.cm[i]) - comp(R(p.pose[2][i], offs[i]))) / np);
        }
    }
    let m = y.len();
    if m < 20 {
        return None;
    }
    let nmat = DMatrix::from_fn(m, NUISANCE, |i, j| nu[i][j]);
    let gmat = DMatrix::from_fn(m, ng, |i, j| gl[i][j]);
    let yv = DVector::from_column_slice(&y);
    // Project out the nuisance: P = I − N (NᵀN)⁻¹ Nᵀ, applied without forming P.
    let scale: Vec<f64> = (0..NUISANCE).map(|j| nmat.column(j).norm().max(1e-300)).collect();
    let ns = DMatrix::from_fn(m, NUISANCE, |i, j| nmat[(i, j)] / scale[j]);
    let ntn = ns.transpose() * &ns;
    let svd = ntn.svd(true, true);
    let pinv = svd.pseudo_inverse(1e-12).ok()?;
    let proj = |v: &DMatrix<f64>| -> DMatrix<f64> { v - &ns * (&pinv * (ns.transpose() * v)) };
    let gp = proj(&gmat);
    let yp = proj(&DMatrix::from_column_slice(m, 1, yv.as_slice()));
    Some(RunNormals {
        a: gp.transpose() * &gp,
        b: DVector::from_iterator(ng, (0..ng).map(|j| (gp.column(j).transpose() * yp.column(0))[(0, 0)])),
        yy: (yp.transpose() * &yp)[(0, 0)],
    })
}

impl ExternalProblem {
    /// Propagate every run on a grid of drag values up to `c_max`.
    pub fn new(models: &[Model], paths: &[BasePath], thrusters: &[u32], c_max: f64) -> Option<ExternalProblem> {
        ExternalProblem::with_forcing(models, paths, thrusters, c_max, &[])
    }

    /// [`ExternalProblem::new`] with forcing columns beside the vocabulary's
    /// globals: `forcing[run]` holds each column's unit forcing of that run
    /// (every run the same number; empty: none).
    pub fn with_forcing(
        models: &[Model],
        paths: &[BasePath],
        thrusters: &[u32],
        c_max: f64,
        forcing: &[Vec<Forcing>],
    ) -> Option<ExternalProblem> {
        use rayon::prelude::*;
        let n_forcing = forcing.first().map_or(0, |f| f.len());
        if forcing.iter().any(|f| f.len() != n_forcing) || (!forcing.is_empty() && forcing.len() != paths.len()) {
            return None;
        }
        let c_max = c_max.max(DRAG_GRID_MIN);
        let grid: Vec<f64> = (0..=DRAG_GRID_STEPS)
            .map(|k| c_max * k as f64 / DRAG_GRID_STEPS as f64)
            .collect();
        let none: Vec<Forcing> = Vec::new();
        let normals: Option<Vec<Vec<RunNormals>>> = models
            .par_iter()
            .zip(paths)
            .enumerate()
            .map(|(r, (m, p))| {
                let f = forcing.get(r).unwrap_or(&none);
                grid.iter()
                    .map(|&c| run_normals(m, thrusters, p, c, f))
                    .collect::<Option<Vec<_>>>()
            })
            .collect();
        let normals = normals?;
        let thrust_present = !thrusters.is_empty() && paths.iter().any(|p| p.thrust.iter().any(|f| *f != 0.0));
        Some(ExternalProblem {
            grid,
            normals,
            thrust_present,
            n_forcing,
        })
    }

    /// Runs.
    pub fn runs(&self) -> usize {
        self.normals.len()
    }

    fn globals(&self, set: &[ExtParam]) -> Vec<usize> {
        let mut g = Vec::new();
        if set.contains(&ExtParam::ThrustScale) && self.thrust_present {
            g.push(0);
        }
        if set.contains(&ExtParam::Tilt) {
            g.extend([1, 2]);
        }
        g.extend(VOCAB..VOCAB + self.n_forcing);
        g
    }

    /// χ² of run `r` at grid point `k` with globals `beta` on columns `cols`
    /// (the thrust scale's column is fixed at 1 when not fitted).
    fn chi2_at(&self, r: usize, k: usize, cols: &[usize], beta: &[f64]) -> f64 {
        let n = &self.normals[r][k];
        let mut full = vec![0.0; VOCAB + self.n_forcing];
        if self.thrust_present && !cols.contains(&0) {
            full[0] = 1.0;
        }
        for (i, &c) in cols.iter().enumerate() {
            full[c] = beta[i];
        }
        let f = DVector::from_column_slice(&full);
        n.yy - 2.0 * (n.b.transpose() * &f)[(0, 0)] + (f.transpose() * &n.a * &f)[(0, 0)]
    }

    /// The best globals on runs `use_runs` at grid point `k`.
    fn solve_at(&self, use_runs: &[usize], k: usize, cols: &[usize]) -> (Vec<f64>, f64) {
        // With the thrust scale fixed at 1, its column moves to the right-hand side.
        let fixed_thrust = self.thrust_present && !cols.contains(&0);
        let nc = cols.len();
        let mut a = DMatrix::zeros(nc, nc);
        let mut b = DVector::zeros(nc);
        for &r in use_runs {
            let n = &self.normals[r][k];
            for (i, &ci) in cols.iter().enumerate() {
                b[i] += n.b[ci] - if fixed_thrust { n.a[(ci, 0)] } else { 0.0 };
                for (j, &cj) in cols.iter().enumerate() {
                    a[(i, j)] += n.a[(ci, cj)];
                }
            }
        }
        let beta: Vec<f64> = if nc == 0 {
            vec![]
        } else {
            match a.clone().cholesky() {
                Some(ch) => ch.solve(&b).iter().copied().collect(),
                None => vec![0.0; nc],
            }
        };
        let chi2 = use_runs.iter().map(|&r| self.chi2_at(r, k, cols, &beta)).sum();
        (beta, chi2)
    }

    /// Fit the parameters `set` on runs `use_runs`: the drag (if in the set)
    /// by a parabola through the grid's best point and its neighbours, the
    /// rest exactly. Returns (grid position as a real index, globals, χ²).
    fn fit_on(&self, set: &[ExtParam], use_runs: &[usize]) -> (f64, Vec<f64>, f64) {
        let cols = self.globals(set);
        if !set.contains(&ExtParam::Drag) {
            let (b, c) = self.solve_at(use_runs, 0, &cols);
            return (0.0, b, c);
        }
        let chis: Vec<f64> = (0..self.grid.len())
            .map(|k| self.solve_at(use_runs, k, &cols).1)
            .collect();
        let (kb, _) = chis
            .iter()
            .enumerate()
            .fold((0, f64::INFINITY), |acc, (k, &c)| if c < acc.1 { (k, c) } else { acc });
        let k0 = kb.clamp(1, self.grid.len() - 2);
        let (c0, c1, c2) = (chis[k0 - 1], chis[k0], chis[k0 + 1]);
        let den = c0 - 2.0 * c1 + c2;
        let x = if den > 0.0 {
            k0 as f64 + 0.5 * (c0 - c2) / den
        } else {
            kb as f64
        };
        let x = x.clamp(0.0, (self.grid.len() - 1) as f64);
        // Globals at the interpolated drag: interpolate the normals' effect
        // by solving at the two nearest grid points and blending.
        let (lo, hi) = (x.floor() as usize, (x.ceil() as usize).min(self.grid.len() - 1));
        let w = x - lo as f64;
        let (b_lo, c_lo) = self.solve_at(use_runs, lo, &cols);
        let (b_hi, c_hi) = self.solve_at(use_runs, hi, &cols);
        let beta: Vec<f64> = b_lo.iter().zip(&b_hi).map(|(a, b)| (1.0 - w) * a + w * b).collect();
        (x, beta, (1.0 - w) * c_lo + w * c_hi)
    }

    fn drag_at(&self, x: f64) -> f64 {
        let lo = x.floor() as usize;
        let hi = (lo + 1).min(self.grid.len() - 1);
        let w = x - lo as f64;
        (1.0 - w) * self.grid[lo] + w * self.grid[hi]
    }

    /// Held-out χ² of run `r` with the set fitted on the other runs.
    fn held_out(&self, set: &[ExtParam], r: usize) -> f64 {
        let others: Vec<usize> = (0..self.runs()).filter(|&k| k != r).collect();
        let (x, beta, _) = self.fit_on(set, &others);
        let cols = self.globals(set);
        let (lo, hi) = (x.floor() as usize, (x.ceil() as usize).min(self.grid.len() - 1));
        let w = x - lo as f64;
        (1.0 - w) * self.chi2_at(r, lo, &cols, &beta) + w * self.chi2_at(r, hi, &cols, &beta)
    }

    /// The refit of `set` on every run, with each run's held-out χ².
    pub fn fit(&self, set: &[ExtParam]) -> ExternalFit {
        let all: Vec<usize> = (0..self.runs()).collect();
        let (x, beta, chi2) = self.fit_on(set, &all);
        let cols = self.globals(set);
        let mut full = vec![0.0; VOCAB + self.n_forcing];
        full[0] = 1.0;
        for (i, &c) in cols.iter().enumerate() {
            full[c] = beta[i];
        }
        ExternalFit {
            params: set.to_vec(),
            drag: if set.contains(&ExtParam::Drag) {
                self.drag_at(x)
            } else {
                0.0
            },
            tilt: [full[1], full[2]],
            thrust_scale: full[0],
            forcing: full[VOCAB..].to_vec(),
            chi2,
            held_out: (0..self.runs()).map(|r| self.held_out(set, r)).collect(),
        }
    }
}

/// The verdict of the exact refit on one external effect of a set: does
/// dropping it (and refitting the others exactly) make the held-out runs'
/// attitude and positions worse?
#[derive(Debug, Clone, Serialize)]
pub struct Veto {
    /// The effect.
    pub param: ExtParam,
    /// Held-out χ² summed over runs, with the effect.
    pub with: f64,
    /// The same without it.
    pub without: f64,
    /// Runs whose held-out χ² it improves.
    pub runs_improved: usize,
    /// Runs.
    pub runs: usize,
    /// Whether it survives: it improves the held-out sum and at least half
    /// the runs.
    pub survives: bool,
}

/// Test every external effect of `set` by dropping it.
pub fn vetoes(problem: &ExternalProblem, set: &[ExtParam]) -> (ExternalFit, Vec<Veto>) {
    let full = problem.fit(set);
    let mut out = Vec::new();
    for &p in set {
        let rest: Vec<ExtParam> = set.iter().copied().filter(|&q| q != p).collect();
        let without = problem.fit(&rest);
        let improved = full
            .held_out
            .iter()
            .zip(&without.held_out)
            .filter(|(a, b)| a < b)
            .count();
        let (w, wo) = (full.held_out.iter().sum::<f64>(), without.held_out.iter().sum::<f64>());
        out.push(Veto {
            param: p,
            with: w,
            without: wo,
            runs_improved: improved,
            runs: full.held_out.len(),
            survives: w < wo && 2 * improved >= full.held_out.len(),
        });
    }
    (full, out)
}
