//! The diagnosis of a folder's thrusters: delays per run, designs over the
//! valve-decay grid, every form fitted with each run held out, the choice,
//! its honest σ, the effects named and the runs before and after.

use super::joint::{Form, Map, jackknife_sigma, nominal_local};
use super::runs::{decay, prepare_all, run_ratio, window_rms};
use super::series::{N_SLOPE, Normal, RunSeries, design};
use super::*;
use crate::effects::Effect;
use crate::model::Model;
use crate::params::Params;
use crate::recording::Recording;
use crate::stats::rules::MIN_Z_HONEST;
use crate::thrusters::allocation::Layout;
use nalgebra::DVector;
use rayon::prelude::*;

/// The days of the runs and each run's day.
fn days_of(runs: &[RunSeries]) -> (Vec<String>, Vec<usize>) {
    let mut days: Vec<String> = Vec::new();
    let idx = runs
        .iter()
        .map(|r| match days.iter().position(|d| *d == r.day) {
            Some(i) => i,
            None => {
                days.push(r.day.clone());
                days.len() - 1
            }
        })
        .collect();
    (days, idx)
}

/// The mean CM of each day's samples.
fn references(runs: &[RunSeries], day: &[usize], nd: usize) -> Vec<[f64; 2]> {
    let mut s = vec![[0.0; 3]; nd];
    for (r, &d) in runs.iter().zip(day) {
        for ax in 0..2 {
            s[d][ax] += r.cm[ax].iter().sum::<f64>();
        }
        s[d][2] += r.s.len() as f64;
    }
    s.iter().map(|v| [v[0] / v[2].max(1.0), v[1] / v[2].max(1.0)]).collect()
}

/// A form at a grid point: the fit on all runs and with each held out.
struct FormFit {
    mi: usize,
    th: DVector<f64>,
    sse: f64,
    /// Per run: (decay index, θ) of the fit without it.
    loo: Vec<(usize, DVector<f64>)>,
    held_out: Vec<f64>,
}

fn fit_form(map: &Map, normals: &[Vec<Normal>], day: &[usize], fixed_m: Option<usize>) -> Option<FormFit> {
    let nr = day.len();
    let ms: Vec<usize> = match fixed_m {
        Some(m) => vec![m],
        None => (0..M_GRID.len()).collect(),
    };
    let refs = |mi: usize| -> Vec<(&Normal, usize)> { (0..nr).map(|r| (&normals[mi][r], day[r])).collect() };
    let sse_of = |mi: usize, th: &DVector<f64>, skip: Option<usize>| -> f64 {
        (0..nr)
            .filter(|r| Some(*r) != skip)
            .map(|r| normals[mi][r].sse(&map.local(th, day[r])))
            .sum()
    };
    let best = |skip: Option<usize>| -> Option<(usize, DVector<f64>, f64)> {
        let mut out: Option<(usize, DVector<f64>, f64)> = None;
        for &mi in &ms {
            let rf = refs(mi);
            let th = map.fit(&rf, &|r| Some(r) != skip)?;
            let s = sse_of(mi, &th, skip);
            if out.as_ref().is_none_or(|o| s < o.2) {
                out = Some((mi, th, s));
            }
        }
        out
    };
    let (mi, th, sse) = best(None)?;
    let mut loo = Vec::new();
    let mut held_out = Vec::new();
    for r in 0..nr {
        let (m, t, _) = best(Some(r))?;
        held_out.push(normals[m][r].sse(&map.local(&t, day[r])));
        loo.push((m, t));
    }
    Some(FormFit {
        mi,
        th,
        sse,
        loo,
        held_out,
    })
}

/// χ²/dof of values with σ about their weighted mean.
fn chi2(v: &[(f64, f64)]) -> f64 {
    let v: Vec<(f64, f64)> = v.iter().cloned().filter(|(x, s)| x.is_finite() && *s > 0.0).collect();
    if v.len() < 2 {
        return f64::NAN;
    }
    let w: f64 = v.iter().map(|(_, s)| 1.0 / (s * s)).sum();
    let mean = v.iter().map(|(x, s)| x / (s * s)).sum::<f64>() / w;
    v.iter().map(|(x, s)| ((x - mean) / s).powi(2)).sum::<f64>() / (v.len() - 1) as f64
}

/// The thrust model of the runs of a folder; None when no run records a
/// commanded base wrench or the vehicle file has no thrusters.
pub fn diagnose(runs: &[(Recording, Model)], params: &Params) -> Option<ThrustFit> {
    if !runs.iter().any(|(r, _)| r.wrench.is_some()) {
        return None;
    }
    let layout = Layout::from_params(params).ok()?;
    let nt = layout.len();
    let (prepared, skipped) = prepare_all(runs, &layout);
    let warnings = super::sanity::warnings(&super::sanity::runs(&prepared, &layout));
    let (series, delay): (Vec<RunSeries>, Vec<f64>) = prepared.into_iter().unzip();
    let mut fit = empty(skipped);
    if series.len() < 3 {
        fit.status = format!(
            "not fitted: {} run(s) with a usable controlled phase; a jackknife over runs needs 3",
            series.len()
        );
        super::sanity::apply(&mut fit, warnings);
        return Some(fit);
    }
    let (days, day) = days_of(&series);
    let refs = references(&series, &day, days.len());
    let normals: Vec<Vec<Normal>> = (0..M_GRID.len())
        .map(|mi| {
            series
                .par_iter()
                .enumerate()
                .map(|(r, s)| design(s, &layout, decay(mi), delay[r], SEGMENT_S, refs[day[r]]).total)
                .collect()
        })
        .collect();
    let nom: Vec<f64> = (0..series.len())
        .map(|r| normals[0][r].sse(&nominal_local(nt)))
        .collect();
    // Every form, without decay and with its best decay.
    let mut tried: Vec<(Form, FormFit)> = Vec::new();
    for form in Form::ALL {
        let map = Map::new(form, &layout, days.len());
        for fixed in [Some(0), None] {
            if let Some(f) = fit_form(&map, &normals, &day, fixed) {
                if fixed.is_none() && f.mi == 0 {
                    continue;
                }
                tried.push((form, f));
            }
        }
    }
    if tried.is_empty() {
        fit.status = "not fitted: the normal equations are singular".into();
        return Some(fit);
    }
    fit.candidates = tried
        .iter()
        .map(|(form, f)| Candidate {
            form: *form,
            m: M_GRID[f.mi],
            params: Map::new(*form, &layout, days.len()).len() + (f.mi > 0) as usize,
            sse: f.sse,
            held_out_sse: f.held_out.iter().sum(),
            held_out_improved: f.held_out.iter().zip(&nom).filter(|(a, b)| a < b).count(),
        })
        .collect();
    let best = (0..tried.len())
        .min_by(|&a, &b| {
            fit.candidates[a]
                .held_out_sse
                .total_cmp(&fit.candidates[b].held_out_sse)
        })
        .expect("tried is not empty (checked above)");
    let best_sse = fit.candidates[best].held_out_sse;
    // The simplest form within 1 % of the best is chosen; the others within 1 % are its rivals.
    // (With every held-out SSE NaN, no form is within 1 % of another: the
    // best by the total order stands alone.)
    let mut within: Vec<usize> = (0..tried.len())
        .filter(|&i| fit.candidates[i].held_out_sse <= best_sse * 1.01)
        .collect();
    if within.is_empty() {
        within.push(best);
    }
    let chosen = *within
        .iter()
        .min_by_key(|&&i| fit.candidates[i].params)
        .expect("within holds at least the best");
    fit.rivals = within
        .iter()
        .filter(|&&i| i != chosen)
        .map(|&i| {
            let c = &fit.candidates[i];
            format!(
                "{:?} scales{} (held-out residual {:+.2} % of the chosen form's)",
                c.form,
                if c.m > 0.0 {
                    format!(" with valve decay m = {:.2}", c.m)
                } else {
                    String::new()
                },
                100.0 * (c.held_out_sse / fit.candidates[chosen].held_out_sse - 1.0)
            )
        })
        .collect();
    let (form, f) = &tried[chosen];
    let map = Map::new(*form, &layout, days.len());
    finish(
        &mut fit, &layout, &series, &day, &days, &refs, &delay, *form, &map, f, &nom,
    );
    super::sanity::apply(&mut fit, warnings);
    Some(fit)
}

fn empty(skipped: Vec<(String, String)>) -> ThrustFit {
    ThrustFit {
        status: String::new(),
        form: Form::Scale,
        m: 0.0,
        m_sigma: f64::NAN,
        n0: N0,
        groups: Vec::new(),
        thruster_k: Vec::new(),
        days: Vec::new(),
        table_slope: [0.0; 6],
        candidates: Vec::new(),
        rivals: Vec::new(),
        runs: Vec::new(),
        skipped,
        chi2_before: f64::NAN,
        chi2_after: f64::NAN,
        held_out: (0, 0),
        effects: Vec::new(),
        leftover: None,
        attitude: None,
        findings: Vec::new(),
        warnings: Vec::new(),
        figures: Vec::new(),
        figure_runs: Vec::new(),
    }
}

/// What the final stage of the joint fit reads: the runs' series and
/// delays, their days and the days' reference points, the chosen form's
/// map and fit, and each run's held-out residual at nominal.
struct Chosen<'a> {
    layout: &'a Layout,
    series: &'a [RunSeries],
    day: &'a [usize],
    days: &'a [String],
    refs: &'a [[f64; 2]],
    delay: &'a [f64],
    map: &'a Map,
    f: &'a FormFit,
    nom: &'a [f64],
}

/// Each parameter's honest σ: the jackknife over runs (scaled by Student's
/// t for few runs) and the change of form (10 s segments, or the delays one
/// grid step later) in quadrature.
struct HonestSigma<'a> {
    th: &'a DVector<f64>,
    jackknife: Vec<f64>,
    alt_segments: DVector<f64>,
    alt_delays: DVector<f64>,
    t_factor: f64,
}

impl<'a> HonestSigma<'a> {
    fn of(c: &Chosen<'a>) -> HonestSigma<'a> {
        let (layout, series, day, refs, delay, map, f) = (c.layout, c.series, c.day, c.refs, c.delay, c.map, c.f);
        let nr = series.len();
        let mi = f.mi;
        let sj = jackknife_sigma(&f.loo.iter().map(|(_, t)| t.clone()).collect::<Vec<_>>());
        // The change of form: 10 s segments at the same decay and delays.
        let alt: Vec<Normal> = series
            .par_iter()
            .enumerate()
            .map(|(r, s)| design(s, layout, decay(mi), delay[r], ALT_SEGMENT_S, refs[day[r]]).total)
            .collect();
        let alt_refs: Vec<(&Normal, usize)> = (0..nr).map(|r| (&alt[r], day[r])).collect();
        let th_alt = map.fit(&alt_refs, &|_| true).unwrap_or_else(|| f.th.clone());
        // And the delays one grid step later (the delay is searched on a grid).
        let alt_d: Vec<Normal> = series
            .par_iter()
            .enumerate()
            .map(|(r, s)| design(s, layout, decay(mi), delay[r] + DELAY_STEP_S, SEGMENT_S, refs[day[r]]).total)
            .collect();
        let alt_d_refs: Vec<(&Normal, usize)> = (0..nr).map(|r| (&alt_d[r], day[r])).collect();
        let th_alt_d = map.fit(&alt_d_refs, &|_| true).unwrap_or_else(|| f.th.clone());
        // The jackknife over few runs: its σ scaled by Student's t over the
        // normal quantile at 95 % for n − 1 degrees of freedom.
        let t_factor = crate::stats::dist::student_t95(nr.saturating_sub(1)) / 1.96;
        HonestSigma {
            th: &f.th,
            jackknife: sj,
            alt_segments: th_alt,
            alt_delays: th_alt_d,
            t_factor,
        }
    }

    /// Parameter `i`'s (honest, jackknife, form) σ.
    fn at(&self, i: usize) -> (f64, f64, f64) {
        let (th, sj, t_factor) = (self.th, &self.jackknife, self.t_factor);
        let form = (self.alt_segments[i] - th[i])
            .abs()
            .max((self.alt_delays[i] - th[i]).abs());
        ((sj[i] * t_factor).hypot(form), sj[i] * t_factor, form)
    }
}

/// Honest σ, the named effects, the runs before and after.
#[allow(clippy::too_many_arguments)]
fn finish(
    fit: &mut ThrustFit,
    layout: &Layout,
    series: &[RunSeries],
    day: &[usize],
    days: &[String],
    refs: &[[f64; 2]],
    delay: &[f64],
    form: Form,
    map: &Map,
    f: &FormFit,
    nom: &[f64],
) {
    let c = Chosen {
        layout,
        series,
        day,
        days,
        refs,
        delay,
        map,
        f,
        nom,
    };
    let nt = layout.len();
    let nr = series.len();
    let mi = f.mi;
    let sig = HonestSigma::of(&c);
    let m_loo: Vec<DVector<f64>> = f.loo.iter().map(|(m, _)| DVector::from_vec(vec![M_GRID[*m]])).collect();
    let step = M_GRID[1] - M_GRID[0];
    fit.form = form;
    fit.m = M_GRID[mi];
    fit.m_sigma = jackknife_sigma(&m_loo)[0].hypot(step / 12f64.sqrt());
    let groups = form.groups(layout);
    fit.groups = groups
        .iter()
        .enumerate()
        .map(|(g, (label, members))| {
            let (s, s_jk, s_form) = sig.at(g);
            GroupScale {
                group: label.clone(),
                thrusters: members.iter().map(|&i| layout.ids[i]).collect(),
                k: f.th[g],
                sigma: s,
                sigma_jackknife: s_jk,
                sigma_form: s_form,
                z: (f.th[g] - 1.0) / s,
            }
        })
        .collect();
    fit.thruster_k = (0..nt).map(|i| (layout.ids[i], f.th[map.group[i]])).collect();
    (fit.days, fit.table_slope) = day_slopes(&c, &sig);
    // Runs, before and after (full designs at no decay and at the chosen one).
    let (rows, figure_runs) = run_rows(&c);
    fit.chi2_before = chi2(
        &rows
            .iter()
            .map(|r| (r.ratio_before, r.ratio_before_sigma))
            .collect::<Vec<_>>(),
    );
    fit.chi2_after = chi2(
        &rows
            .iter()
            .map(|r| (r.ratio_after, r.ratio_after_sigma))
            .collect::<Vec<_>>(),
    );
    fit.held_out = (rows.iter().filter(|r| r.held_out_improved).count(), nr);
    fit.runs = rows;
    fit.status = "fitted".into();
    let k: Vec<f64> = (0..nt).map(|i| f.th[map.group[i]]).collect();
    fit.attitude = Some(super::attitude::fit(series, layout, &k, decay(mi), delay, sig.t_factor));
    name_effects(fit, layout);
    fit.leftover = Some(super::output::leftover(fit));
    fit.findings = super::output::findings(fit);
    fit.figure_runs = figure_runs;
    fit.figures = super::figures::figure_names(fit);
}

/// Each day's table slope at its reference point with its honest σ, in
/// absolute terms (the slope's value at the Table origin), and the days'
/// mean of those.
fn day_slopes(c: &Chosen, sig: &HonestSigma) -> (Vec<DaySlope>, [f64; 6]) {
    let mut mean_abs = [0.0; 6];
    let slopes = c
        .days
        .iter()
        .enumerate()
        .map(|(d, name)| {
            let o = c.map.ng + N_SLOPE * d;
            let at: [f64; 6] = std::array::from_fn(|l| c.f.th[o + l]);
            let sigma: [f64; 6] = std::array::from_fn(|l| sig.at(o + l).0);
            let r = c.refs[d];
            let abs = [
                at[0] - at[2] * r[0] - at[3] * r[1],
                at[1] - at[4] * r[0] - at[5] * r[1],
                at[2],
                at[3],
                at[4],
                at[5],
            ];
            for l in 0..6 {
                mean_abs[l] += abs[l] / c.days.len() as f64;
            }
            DaySlope {
                day: name.clone(),
                runs: c.day.iter().filter(|&&x| x == d).count(),
                reference: r,
                at_reference: at,
                sigma,
                table_slope: abs,
            }
        })
        .collect();
    (slopes, mean_abs)
}

/// Each run's residual and ratio before (nominal) and after (the chosen
/// decay and parameters, and those fitted without it), and its figure.
fn run_rows(c: &Chosen) -> (Vec<RunRow>, Vec<RunFigure>) {
    let (layout, series, day, refs, delay, map, f) = (c.layout, c.series, c.day, c.refs, c.delay, c.map, c.f);
    let (nt, mi) = (layout.len(), f.mi);
    (0..series.len())
        .into_par_iter()
        .map(|r| {
            let s = &series[r];
            let d0 = design(s, layout, None, delay[r], SEGMENT_S, refs[day[r]]);
            let d1 = if mi == 0 {
                d0.clone()
            } else {
                design(s, layout, decay(mi), delay[r], SEGMENT_S, refs[day[r]])
            };
            let dh = if f.loo[r].0 == mi {
                d1.clone()
            } else {
                design(s, layout, decay(f.loo[r].0), delay[r], SEGMENT_S, refs[day[r]])
            };
            let th0 = nominal_local(nt);
            let th1 = map.local(&f.th, day[r]);
            let thh = map.local(&f.loo[r].1, day[r]);
            let (rb, ab) = window_rms(&d0, &th0);
            let (ra, aa) = window_rms(&d1, &th1);
            let (rh, _) = window_rms(&dh, &thh);
            let (kb, kbs) = run_ratio(&d0, &th0, nt);
            let (ka, kas) = run_ratio(&d1, &th1, nt);
            let figure = super::figures::run_figure(s, &d0, &d1, &th0, &th1);
            let row = RunRow {
                run: s.name.clone(),
                day: s.day.clone(),
                delay_s: delay[r],
                saturated_lines: s.saturated,
                camera_lag_s: s.camera_lag,
                glitches: s.glitches,
                residual_before: rb,
                residual_after: ra,
                residual_held_out: rh,
                residual_axis_before: ab,
                residual_axis_after: aa,
                ratio_before: kb,
                ratio_before_sigma: kbs,
                ratio_after: ka,
                ratio_after_sigma: kas,
                held_out_improved: f.held_out[r] < c.nom[r],
            };
            (row, figure)
        })
        .unzip()
}

/// The effects a finding may name: ≥ 5σ from nominal, within bounds, on a
/// fit that lowers the held-out residual of most runs.
fn name_effects(fit: &mut ThrustFit, layout: &Layout) {
    let most = 2 * fit.held_out.0 > fit.held_out.1;
    if !most {
        return;
    }
    let ok = |g: &GroupScale| g.z.abs() >= MIN_Z_HONEST && (SCALE_BOUNDS.0..=SCALE_BOUNDS.1).contains(&g.k);
    for g in fit.groups.iter().filter(|g| ok(g)) {
        match fit.form {
            Form::Scale => fit.effects.push(Effect::ThrustScale { k: g.k }),
            Form::Axis => fit.effects.push(Effect::ThrustAxisScale {
                axis: if g.group == "x" {
                    crate::effects::ThrustAxis::X
                } else {
                    crate::effects::ThrustAxis::Y
                },
                k: g.k,
            }),
            _ => {
                for &t in &g.thrusters {
                    fit.effects.push(Effect::ThrusterScale { thruster: t, k: g.k });
                }
            }
        }
    }
    let _ = layout;
    if fit.m > 0.0 && fit.m <= MAX_DECAY && fit.m / fit.m_sigma >= MIN_Z_HONEST {
        fit.effects.push(Effect::ThrustValveDecay { m: fit.m, n0: fit.n0 });
    }
    for d in &fit.days {
        let z = |l: usize| d.at_reference[l].abs() / d.sigma[l];
        let constant = z(0) >= MIN_Z_HONEST || z(1) >= MIN_Z_HONEST;
        let gradient = (2..6).any(|l| z(l) >= MIN_Z_HONEST);
        let inside = d.at_reference[0].hypot(d.at_reference[1]) <= MAX_SLOPE;
        if (constant || gradient) && inside {
            let a = if gradient {
                d.table_slope
            } else {
                [d.at_reference[0], d.at_reference[1], 0.0, 0.0, 0.0, 0.0]
            };
            fit.effects.push(Effect::TableSlope {
                gx: a[0],
                gy: a[1],
                gxx: a[2],
                gxy: a[3],
                gyx: a[4],
                gyy: a[5],
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::runs::run_delay;
    use super::super::series::Design;
    use super::*;
    use crate::math::{Vec2, rotate};
    use crate::thrusters::allocation::MAX_THRUSTERS;

    fn red() -> Layout {
        Layout::from_params(&Params::load(std::path::Path::new("params/spot/red.toml")).unwrap()).unwrap()
    }

    /// A run whose system CM moves under thrusters 1 (−x) and 3 (+y) at
    /// scales 0.8 and 1.1, duty cycles varying, the base turning, a
    /// constant table gravity g, the pose `lag` s behind the command:
    /// integrated independently with 1 ms steps.
    fn synthetic(phase: f64, lag: f64, g: [f64; 2]) -> RunSeries {
        let l = red();
        let mass = 12.0;
        let (dt_line, n_lines) = (0.05, 1400);
        let t_line: Vec<f64> = (0..=n_lines).map(|k| k as f64 * dt_line).collect();
        let duty: Vec<[f64; MAX_THRUSTERS]> = t_line[..n_lines]
            .iter()
            .map(|&t| {
                let mut d = [0.0; MAX_THRUSTERS];
                d[0] = 0.5 + 0.4 * (0.31 * t + phase).sin();
                d[2] = 0.5 + 0.4 * (0.23 * t + 2.0 * phase).cos();
                d
            })
            .collect();
        let theta: Vec<f64> = t_line[..n_lines]
            .iter()
            .map(|&t| 3.0 + 0.3 * (0.05 * t + phase).sin())
            .collect();
        let acc = |t: f64| -> Vec2 {
            let k = ((t / dt_line).floor() as usize).min(n_lines - 1);
            let mut f = Vec2::zeros();
            for (i, s) in [(0, 0.8), (2, 1.1)] {
                f += l.direction[i] * (l.force[i] * s * duty[k][i]);
            }
            rotate(theta[k], f) / mass + Vec2::new(g[0], g[1])
        };
        // 6.25e-4 s steps: the lines, the stamps and the lag fall on steps.
        let h = 6.25e-4;
        let (mut x, mut v) = (Vec2::new(2.5, 1.2), Vec2::new(0.001, -0.002));
        let mut path = vec![(0.0, x)];
        let mut t = 0.0;
        while t < t_line[n_lines - 1] {
            let a = acc(t + 0.5 * h);
            x += v * h + a * (0.5 * h * h);
            v += a * h;
            t += h;
            path.push((t, x));
        }
        let s: Vec<f64> = (12..(n_lines - 10))
            .map(|k| k as f64 * dt_line * 1.25)
            .filter(|s| *s < 68.0)
            .collect();
        let at = |s: f64| path[((s - lag) / h).round() as usize].1;
        RunSeries {
            name: format!("run{phase}"),
            day: "d".into(),
            mass,
            t_line,
            theta,
            duty,
            saturated: 0,
            camera_lag: 0.0,
            glitches: 0,
            cm: [
                s.iter().map(|&q| at(q).x).collect(),
                s.iter().map(|&q| at(q).y).collect(),
            ],
            s,
            att: Vec::new(),
            i0: 0.2,
            nq: 0,
        }
    }

    /// Newton's second law for the system CM under the allocated thrust:
    /// the multiple-shooting design of independently integrated runs gives
    /// back the two thrusters' scales, the table gravity and the delay.
    #[test]
    fn known_scales_slope_and_delay_are_recovered() {
        let l = red();
        let g = [1.0e-3, -6.0e-4];
        let runs: Vec<RunSeries> = [0.0, 1.0, 2.0].iter().map(|&p| synthetic(p, 0.2, g)).collect();
        let r = [2.5, 1.2];
        let d = run_delay(&runs[0], &l, r);
        assert!((d - 0.2).abs() < 1e-9, "delay {d}");
        let des: Vec<Design> = runs.iter().map(|s| design(s, &l, None, 0.2, SEGMENT_S, r)).collect();
        let refs: Vec<(&Normal, usize)> = des.iter().map(|x| (&x.total, 0)).collect();
        let map = Map::new(Form::Thruster, &l, 1);
        let th = map.fit(&refs, &|_| true).unwrap();
        assert!((th[0] - 0.8).abs() < 2e-3, "thruster 1: {}", th[0]);
        assert!((th[2] - 1.1).abs() < 2e-3, "thruster 3: {}", th[2]);
        assert!(
            (th[8] - g[0]).abs() < 2e-5 && (th[9] - g[1]).abs() < 2e-5,
            "g {} {}",
            th[8],
            th[9]
        );
        // The fitted model leaves a tiny acceleration residual, the nominal one not.
        let (after, _) = window_rms(&des[0], &map.local(&th, 0));
        let (before, _) = window_rms(&des[0], &nominal_local(l.len()));
        assert!(after < 0.01 * before, "{after} vs {before}");
        let (k, _) = run_ratio(&des[0], &map.local(&th, 0), l.len());
        assert!((k - 1.0).abs() < 1e-3, "{k}");
    }
}
