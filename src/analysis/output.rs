//! Tables written by `spacearm analyze`: a tidy CSV per run, a summary in
//! CSV and Markdown, and COLUMNS.md documenting every column. Missing values
//! are empty fields. All files are written atomically.

use super::RunAnalysis;
use super::stats::ChannelStats;
use crate::io::atomic_write;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;

fn num(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { String::new() }
}

/// The per-run CSV: one row per sample.
pub fn run_csv(a: &RunAnalysis) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["t_s".into()];
    for j in 0..a.q.len() {
        header.push(format!("q{}_rad", j + 1));
    }
    for &j in &a.free_joints {
        header.push(format!("q{j}_dot_rad_s"));
    }
    header.push("theta_dot_gyro_rad_s".into());
    header.push("theta_dot_vision_rad_s".into());
    header.push("cm_vx_vision_m_s".into());
    header.push("cm_vy_vision_m_s".into());
    for &j in &a.free_joints {
        header.push(format!("tau{j}_N_m"));
    }
    header.push("thrust_N".into());
    for c in &a.channels {
        let u = unit_suffix(&c.unit);
        header.push(format!("{}_observed_{u}", c.id));
        header.push(format!("{}_calculated_{u}", c.id));
    }
    w.write_record(&header)?;
    for i in 0..a.t.len() {
        let mut row: Vec<String> = vec![num(a.t[i])];
        row.extend(a.q.iter().map(|q| num(q[i])));
        row.extend(a.q_dot.iter().map(|q| num(q[i])));
        row.push(num(a.theta_dot[i]));
        row.push(num(a.theta_dot_vision[i]));
        row.push(num(a.cm_velocity_vision[0][i]));
        row.push(num(a.cm_velocity_vision[1][i]));
        row.extend(a.torque.iter().map(|q| num(q[i])));
        row.push(num(a.thrust[i]));
        for c in &a.channels {
            row.push(num(c.observed[i]));
            row.push(num(c.calculated[i]));
        }
        w.write_record(&row)?;
    }
    Ok(w.into_inner()?)
}

fn unit_suffix(u: &str) -> &'static str {
    match u {
        "m/s²" => "m_s2",
        "rad/s²" => "rad_s2",
        _ => "si",
    }
}

/// The summary table as CSV.
pub fn summary_csv(rows: &[ChannelStats]) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "run",
        "channel",
        "unit",
        "samples",
        "rms_observed",
        "rms_calculated",
        "rms_difference",
        "rms_difference_quiet",
        "mean_difference",
        "correlation",
        "slope",
        "peak_observed",
        "peak_observed_t_s",
        "peak_calculated",
        "peak_calculated_t_s",
    ])?;
    for r in rows {
        w.write_record([
            r.run.clone(),
            r.channel.clone(),
            r.unit.clone(),
            r.samples.to_string(),
            num(r.rms_observed),
            num(r.rms_calculated),
            num(r.rms_difference),
            num(r.rms_difference_quiet),
            num(r.mean_difference),
            num(r.correlation),
            num(r.slope),
            num(r.peak_observed),
            num(r.peak_observed_t),
            num(r.peak_calculated),
            num(r.peak_calculated_t),
        ])?;
    }
    Ok(w.into_inner()?)
}

fn g4(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// A Markdown section listing the runs that could not be used and why
/// (empty when there are none).
pub fn skipped_section(skipped: &[(std::path::PathBuf, String)]) -> String {
    if skipped.is_empty() {
        return String::new();
    }
    let mut s = format!("\n## Skipped runs\n\n{} run(s) could not be used:\n\n", skipped.len());
    // Runs skipped for the same reason (copies of one run) share a line.
    for line in crate::recording::folder::group_failures(skipped) {
        let _ = writeln!(s, "- {line}");
    }
    s
}

/// The physically impossible samples taken out of the runs, as Markdown
/// (empty when there are none).
pub fn glitches_section(glitches: &[crate::recording::glitch::Glitch]) -> String {
    if glitches.is_empty() {
        return String::new();
    }
    let mut s = format!(
        "\n## Physically impossible samples\n\n{} stretch(es) of lines show what no motion of the vehicle can produce (spacearm's glitch checks: src/recording/glitch/); they were taken out before the analysis, which does not use them:\n\n",
        glitches.len()
    );
    for g in glitches {
        let _ = writeln!(s, "- {}", g.describe());
    }
    s
}

/// The summary table as Markdown.
pub fn summary_markdown(title: &str, rows: &[ChannelStats]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {title}\n");
    let _ = writeln!(
        s,
        "Per run and channel: RMS of observed, of calculated and of their difference (over the whole run, and before the maneuver as the noise level), the correlation, the least-squares slope of observed on calculated, and the peaks with their times (s from line 101).\n"
    );
    let _ = writeln!(
        s,
        "| run | channel | RMS obs | RMS calc | RMS diff | RMS diff (quiet) | corr | slope | peak obs (t) | peak calc (t) |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} [{}] | {} | {} | {} | {} | {} | {} | {} ({}) | {} ({}) |",
            r.run,
            r.channel,
            r.unit,
            g4(r.rms_observed),
            g4(r.rms_calculated),
            g4(r.rms_difference),
            g4(r.rms_difference_quiet),
            if r.correlation.is_finite() {
                format!("{:.3}", r.correlation)
            } else {
                "—".into()
            },
            if r.slope.is_finite() {
                format!("{:.3}", r.slope)
            } else {
                "—".into()
            },
            g4(r.peak_observed),
            if r.peak_observed_t.is_finite() {
                format!("{:.3}", r.peak_observed_t)
            } else {
                "—".into()
            },
            g4(r.peak_calculated),
            if r.peak_calculated_t.is_finite() {
                format!("{:.3}", r.peak_calculated_t)
            } else {
                "—".into()
            },
        );
    }
    s
}

/// COLUMNS.md: what every column of the per-run CSV and the summary means.
pub const COLUMNS_MD: &str = "# Columns of the analysis tables

All values are SI. Time is in seconds from line 101 of the run (the command
line, thesis §4.2.1). An empty field means *no value*: the five-point
stencil or the filter window reached past the end of the run or into a
vision dropout, and spacearm writes nothing rather than a wrong number.

## `<run>.csv` (one row per recorded line)

| column | meaning |
|---|---|
| `t_s` | time from line 101 |
| `q<k>_rad` | joint k angle (encoder), every joint, locked ones included |
| `q<k>_dot_rad_s` | joint k rate, five-point difference of the angle (filtered), free joints |
| `theta_dot_gyro_rad_s` | base rate θ̇ about +z from the gyro (field 5 negated) |
| `theta_dot_vision_rad_s` | base rate differenced from ARToolkit's attitude |
| `cm_vx_vision_m_s`, `cm_vy_vision_m_s` | system CM velocity in the Table frame from ARToolkit's base pose and the joint angles |
| `tau<k>_N_m` | joint torque k_τ × current, free joints |
| `thrust_N` | thruster force of field 8 |
| `cm_x_observed_m_s2`, `cm_y_…` | system CM acceleration along link 0's axes: accelerometer minus ⁰ρ̈ of the IMU point (or of the base CM in thesis mode) |
| `cm_x_calculated_m_s2`, `cm_y_…` | the model's: applied external force / M |
| `theta_dd_observed_rad_s2` | θ̈, five-point difference of the gyro rate |
| `theta_dd_calculated_rad_s2` | θ̈ from H⁺⁻¹([0; τ] + J⁺ᵀ[f; n] − C⁺) |
| `q<k>_dd_observed_rad_s2` | q̈_k, five-point difference of the unfiltered difference of the angle |
| `q<k>_dd_calculated_rad_s2` | q̈_k from the model |

## `summary.csv`

| column | meaning |
|---|---|
| `run`, `channel`, `unit` | which comparison |
| `samples` | samples where both observed and calculated exist |
| `rms_observed`, `rms_calculated` | RMS of each |
| `rms_difference` | RMS of observed − calculated |
| `rms_difference_quiet` | the same before the maneuver (t < −0.05 s): sensor noise alone |
| `mean_difference` | mean of observed − calculated |
| `correlation` | Pearson correlation (empty when the calculated value is constant, e.g. a CM acceleration of zero) |
| `slope` | least-squares slope of observed on calculated (1 when the model has the right size) |
| `peak_observed`, `peak_observed_t_s` | the observed value of largest magnitude and its time |
| `peak_calculated`, `peak_calculated_t_s` | the same for the calculated values |
";

/// Write the per-run CSVs, the summary and COLUMNS.md into `dir`.
pub fn write_tables(
    dir: &Path,
    title: &str,
    runs: &[RunAnalysis],
    stats: &[ChannelStats],
    skipped: &[(std::path::PathBuf, String)],
) -> anyhow::Result<()> {
    write_tables_with(dir, title, runs, stats, skipped, None, &[])
}

/// [`write_tables`], and the thrust check of the runs without currents
/// when there is one: its section in `summary.md` (in place of the
/// chapter-4 table when no run had that analysis), `thrust.json`, the
/// per-run `thrust_<run>.csv` and their columns in COLUMNS.md.
pub fn write_tables_with(
    dir: &Path,
    title: &str,
    runs: &[RunAnalysis],
    stats: &[ChannelStats],
    skipped: &[(std::path::PathBuf, String)],
    thrust: Option<&crate::thrusters::measure::FolderThrust>,
    glitches: &[crate::recording::glitch::Glitch],
) -> anyhow::Result<()> {
    crate::io::create_dir_all(dir)?;
    for a in runs {
        let p = dir.join(format!("{}.csv", crate::recording::file_safe_name(&a.name)));
        atomic_write(&p, &run_csv(a)?).with_context(|| format!("cannot write {}", p.display()))?;
    }
    let p = dir.join("summary.csv");
    atomic_write(&p, &summary_csv(stats)?).with_context(|| format!("cannot write {}", p.display()))?;
    let mut md = match thrust {
        Some(_) if runs.is_empty() => format!("# {title}\n\n"),
        _ => summary_markdown(title, stats),
    };
    let mut columns = COLUMNS_MD.to_string();
    if let Some(ft) = thrust {
        md += "\n";
        md += &ft.markdown();
        columns += crate::thrusters::measure::COLUMNS_MD;
        crate::thrusters::measure::write_files(dir, ft)?;
    }
    md += &skipped_section(skipped);
    md += &glitches_section(glitches);
    let p = dir.join("summary.md");
    atomic_write(&p, md.as_bytes()).with_context(|| format!("cannot write {}", p.display()))?;
    atomic_write(&dir.join("COLUMNS.md"), columns.as_bytes())?;
    Ok(())
}
