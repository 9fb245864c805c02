//! A folder: the runs pooled with a jackknife, and the folder's texts.

use super::*;
use serde::Serialize;
use std::fmt::Write as _;

/// The ratio over all measured runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledThrust {
    /// Measured runs pooled.
    pub runs: usize,
    /// A common slope at a common delay, each run with its own block
    /// intercepts; σ from a jackknife over runs.
    pub acceleration: RatioFit,
    /// The velocity change, pooled the same way at the pooled delay.
    pub velocity_change: Option<RatioFit>,
    /// The mean of the runs' ratios.
    pub mean_of_runs: f64,
    /// Its standard error, sd / √runs.
    pub mean_of_runs_sigma: f64,
    /// The runs' scatter about the pooled ratio in units of their own σ:
    /// Σ((ratioᵣ − pooled)/σᵣ)² / (runs − 1). About 1 when the runs agree
    /// within their σ; far above 1 when the thrust delivered differs from
    /// run to run by more than each run's error (then the jackknife σ, which
    /// sees that scatter, is the one to use).
    pub scatter_chi2_per_dof: f64,
    /// The pooled ratio with other fit windows.
    pub window_sensitivity: Vec<Sensitivity>,
}

/// The delay with its σ as text; a σ below the grid step says so.
pub fn delay_text(a: &RatioFit, step: f64) -> String {
    if a.delay_sigma_s.is_finite() && a.delay_sigma_s < step {
        format!("{:.3} ± <{step} s", a.delay_s)
    } else if a.delay_sigma_s.is_finite() {
        format!("{:.3} ± {:.3} s", a.delay_s, a.delay_sigma_s)
    } else {
        format!("{:.3} s", a.delay_s)
    }
}

/// Pool the measured runs: the runs' summed sums are the units of a common
/// fit, and of the jackknife over runs (None with fewer than 2 measured runs).
pub fn pool(runs: &[RunThrust], opt: &ThrustOptions) -> Option<PooledThrust> {
    let measured: Vec<&RunThrust> = runs.iter().filter(|r| r.pooled()).collect();
    if measured.len() < 2 {
        return None;
    }
    let delays = opt.delays();
    let per_run = |c: &dyn Fn(&RunThrust) -> Option<&Comparison>| -> (Comparison, Vec<Vec<Centred>>) {
        // One unit per run: its blocks' centred sums added.
        let mut units = Vec::new();
        let mut raw = Vec::new();
        for r in &measured {
            let Some(cmp) = c(r) else { continue };
            let cen = cmp.centred();
            let mut u = vec![Centred::default(); delays.len()];
            for b in &cen {
                for (t, x) in u.iter_mut().zip(b) {
                    *t += *x;
                }
            }
            units.push(u);
            raw.extend(cmp.raw.iter().cloned());
        }
        (Comparison { raw }, units)
    };
    let (acmp, aunits) = per_run(&|r| Some(&r.parts.acceleration));
    let (acc, d) = fit(&acmp, &aunits, &delays, None, Spread::Jackknife, "m/s²")?;
    let (vcmp, vunits) = per_run(&|r| Some(&r.parts.velocity));
    let velocity_change = fit(&vcmp, &vunits, &delays, Some(d), Spread::Jackknife, "m/s").map(|x| x.0);
    let ratios: Vec<f64> = measured.iter().filter_map(|r| r.ratio().map(|f| f.ratio)).collect();
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let chi2: f64 = measured
        .iter()
        .filter_map(|r| r.ratio())
        .map(|f| ((f.ratio - acc.ratio) / f.ratio_sigma).powi(2))
        .sum::<f64>()
        / (ratios.len() as f64 - 1.0);
    let window_sensitivity = opt
        .sensitivity_windows
        .iter()
        .enumerate()
        .map(|(k, &wd)| {
            let (c, u) = per_run(&|r| r.parts.sensitivity.get(k));
            let f = fit(&c, &u, &delays, None, Spread::Jackknife, "m/s²").map(|x| x.0);
            Sensitivity {
                window_s: wd,
                ratio: f.as_ref().map_or(f64::NAN, |f| f.ratio),
                delay_s: f.as_ref().map_or(f64::NAN, |f| f.delay_s),
            }
        })
        .collect();
    Some(PooledThrust {
        runs: measured.len(),
        acceleration: acc,
        velocity_change,
        mean_of_runs: mean,
        mean_of_runs_sigma: std_dev(&ratios) / (ratios.len() as f64).sqrt(),
        scatter_chi2_per_dof: chi2,
        window_sensitivity,
    })
}

/// The thrust check of a folder.
#[derive(Debug, Clone, Serialize)]
pub struct FolderThrust {
    /// How the time stamps were handled ([`TIME_BASE`]).
    pub time_base: String,
    /// The method, in words.
    pub method: String,
    /// The minimum for a measured ratio, in words.
    pub minimum: String,
    /// The choices.
    pub options: ThrustOptions,
    /// Every run that went through the check, in file order.
    pub runs: Vec<RunThrust>,
    /// The pooled ratio (at least 2 measured runs).
    pub pooled: Option<PooledThrust>,
}

/// The method in words.
pub fn method_text(opt: &ThrustOptions) -> String {
    format!(
        "The system CM from the position system's base pose and the joint angles; its acceleration from local quadratics in time over {} s windows of fresh poses; the commanded force over the total mass M through the same fits; the ratio delivered/commanded is the least-squares slope of observed on commanded, x and y pooled, with an intercept per axis and {} s block (a steady disturbance such as the table's tilt); the delay of the observed behind the command searched over 0-{} s in {} s steps; σ from a block bootstrap of the {} s blocks ({} resamplings) within a run, and from a jackknife over runs for the pooled ratio. The velocity change over {} s against the integral of F/M is compared the same way at the acceleration's delay.",
        opt.window, opt.block, opt.max_delay, opt.delay_step, opt.block, opt.bootstrap, opt.velocity_span
    )
}

impl FolderThrust {
    /// Put the runs together and pool them.
    pub fn new(runs: Vec<RunThrust>, opt: &ThrustOptions) -> FolderThrust {
        let pooled = pool(&runs, opt);
        FolderThrust {
            time_base: TIME_BASE.into(),
            method: method_text(opt),
            minimum: opt.minimum_text(),
            options: opt.clone(),
            runs,
            pooled,
        }
    }

    /// Leave out of the pool the runs another check set aside (run name,
    /// reason), and pool again: they stay in the tables, flagged.
    pub fn set_aside(&mut self, runs: &[(String, String)], opt: &ThrustOptions) {
        for r in self.runs.iter_mut() {
            if let Some((_, why)) = runs.iter().find(|(n, _)| *n == r.name) {
                r.set_aside = Some(why.clone());
            }
        }
        self.pooled = pool(&self.runs, opt);
    }

    /// `thrust.json`.
    pub fn json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let Some(o) = v.as_object_mut() {
            o.insert(
                crate::io::WRITTEN_BY.into(),
                serde_json::Value::String(crate::io::written_by("analyze")),
            );
        }
        v
    }

    /// One terminal line per run, then the pooled ratio.
    pub fn summary_lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let width = self.runs.iter().map(|r| r.name.chars().count()).max().unwrap_or(0);
        for r in &self.runs {
            let line = match r.ratio() {
                Some(a) => format!(
                    "ratio {:.3} ± {:.3}, delay {}; Δv over {} s: {}",
                    a.ratio,
                    a.ratio_sigma,
                    delay_text(a, self.options.delay_step),
                    self.options.velocity_span,
                    r.velocity_change
                        .as_ref()
                        .map_or("—".into(), |v| format!("{:.3} ± {:.3}", v.ratio, v.ratio_sigma))
                ),
                None => match &r.phase {
                    Some(p) => format!("{} ({:.1} s of controlled phase)", r.status.text(), p.duration),
                    None => format!("{}: {}", r.status.text(), r.note),
                },
            };
            let aside = r
                .set_aside
                .as_ref()
                .map_or(String::new(), |w| format!("; set aside from the pool: {w}"));
            out.push(format!("{:<width$}  {line}{aside}", r.name));
        }
        match &self.pooled {
            Some(p) => out.push(format!(
                "pooled over {} runs: ratio {:.3} ± {:.3} (jackknife over runs), delay {}; mean of runs {:.3} ± {:.3}; scatter of the runs {:.1} × their own σ² (χ²/dof)",
                p.runs,
                p.acceleration.ratio,
                p.acceleration.ratio_sigma,
                delay_text(&p.acceleration, self.options.delay_step),
                p.mean_of_runs,
                p.mean_of_runs_sigma,
                p.scatter_chi2_per_dof
            )),
            None => out.push(format!(
                "no pooled ratio: {} run(s) measured (at least 2 are pooled)",
                self.runs.iter().filter(|r| r.pooled()).count()
            )),
        }
        out
    }

    /// The Markdown section of `summary.md`.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "## The thruster-controlled phase: thrust delivered against thrust commanded\n"
        );
        let _ = writeln!(
            s,
            "These runs record no motor current but the commanded thruster wrench: the system CM acceleration observed by the position system is compared with the commanded force divided by the total mass M (Table frame). {}\n",
            self.method
        );
        let _ = writeln!(s, "**Time stamps.** {}\n", self.time_base);
        let _ = writeln!(s, "**Minimum.** A ratio is given for {}.\n", self.minimum);
        let _ = writeln!(
            s,
            "| run | status | phase (s) | fresh poses | glitches | windows (outliers) | ratio ± σ | delay ± σ | ratio at 0 s | residual RMS (m/s²) | explained | Δv ratio ± σ | p99 force obs / cmd (N) | mean line step (s) |"
        );
        let _ = writeln!(
            s,
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        let f = |v: f64, p: usize| {
            if v.is_finite() {
                format!("{v:.p$}")
            } else {
                "—".into()
            }
        };
        for r in &self.runs {
            let (ph, fp) = r.phase.as_ref().map_or(("—".into(), "—".into()), |p| {
                (f(p.duration, 1), p.fresh_poses.to_string())
            });
            let a = r.ratio();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.name,
                match &r.set_aside {
                    Some(_) => format!("{}, set aside from the pool", r.status.text()),
                    None => r.status.text().to_string(),
                },
                ph,
                fp,
                r.rejected_poses,
                r.windows,
                r.trimmed_windows,
                a.map_or("—".into(), |a| format!("{} ± {}", f(a.ratio, 3), f(a.ratio_sigma, 3))),
                a.map_or("—".into(), |a| delay_text(a, self.options.delay_step)),
                a.map_or("—".into(), |a| f(a.ratio_at_zero_delay, 3)),
                a.map_or("—".into(), |a| f(a.residual_rms, 4)),
                a.map_or("—".into(), |a| f(a.explained, 2)),
                r.velocity_change
                    .as_ref()
                    .filter(|_| a.is_some())
                    .map_or("—".into(), |v| format!("{} ± {}", f(v.ratio, 3), f(v.ratio_sigma, 3))),
                r.force_p99_n.filter(|_| a.is_some()).map_or("—".into(), |p| format!(
                    "{} / {}",
                    f(p[0], 3),
                    f(p[1], 3)
                )),
                f(r.line_step_mean_s, 4),
            );
        }
        let _ = writeln!(s);
        let aside: Vec<String> = self
            .runs
            .iter()
            .filter_map(|r| r.set_aside.as_ref().map(|w| format!("{} ({w})", r.name)))
            .collect();
        if !aside.is_empty() {
            let _ = writeln!(
                s,
                "**Set aside from the pool**, though listed above: {}.\n",
                aside.join("; ")
            );
        }
        match &self.pooled {
            Some(p) => {
                let _ = writeln!(
                    s,
                    "**Pooled** over {} measured runs (a common ratio at a common delay, each run with its own intercepts; σ from a jackknife over runs): ratio **{} ± {}** at a delay of {}; the mean of the runs' ratios is {} ± {}; the runs scatter about the pooled ratio by {} times their own σ² (χ²/dof; 1 if they agreed within their errors); the velocity change gives {}.",
                    p.runs,
                    f(p.acceleration.ratio, 3),
                    f(p.acceleration.ratio_sigma, 3),
                    delay_text(&p.acceleration, self.options.delay_step),
                    f(p.mean_of_runs, 3),
                    f(p.mean_of_runs_sigma, 3),
                    f(p.scatter_chi2_per_dof, 1),
                    p.velocity_change.as_ref().map_or("—".into(), |v| format!(
                        "{} ± {}",
                        f(v.ratio, 3),
                        f(v.ratio_sigma, 3)
                    ))
                );
                let sens: Vec<String> = p
                    .window_sensitivity
                    .iter()
                    .map(|w| format!("{} with a {} s window", f(w.ratio, 3), w.window_s))
                    .collect();
                if !sens.is_empty() {
                    let _ = writeln!(
                        s,
                        "With other fit windows the pooled ratio is {} ({} with the {} s window above).",
                        sens.join(", "),
                        f(p.acceleration.ratio, 3),
                        self.options.window
                    );
                }
            }
            None => {
                let _ = writeln!(
                    s,
                    "No pooled ratio: {} run(s) measured (at least 2 are pooled).",
                    self.runs.iter().filter(|r| r.ratio().is_some()).count()
                );
            }
        }
        let notes: Vec<&RunThrust> = self.runs.iter().filter(|r| r.ratio().is_none()).collect();
        if !notes.is_empty() {
            let _ = writeln!(s, "\nRuns not measured:\n");
            for r in notes {
                let _ = writeln!(s, "- `{}`: {}", r.name, r.note);
            }
        }
        s
    }
}
