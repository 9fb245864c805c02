//! The attitude channel of the thruster phase: the base's rotation under
//! the torque the thrusters deliver measures the base's inertia (issues 18
//! and 19).
//!
//! The physics: the system's angular momentum about its CM changes only by
//! the external torque about the CM, here the thrusters' (a uniform table
//! gravity acts at the CM and gives none):
//!
//!   L(t) = L₀ + ∫ Σᵢ kᵢ fᵢ(t − d) aᵢ(q) dt,   H⁺_θθ(q) θ̇ + Σⱼ H⁺_θj(q) q̇ⱼ = L,
//!
//! with fᵢ thruster i's mean force over its PWM period at unit scale, kᵢ
//! its delivered scale (from the translation fit: the CM's acceleration
//! fixes the forces), aᵢ its torque about the system CM per newton, and d
//! the run's delay behind the command. The base inertia I₀ enters H⁺_θθ
//! with coefficient one and nothing else, so for a trial I₀ the attitude
//! between fresh PhaseSpace stamps follows exactly in the increments,
//!
//!   Δθ = (L₀ Δs + ΔM + Δpath) / (H⁺_θθ + I₀ − I₀,file),
//!
//! ΔM the torque's double integral over the step and Δpath = −Σ H⁺_θj Δqⱼ.
//! Cut into segments (5 s, each with its own attitude and angular momentum
//! at its start, projected out: a base-friction torque or a wrong torque
//! offset cannot accumulate), the recorded attitude is a linear regression
//! in (θ_a, L₀) for each I₀; I₀ is found on a grid refined by a parabola.
//! Each run's squared residual is a function of I₀ alone, so the pooled
//! fit, the jackknife over runs and every run held out are sums of the
//! runs' curves. A change of form (10 s segments; the delays one grid step
//! later) floors the σ.

use super::series::{AttSample, RunSeries, segment_bounds};
use crate::thrusters::allocation::{Layout, MAX_THRUSTERS};
use crate::thrusters::pwm::{Period, Valves};
use rayon::prelude::*;
use serde::Serialize;

/// The base inertias tried, as multiples of the vehicle file's: a log grid
/// from a third to three times (a bench measurement is not that far off).
pub const GRID_RANGE: (f64, f64) = (1.0 / 3.0, 3.0);
/// Points of that grid.
pub const GRID_POINTS: usize = 221;
/// Fewest segments a run needs for its own estimate and its σ (a jackknife
/// over its segments).
pub const MIN_SEGMENTS: usize = 4;
/// Fewest runs for a pooled estimate (a jackknife over runs needs 3).
pub const MIN_RUNS: usize = 3;
/// The lab's PWM period (s): 5 Hz (Run_Initializer.m).
pub const PWM_PERIOD_S: f64 = 0.2;
/// The step of the delay searched for each run's attitude (s).
pub const DELAY_STEP_S: f64 = 0.025;

/// One run's base inertia from its attitude.
#[derive(Debug, Clone, Serialize)]
pub struct RunInertia {
    /// Run.
    pub run: String,
    /// Its own estimate (kg m²), or NaN when its curve has no interior minimum.
    pub inertia: f64,
    /// Its σ: a jackknife over its segments.
    pub sigma: f64,
    /// RMS attitude residual at the vehicle file's inertia (rad).
    pub rms_nominal: f64,
    /// RMS attitude residual at the inertia fitted without this run (rad).
    pub rms_held_out: f64,
    /// The held-out fit leaves a smaller attitude residual than the file's value.
    pub held_out_improved: bool,
    /// Segments fitted.
    pub segments: usize,
    /// The pose's delay behind the logged command that fits its attitude best (s).
    pub delay_s: f64,
}

/// The base inertia the thruster phase measures.
#[derive(Debug, Clone, Serialize)]
pub struct AttitudeFit {
    /// Measured, or why not.
    pub status: String,
    /// The vehicle file's base inertia (kg m²).
    pub nominal: f64,
    /// Pooled over the runs (kg m²).
    pub inertia: f64,
    /// Honest σ: the jackknife over runs (Student's t for few runs) and the
    /// change of form together.
    pub sigma: f64,
    /// The jackknife's part.
    pub sigma_jackknife: f64,
    /// The change of form's part.
    pub sigma_form: f64,
    /// (inertia − nominal) / σ.
    pub z: f64,
    /// χ²/dof of the runs' own estimates about the pooled one.
    pub chi2: f64,
    /// Per run.
    pub runs: Vec<RunInertia>,
    /// Runs whose held-out residual falls, of those fitted.
    pub held_out: (usize, usize),
}

impl AttitudeFit {
    /// The measurement (kg m², σ) when it can be used: measured, its σ
    /// finite and positive, and inside the grid (a minimum at the grid's
    /// edge measures nothing).
    pub fn usable(&self) -> Option<(f64, f64)> {
        let inside =
            self.inertia > self.nominal * GRID_RANGE.0 * 1.01 && self.inertia < self.nominal * GRID_RANGE.1 / 1.01;
        (self.status == "measured" && self.sigma.is_finite() && self.sigma > 0.0 && inside)
            .then_some((self.inertia, self.sigma))
    }
}

/// One step between consecutive stamps, with everything that does not
/// depend on the trial inertia.
#[derive(Debug, Clone, Copy)]
struct Step {
    ds: f64,
    /// H⁺_θθ at the step's middle, with the file's base inertia.
    h: f64,
    /// ΔM + Δpath (kg m² rad).
    num: f64,
}

/// A run's steps, cut into segments (index ranges of stamps).
struct Prepared {
    theta: Vec<f64>,
    steps: Vec<Step>,
    segments: Vec<(usize, usize)>,
    i0: f64,
}

/// A stretch of constant thruster forces: (from, to, each thruster's force, N).
type Piece = (f64, f64, [f64; MAX_THRUSTERS]);

/// The valves' forces at unit scale as the lab's PWM fires them: every
/// [`PWM_PERIOD_S`] from the controlled phase's first line, the latest
/// line's duty cycles latched, each valve open from the period's start for
/// its duty cycle, with the shared supply's loss (valve decay).
fn pwm_pieces(run: &RunSeries, layout: &Layout, decay: Option<(f64, f64)>) -> Vec<Piece> {
    let mut v = Valves::nominal(PWM_PERIOD_S);
    v.decay = decay;
    let n = layout.len();
    let (Some(&t0), Some(&t_end)) = (run.t_line.first(), run.t_line.last()) else {
        return Vec::new();
    };
    let mut out = Vec::with_capacity(run.duty.len());
    let (mut k, mut e) = (0usize, t0);
    while e < t_end && !run.duty.is_empty() {
        while k + 1 < run.duty.len() && run.t_line[k + 1] <= e {
            k += 1;
        }
        Period::new(&run.duty[k], n, &v).pieces(layout, &v, |s0, s1, f| out.push((e + s0, e + s1, *f)));
        e += v.period;
    }
    out
}

/// Each thruster's impulse and double integral at the times `times`
/// (ascending), exact for forces constant over each piece.
fn integrals(pieces: &[Piece], times: &[f64], nt: usize) -> Vec<([f64; MAX_THRUSTERS], [f64; MAX_THRUSTERS])> {
    let mut out = Vec::with_capacity(times.len());
    let (mut f1, mut f2) = ([0.0; MAX_THRUSTERS], [0.0; MAX_THRUSTERS]);
    let mut tc = pieces.first().map_or(f64::NEG_INFINITY, |p| p.0);
    let mut idx = 0usize;
    let zero = [0.0; MAX_THRUSTERS];
    for &tq in times {
        while tc < tq {
            while idx < pieces.len() && pieces[idx].1 <= tc {
                idx += 1;
            }
            let (f, until) = match pieces.get(idx) {
                Some(p) if p.0 <= tc => (&p.2, p.1.min(tq)),
                Some(p) => (&zero, p.0.min(tq)),
                None => (&zero, tq),
            };
            let dt = until - tc;
            for i in 0..nt {
                f2[i] += f1[i] * dt + 0.5 * f[i] * dt * dt;
                f1[i] += f[i] * dt;
            }
            tc = until;
        }
        out.push((f1, f2));
    }
    out
}

fn prepare(run: &RunSeries, layout: &Layout, k: &[f64], pieces: &[Piece], d: f64, seg: f64) -> Prepared {
    let nt = layout.len();
    let times: Vec<f64> = run.s.iter().map(|s| s - d).collect();
    let ints = integrals(pieces, &times, nt);
    let n = run.s.len();
    let mut steps = Vec::with_capacity(n.saturating_sub(1));
    let mut big_n = 0.0;
    for j in 1..n {
        let (a, b): (&AttSample, &AttSample) = (&run.att[j - 1], &run.att[j]);
        let ds = run.s[j] - run.s[j - 1];
        let (mut dn, mut dm) = (0.0, 0.0);
        for i in 0..nt {
            let arm = 0.5 * (a.arm[i] + b.arm[i]) * k[i];
            dn += arm * (ints[j].0[i] - ints[j - 1].0[i]);
            dm += arm * (ints[j].1[i] - ints[j - 1].1[i] - ints[j - 1].0[i] * ds);
        }
        let mut path = 0.0;
        for q in 0..run.nq {
            path -= 0.5 * (a.h0q[q] + b.h0q[q]) * (b.q[q] - a.q[q]);
        }
        steps.push(Step {
            ds,
            h: 0.5 * (a.h00 + b.h00),
            num: big_n * ds + dm + path,
        });
        big_n += dn;
    }
    Prepared {
        theta: run.att.iter().map(|a| a.theta).collect(),
        steps,
        segments: segment_bounds(&run.s, seg),
        i0: run.i0,
    }
}

/// Each segment's squared attitude residual at base inertia `i0`, with its
/// initial attitude and angular momentum fitted.
fn segment_sse(p: &Prepared, i0: f64, out: &mut Vec<f64>) {
    out.clear();
    let di = i0 - p.i0;
    for &(a, b) in &p.segments {
        // y_j = θ_j − V_j regressed on (1, U_j); U_a = V_a = 0.
        let (mut u, mut v) = (0.0, 0.0);
        let (mut s1, mut su, mut suu, mut sy, mut suy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for j in a..b {
            if j > a {
                let st = &p.steps[j - 1];
                let h = st.h + di;
                u += st.ds / h;
                v += st.num / h;
            }
            let y = p.theta[j] - v;
            s1 += 1.0;
            su += u;
            suu += u * u;
            sy += y;
            suy += u * y;
            syy += y * y;
        }
        let det = s1 * suu - su * su;
        let sse = if det > 0.0 {
            let c0 = (suu * sy - su * suy) / det;
            let c1 = (s1 * suy - su * sy) / det;
            syy - c0 * sy - c1 * suy
        } else {
            syy - sy * sy / s1
        };
        out.push(sse.max(0.0));
    }
}

/// The trial inertias.
fn grid(nominal: f64) -> Vec<f64> {
    let (lo, hi) = (GRID_RANGE.0.ln(), GRID_RANGE.1.ln());
    (0..GRID_POINTS)
        .map(|i| nominal * (lo + (hi - lo) * i as f64 / (GRID_POINTS - 1) as f64).exp())
        .collect()
}

/// The minimum of a curve sampled on `g`, refined by the parabola through
/// its lowest point and neighbours; NaN at an edge of the grid.
fn argmin(g: &[f64], c: &[f64]) -> f64 {
    let Some(i) = (0..c.len())
        .filter(|&i| c[i].is_finite())
        .min_by(|&a, &b| c[a].total_cmp(&c[b]))
    else {
        return f64::NAN;
    };
    if i == 0 || i + 1 == c.len() {
        return f64::NAN;
    }
    let (x0, x1, x2) = (g[i - 1], g[i], g[i + 1]);
    let (y0, y1, y2) = (c[i - 1], c[i], c[i + 1]);
    let den = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den;
    if a > 0.0 { (-b / (2.0 * a)).clamp(x0, x2) } else { x1 }
}

/// The value of a curve at x, by linear interpolation on the grid.
fn at(g: &[f64], c: &[f64], x: f64) -> f64 {
    match g.iter().position(|&v| v >= x) {
        Some(0) => c[0],
        Some(i) => c[i - 1] + (c[i] - c[i - 1]) * (x - g[i - 1]) / (g[i] - g[i - 1]),
        None => c[c.len() - 1],
    }
}

/// Jackknife σ of leave-one-out estimates; NaN with fewer than two or
/// when one of them failed (a curve without an interior minimum).
fn jackknife(v: &[f64]) -> f64 {
    if v.len() < 2 || v.iter().any(|x| !x.is_finite()) {
        return f64::NAN;
    }
    crate::stats::robust::jackknife_sigma(v)
}

/// Per run: its segments' residual curves on the grid ([run][segment][grid]).
fn curves(runs: &[Prepared], g: &[f64]) -> Vec<Vec<Vec<f64>>> {
    runs.par_iter()
        .map(|p| {
            let mut per_seg = vec![vec![0.0; g.len()]; p.segments.len()];
            let mut buf = Vec::new();
            for (gi, &i0) in g.iter().enumerate() {
                segment_sse(p, i0, &mut buf);
                for (s, v) in buf.iter().enumerate() {
                    per_seg[s][gi] = *v;
                }
            }
            per_seg
        })
        .collect()
}

fn sum_curves<'a>(it: impl Iterator<Item = &'a Vec<f64>>, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    for c in it {
        for (o, v) in out.iter_mut().zip(c) {
            *o += v;
        }
    }
    out
}

/// The base inertia measured by the attitude of `series` under the
/// thrusters' torque, with each thruster's scale `k` (layout order), the
/// valve decay and each run's delay from the CM's fit (the start of its own
/// search's tie-break: the attitude's delay is searched again, as the PWM's
/// timing is modelled here and not there). `t_factor` scales the jackknife over
/// runs for few runs (Student's t over the normal quantile).
pub fn fit(
    series: &[RunSeries],
    layout: &Layout,
    k: &[f64],
    decay: Option<(f64, f64)>,
    delay: &[f64],
    t_factor: f64,
) -> AttitudeFit {
    let nominal = series.first().map_or(f64::NAN, |s| s.i0);
    let mut fit = AttitudeFit {
        status: String::new(),
        nominal,
        inertia: f64::NAN,
        sigma: f64::NAN,
        sigma_jackknife: f64::NAN,
        sigma_form: f64::NAN,
        z: f64::NAN,
        chi2: f64::NAN,
        runs: Vec::new(),
        held_out: (0, 0),
    };
    let usable: Vec<usize> = (0..series.len())
        .filter(|&r| series[r].att.len() == series[r].s.len() && series[r].att.len() > 16)
        .collect();
    if usable.len() < MIN_RUNS {
        fit.status = format!(
            "not measured: {} run(s) with an attitude at the fresh stamps; a jackknife over runs needs {MIN_RUNS}",
            usable.len()
        );
        return fit;
    }
    let g = grid(nominal);
    let pieces: Vec<Vec<Piece>> = usable
        .par_iter()
        .map(|&r| pwm_pieces(&series[r], layout, decay))
        .collect();
    // Each run's own delay: the one whose attitude residual, at its best
    // inertia, is least (the PWM's timing is modelled, so the delay is the
    // pose's behind the logged command).
    let n_d = ((super::series::MAX_DELAY_S - super::series::MIN_DELAY_S) / DELAY_STEP_S).round() as usize;
    let dr: Vec<f64> = usable
        .par_iter()
        .enumerate()
        .map(|(i, &r)| {
            let mut best = (f64::INFINITY, delay[r]);
            let mut buf = Vec::new();
            for j in 0..=n_d {
                let d = super::series::MIN_DELAY_S + j as f64 * DELAY_STEP_S;
                let p = prepare(&series[r], layout, k, &pieces[i], d, super::SEGMENT_S);
                for &i0 in g.iter().step_by(4) {
                    segment_sse(&p, i0, &mut buf);
                    let t: f64 = buf.iter().sum();
                    if t < best.0 {
                        best = (t, d);
                    }
                }
            }
            best.1
        })
        .collect();
    let prep = |seg: f64, extra: f64| -> Vec<Prepared> {
        (0..usable.len())
            .into_par_iter()
            .map(|i| prepare(&series[usable[i]], layout, k, &pieces[i], dr[i] + extra, seg))
            .collect()
    };
    let main = prep(super::SEGMENT_S, 0.0);
    let cv = curves(&main, &g);
    let run_curve: Vec<Vec<f64>> = cv.iter().map(|segs| sum_curves(segs.iter(), g.len())).collect();
    let total = sum_curves(run_curve.iter(), g.len());
    fit.inertia = argmin(&g, &total);
    if !fit.inertia.is_finite() {
        fit.status = format!(
            "not measured: the runs' attitude residual has no minimum between {:.3} and {:.3} kg m² (a third to three times the vehicle file's)",
            g[0],
            g[g.len() - 1]
        );
        return fit;
    }
    // Jackknife over runs, and every run held out.
    let loo: Vec<f64> = (0..main.len())
        .map(|r| {
            let c: Vec<f64> = total.iter().zip(&run_curve[r]).map(|(t, x)| t - x).collect();
            argmin(&g, &c)
        })
        .collect();
    fit.sigma_jackknife = jackknife(&loo) * t_factor;
    // The change of form.
    let form = [prep(super::ALT_SEGMENT_S, 0.0), prep(super::SEGMENT_S, DELAY_STEP_S)]
        .iter()
        .map(|p| {
            let c = curves(p, &g);
            let t = sum_curves(
                c.iter()
                    .map(|s| sum_curves(s.iter(), g.len()))
                    .collect::<Vec<_>>()
                    .iter(),
                g.len(),
            );
            (argmin(&g, &t) - fit.inertia).abs()
        })
        .fold(0.0, f64::max);
    fit.sigma_form = if form.is_finite() { form } else { f64::INFINITY };
    fit.sigma = fit.sigma_jackknife.hypot(fit.sigma_form);
    fit.z = (fit.inertia - nominal) / fit.sigma;
    for (i, &r) in usable.iter().enumerate() {
        let segs = &cv[i];
        let own = argmin(&g, &run_curve[i]);
        let seg_loo: Vec<f64> = (0..segs.len())
            .map(|s| {
                let c: Vec<f64> = run_curve[i].iter().zip(&segs[s]).map(|(a, b)| a - b).collect();
                argmin(&g, &c)
            })
            .collect();
        let n = main[i].theta.len().max(1) as f64;
        let rms_nominal = (at(&g, &run_curve[i], nominal) / n).sqrt();
        let rms_held_out = if loo[i].is_finite() {
            (at(&g, &run_curve[i], loo[i]) / n).sqrt()
        } else {
            f64::NAN
        };
        fit.runs.push(RunInertia {
            run: series[r].name.clone(),
            inertia: own,
            sigma: if segs.len() >= MIN_SEGMENTS {
                jackknife(&seg_loo)
            } else {
                f64::NAN
            },
            rms_nominal,
            rms_held_out,
            held_out_improved: rms_held_out < rms_nominal,
            segments: segs.len(),
            delay_s: dr[i],
        });
    }
    let pairs: Vec<(f64, f64)> = fit
        .runs
        .iter()
        .filter(|r| r.inertia.is_finite() && r.sigma.is_finite() && r.sigma > 0.0)
        .map(|r| (r.inertia, r.sigma))
        .collect();
    if pairs.len() >= 2 {
        fit.chi2 = pairs.iter().map(|(x, s)| ((x - fit.inertia) / s).powi(2)).sum::<f64>() / (pairs.len() - 1) as f64;
    }
    fit.held_out = (fit.runs.iter().filter(|r| r.held_out_improved).count(), fit.runs.len());
    fit.status = "measured".into();
    fit
}

/// The measurement in a findings line.
pub fn finding(a: &AttitudeFit) -> String {
    if a.status != "measured" {
        return format!("Attitude under the thrusters' torque: {}.", a.status);
    }
    let delay_bound = if a.sigma_form > a.sigma_jackknife {
        format!(
            " Most of the σ is the change of form ({:.4} kg m²): where the attitude loop damps the base, the torque follows the base's rate, so a delay of the pose behind the command reads as inertia, and the delay is known to a step.",
            a.sigma_form
        )
    } else {
        String::new()
    };
    format!(
        "Attitude under the thrusters' torque: the base's inertia reads {:.4} ± {:.4} kg m² ({:+.1}σ from the vehicle file's {:.4}; σ from a jackknife over {} runs and a change of form); held out of the fit, {} of {} run(s) are fitted better than at the file's value; the runs' own values scatter {:.1}× their σ² (χ²/dof).{}",
        a.inertia,
        a.sigma,
        a.z,
        a.nominal,
        a.runs.len(),
        a.held_out.0,
        a.held_out.1,
        a.chi2,
        delay_bound
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::MAX_JOINTS;

    /// Known answer: one rigid body (no arm) whose attitude follows Euler's
    /// equation I θ̈ = k f(t − d) a under one thruster's PWM torque,
    /// integrated with 1 ms steps; the fit, given a vehicle file's inertia
    /// 30 % low, finds I and the delay, and every run held out improves.
    #[test]
    fn a_rigid_base_under_a_known_torque_gives_its_inertia() {
        let layout =
            Layout::from_params(&crate::params::Params::load(std::path::Path::new("params/spot/red.toml")).unwrap())
                .unwrap();
        let (i_true, i_file, d) = (0.25, 0.175, 0.15);
        let (k_true, arm) = (0.8, 0.12);
        let runs: Vec<RunSeries> = (0..4)
            .map(|r| {
                let dt_line = 0.05;
                let n_lines = 1600;
                let t_line: Vec<f64> = (0..=n_lines).map(|i| i as f64 * dt_line).collect();
                let duty: Vec<[f64; MAX_THRUSTERS]> = (0..n_lines)
                    .map(|i| {
                        let mut x = [0.0; MAX_THRUSTERS];
                        x[0] = (0.5 + 0.45 * (0.7 * i as f64 * dt_line + r as f64).sin()).clamp(0.0, 1.0);
                        x
                    })
                    .collect();
                let series = RunSeries {
                    name: format!("r{r}"),
                    day: "d".into(),
                    mass: 12.0,
                    t_line: t_line.clone(),
                    theta: vec![0.0; n_lines],
                    duty,
                    saturated: 0,
                    camera_lag: 0.0,
                    glitches: 0,
                    s: Vec::new(),
                    cm: [Vec::new(), Vec::new()],
                    att: Vec::new(),
                    i0: i_file,
                    nq: 0,
                };
                // The PWM's pieces are the model's (the shared assumption);
                // the rotation is integrated independently with 1 ms steps.
                let pw = pwm_pieces(&series, &layout, None);
                let h = 1e-3;
                let (mut th, mut w, mut t) = (0.3, 0.0, 0.0);
                let mut path = vec![(0.0, th)];
                let torque = |t: f64| {
                    let q = t - d;
                    pw.iter()
                        .find(|p| p.0 <= q && q < p.1)
                        .map_or(0.0, |p| k_true * arm * p.2[0])
                };
                while t < 79.0 {
                    let a = torque(t + 0.5 * h) / i_true;
                    th += w * h + 0.5 * a * h * h;
                    w += a * h;
                    t += h;
                    path.push((t, th));
                }
                let s: Vec<f64> = (30..1500).map(|i| i as f64 * dt_line).collect();
                let att: Vec<AttSample> = s
                    .iter()
                    .map(|&sj| {
                        let mut a = AttSample {
                            theta: path[(sj / h).round() as usize].1,
                            h00: i_file,
                            h0q: [0.0; MAX_JOINTS],
                            q: [0.0; MAX_JOINTS],
                            arm: [0.0; MAX_THRUSTERS],
                        };
                        a.arm[0] = arm;
                        a
                    })
                    .collect();
                RunSeries { s, att, ..series }
            })
            .collect();
        let mut k = vec![0.0; MAX_THRUSTERS];
        k[0] = k_true;
        let delays = vec![d; runs.len()];
        let a = fit(&runs, &layout, &k, None, &delays, 1.0);
        assert_eq!(a.status, "measured", "{a:?}");
        assert!((a.inertia - i_true).abs() < 0.02 * i_true, "{} vs {i_true}", a.inertia);
        assert_eq!(a.held_out, (4, 4), "{a:?}");
        assert!(a.runs.iter().all(|r| (r.delay_s - d).abs() < 0.03), "{a:?}");
        assert!(a.usable().is_some() && a.z > 5.0, "{a:?}");
        // The inertia is measured against the torque: a thruster taken for
        // twice as strong reads a base twice as heavy.
        k[0] = 2.0 * k_true;
        let b = fit(&runs, &layout, &k, None, &delays, 1.0);
        assert!((b.inertia - 2.0 * i_true).abs() < 0.04 * i_true, "{}", b.inertia);
    }
}
