//! Tables of the alternate analysis: a CSV per run (recorded against
//! integrated, every torque choice), the RMS errors, and the comparison of
//! the torque choices that tests the thesis's finding.

use super::fit::FitResult;
use super::folder::{Choice, FolderIntegration, RunIntegration};
use crate::io::atomic_write;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;

fn num(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { String::new() }
}

/// Per-run CSV: t, recorded base x/y/θ (filled), a `vision_filled` flag, the
/// recorded joints, then per choice the integrated base x/y/θ and joints
/// (empty before line 101).
pub fn run_csv(r: &RunIntegration) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut h = vec![
        "t_s".to_string(),
        "base_x_m".into(),
        "base_y_m".into(),
        "theta_rad".into(),
        "vision_filled".into(),
    ];
    for j in &r.free_joints {
        h.push(format!("q{j}_rad"));
    }
    for c in &r.results {
        let n = c.choice.name();
        h.push(format!("{n}_base_x_m"));
        h.push(format!("{n}_base_y_m"));
        h.push(format!("{n}_theta_rad"));
        for j in &r.free_joints {
            h.push(format!("{n}_q{j}_rad"));
        }
    }
    w.write_record(&h)?;
    for i in 0..r.t.len() {
        let mut row = vec![
            num(r.t[i]),
            num(r.base_filled[0][i]),
            num(r.base_filled[1][i]),
            num(r.base_filled[2][i]),
            (r.filled[i] as u8).to_string(),
        ];
        row.extend(r.q.iter().map(|q| num(q[i])));
        for c in &r.results {
            let tr = &c.trajectory;
            let k = i.checked_sub(tr.first);
            let get = |v: &Vec<f64>| k.and_then(|k| v.get(k)).copied().unwrap_or(f64::NAN);
            row.push(num(get(&tr.base[0])));
            row.push(num(get(&tr.base[1])));
            row.push(num(get(&tr.base[2])));
            for q in &tr.q {
                row.push(num(get(q)));
            }
        }
        w.write_record(&row)?;
    }
    Ok(w.into_inner()?)
}

/// Summary CSV: run, choice, channel, RMS error.
pub fn summary_csv(f: &FolderIntegration) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["run", "torque", "channel", "unit", "rms_error"])?;
    for r in &f.runs {
        for c in &r.results {
            for (ch, v) in &c.rms {
                let unit = if ch.starts_with("base_") { "m" } else { "rad" };
                w.write_record([r.name.as_str(), c.choice.name(), ch.as_str(), unit, &num(*v)])?;
            }
        }
    }
    Ok(w.into_inner()?)
}

/// The upper median of the finite values (NaN when none).
use crate::stats::robust::upper_median as median;

/// Median joint RMS error of a choice over the runs (rad).
pub fn median_joint_error(f: &FolderIntegration, choice: Choice) -> f64 {
    median(
        f.runs
            .iter()
            .filter_map(|r| r.results.iter().find(|c| c.choice == choice))
            .map(|c| c.rms_joints)
            .collect(),
    )
}

/// Sentences that state, in numbers, which torque model reproduces the motion.
pub fn verdict(f: &FolderIntegration) -> Vec<String> {
    let mut out = Vec::new();
    let mut ranked: Vec<(Choice, f64)> = [Choice::Measured, Choice::Pd, Choice::Fitted]
        .into_iter()
        .map(|c| (c, median_joint_error(f, c)))
        .filter(|(_, e)| e.is_finite())
        .collect();
    ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((best, e)) = ranked.first() {
        out.push(format!(
            "Joint angles, median RMS error over {} runs: {}. The {} torques reproduce the motion best ({:.4} rad).",
            f.runs.len(),
            ranked
                .iter()
                .map(|(c, e)| format!("{} {:.4} rad", c.name(), e))
                .collect::<Vec<_>>()
                .join(", "),
            best.name(),
            e
        ));
    }
    let m = median_joint_error(f, Choice::Measured);
    let envelope = median(f.runs.iter().filter_map(|r| r.noise_envelope).collect());
    // Measured torques reproduce the motion when their error is what the
    // current sensors' noise explains (with a floor of 0.05 rad for the
    // linear interpolation of currents between lines).
    let tolerated = (3.0 * envelope).max(0.05);
    if m.is_finite() && envelope.is_finite() {
        if m > tolerated {
            out.push(format!(
                "The measured torques do not reproduce the motion: they leave {m:.4} rad, {:.1}× what the current sensors' noise explains ({envelope:.4} rad, Monte Carlo), as the thesis found.",
                m / envelope.max(1e-12)
            ));
        } else {
            out.push(format!(
                "The measured torques reproduce the motion within what the current sensors' noise explains: {m:.4} rad against {envelope:.4} rad from the noise alone (open-loop integration accumulates that noise; the fitted law does not, having feedback)."
            ));
        }
    }
    let scales: Vec<&FitResult> = f.runs.iter().filter_map(|r| r.torque_scale.as_ref()).collect();
    if !scales.is_empty() && m.is_finite() && m > tolerated {
        let v: Vec<f64> = scales.iter().map(|s| s.params[0].value).collect();
        let s = median(v.clone());
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let scaled_rms = median(scales.iter().map(|s| s.rms).collect());
        if scaled_rms <= tolerated {
            out.push(format!(
                "Scaling the recorded torques by {s:.3} (per run {lo:.3}–{hi:.3}) reproduces the motion ({scaled_rms:.4} rad): the recorded torques read {} by {:.0} %, as a torque constant {} than the nominal one, or clipped current readings, would make them.",
                if s > 1.0 { "low" } else { "high" },
                100.0 * (s - 1.0).abs() / s.max(1.0),
                if s > 1.0 { "higher" } else { "lower" }
            ));
        } else {
            out.push(format!(
                "No single scale on the recorded torques reproduces the motion (the best, {s:.3}, still leaves {scaled_rms:.4} rad): the mismatch is not a torque-constant error alone; friction, saturated current readings or another unmodelled term acts (`spacearm diagnose` separates them)."
            ));
        }
    }
    let gains: Vec<&RunIntegration> = f.runs.iter().filter(|r| r.fit.is_some()).collect();
    if !gains.is_empty() {
        let names: Vec<String> = gains[0]
            .fit
            .as_ref()
            .unwrap()
            .params
            .iter()
            .map(|p| p.name.clone())
            .collect();
        let med: Vec<String> = names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                let v = median(
                    gains
                        .iter()
                        .map(|r| {
                            r.fit
                                .as_ref()
                                .unwrap()
                                .params
                                .get(k)
                                .map(|p| p.value)
                                .unwrap_or(f64::NAN)
                        })
                        .collect(),
                );
                let s = median(
                    gains
                        .iter()
                        .map(|r| {
                            r.fit
                                .as_ref()
                                .unwrap()
                                .params
                                .get(k)
                                .map(|p| p.sigma)
                                .unwrap_or(f64::NAN)
                        })
                        .collect(),
                );
                format!("{n} = {v:.3} ± {s:.3}")
            })
            .collect();
        let limited = gains.iter().filter(|r| r.fit_limited).count();
        let saturation = match limited {
            0 => "no run needed a torque limit (the data does not saturate)".to_string(),
            l if l == gains.len() => format!("a torque limit was kept in all {l} runs (the data saturates)"),
            l => format!(
                "a torque limit was kept in {l} of {} runs (those saturate)",
                gains.len()
            ),
        };
        out.push(format!(
            "Fitted PD law (medians over runs, ± the median one-sigma uncertainty): {}; {saturation}.",
            med.join(", "),
        ));
        // A fit with fewer than ten residuals per parameter, or a gain whose
        // uncertainty exceeds its value, is not determined by the run (too
        // little motion, or too few lines after line 101).
        let loose: Vec<String> = gains
            .iter()
            .filter(|r| {
                r.fit.as_ref().is_some_and(|f| {
                    f.n < 10 * f.params.len() || f.params.iter().any(|p| p.sigma.is_nan() || p.sigma > p.value.abs())
                })
            })
            .map(|r| r.name.clone())
            .collect();
        if !loose.is_empty() {
            out.push(format!(
                "Warning: the PD fit is not determined in {} run(s) ({}): the run holds too little motion after line 101 to fit the law (fewer than ten residuals per gain, or a gain less certain than its size); its fitted results say little.",
                loose.len(),
                loose.join(", ")
            ));
        }
    }
    out
}

/// Markdown summary with the comparison table.
pub fn summary_markdown(title: &str, f: &FolderIntegration) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {title}: integrated against recorded positions (thesis §4.6)\n");
    for v in verdict(f) {
        let _ = writeln!(s, "{v}\n");
    }
    let choices: Vec<Choice> = f
        .runs
        .first()
        .map(|r| r.results.iter().map(|c| c.choice).collect())
        .unwrap_or_default();
    let _ = writeln!(s, "## RMS joint-angle error per run (rad)\n");
    let _ = writeln!(
        s,
        "| run | {} | torque scale | fitted law |",
        choices.iter().map(|c| c.name()).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(s, "|---|{}---:|---|", "---:|".repeat(choices.len()));
    for r in &f.runs {
        let errs: Vec<String> = r.results.iter().map(|c| format!("{:.4}", c.rms_joints)).collect();
        let scale = r
            .torque_scale
            .as_ref()
            .map(|s| format!("{:.3} ± {:.3}", s.params[0].value, s.params[0].sigma))
            .unwrap_or_else(|| "—".into());
        let law = r
            .fit
            .as_ref()
            .map(|f| {
                f.params
                    .iter()
                    .map(|p| format!("{} {:.3}±{:.3}", p.name, p.value, p.sigma))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_else(|| "—".into());
        let _ = writeln!(s, "| {} | {} | {scale} | {law} |", r.name, errs.join(" | "));
    }
    let _ = writeln!(s, "\n## RMS error per channel (medians over runs)\n");
    let _ = writeln!(s, "| torque | channel | RMS error |\n|---|---|---:|");
    for &c in &choices {
        if let Some(first) = f.runs.first().and_then(|r| r.results.iter().find(|x| x.choice == c)) {
            for (k, (ch, _)) in first.rms.iter().enumerate() {
                let m = median(
                    f.runs
                        .iter()
                        .filter_map(|r| r.results.iter().find(|x| x.choice == c))
                        .map(|x| x.rms[k].1)
                        .collect(),
                );
                let unit = if ch.starts_with("base_") { "m" } else { "rad" };
                let _ = writeln!(s, "| {} | {ch} | {m:.4} {unit} |", c.name());
            }
        }
    }
    s
}

/// Write the CSVs and summaries.
pub fn write_tables(dir: &Path, title: &str, f: &FolderIntegration) -> anyhow::Result<()> {
    crate::io::create_dir_all(dir)?;
    for r in &f.runs {
        let p = dir.join(format!("{}.csv", crate::recording::file_safe_name(&r.name)));
        atomic_write(&p, &run_csv(r)?).with_context(|| format!("cannot write {}", p.display()))?;
    }
    atomic_write(&dir.join("summary.csv"), &summary_csv(f)?)?;
    let md = summary_markdown(title, f) + &crate::analysis::output::skipped_section(&f.failures);
    atomic_write(&dir.join("summary.md"), md.as_bytes())?;
    let json = serde_json::json!({
        "verdict": verdict(f),
        "runs": f.runs.iter().map(|r| serde_json::json!({
            "run": r.name,
            "q_ss": r.q_ss,
            "rms": r.results.iter().map(|c| serde_json::json!({"torque": c.choice.name(), "rms_joints": c.rms_joints, "channels": c.rms})).collect::<Vec<_>>(),
            "fit": r.fit,
            "fit_limited": r.fit_limited,
            "torque_scale": r.torque_scale,
            "current_noise_envelope_rad": r.noise_envelope,
            "current_noise_envelopes": r.noise_envelopes.iter().map(|(c, v)| serde_json::json!({"channel": c, "rms": v})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    atomic_write(
        &dir.join("summary.json"),
        (serde_json::to_string_pretty(&json)? + "\n").as_bytes(),
    )?;
    Ok(())
}
