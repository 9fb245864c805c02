//! The thrust check's files: thrust.json, the per-run CSVs, the Markdown columns.

use super::*;
use std::path::Path;

/// The per-run CSV of the series (`thrust_<run>.csv`).
pub fn series_csv(r: &RunThrust) -> anyhow::Result<Option<Vec<u8>>> {
    let Some(s) = &r.series else { return Ok(None) };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "t_s",
        "block",
        "used",
        "cm_ax_observed_m_s2",
        "cm_ay_observed_m_s2",
        "cm_ax_commanded_m_s2",
        "cm_ay_commanded_m_s2",
    ])?;
    for i in 0..s.t.len() {
        w.write_record([
            format!("{}", s.t[i]),
            s.block[i].to_string(),
            u8::from(s.used[i]).to_string(),
            format!("{}", s.observed[0][i]),
            format!("{}", s.observed[1][i]),
            format!("{}", s.commanded[0][i]),
            format!("{}", s.commanded[1][i]),
        ])?;
    }
    Ok(Some(w.into_inner()?))
}

/// The file stem of a run's thrust figure and CSV.
pub fn run_stem(name: &str) -> String {
    format!("thrust_{}", crate::recording::file_safe_name(name))
}

/// What the thrust files hold, for COLUMNS.md.
pub const COLUMNS_MD: &str = "
## The thrust check (`thrust.json`, `thrust_<run>.csv`)

For logs with a commanded base wrench and no motor current. `thrust.json`
holds, per run, the controlled phase, the fitted ratio delivered/commanded
with its block-bootstrap σ, the delay, the residuals and the velocity-change
comparison, and the pooled ratio with its jackknife σ; `\"time_base\"` says
how the time stamps were handled.

| column of `thrust_<run>.csv` | meaning |
|---|---|
| `t_s` | the window's centre (a fresh pose), s from the alignment line |
| `block` | the block of the intercepts and of the bootstrap |
| `used` | 1 if the window entered the comparison, 0 if it was left out as an outlier (> 5 robust σ from the fitted line) |
| `cm_ax_observed_m_s2`, `cm_ay_…` | system CM acceleration, Table frame: the curvature of the local quadratic fit of the positions |
| `cm_ax_commanded_m_s2`, `cm_ay_…` | the commanded F/M through the same fit, at the fitted delay |
";

/// Write `thrust.json` and the per-run CSVs into `dir` (atomically).
pub fn write_files(dir: &Path, ft: &FolderThrust) -> anyhow::Result<()> {
    use anyhow::Context;
    let p = dir.join("thrust.json");
    let text = serde_json::to_string_pretty(&ft.json())? + "\n";
    crate::io::atomic_write(&p, text.as_bytes()).with_context(|| format!("cannot write {}", p.display()))?;
    for r in &ft.runs {
        if let Some(b) = series_csv(r)? {
            let p = dir.join(format!("{}.csv", run_stem(&r.name)));
            crate::io::atomic_write(&p, &b).with_context(|| format!("cannot write {}", p.display()))?;
        }
    }
    Ok(())
}
