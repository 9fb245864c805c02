//! Writing a folder of simulated runs: the `Data.txt`-format runs,
//! `truth.json` and an `experiment.toml` that lets `spacearm analyze DIR`
//! read the folder with no flags. The folder appears complete or not at all:
//! everything is written into a temporary sibling, which is then renamed.

use super::truth::Truth;
use super::{SimConfig, SimRun};
use crate::recording::format_data_txt;
use anyhow::{Context, bail};
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

/// `to` relative to the directory `from` (both made absolute first).
pub fn relative_path(from: &Path, to: &Path) -> PathBuf {
    let abs = |p: &Path| -> PathBuf {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        // Normalise `.` and `..` lexically.
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir => {
                    out.pop();
                }
                other => out.push(other.as_os_str()),
            }
        }
        out
    };
    let (f, t) = (abs(from), abs(to));
    let fc: Vec<_> = f.components().collect();
    let tc: Vec<_> = t.components().collect();
    let common = fc.iter().zip(&tc).take_while(|(a, b)| a == b).count();
    let mut rel = PathBuf::new();
    for _ in common..fc.len() {
        rel.push("..");
    }
    for c in &tc[common..] {
        rel.push(c.as_os_str());
    }
    rel
}

/// The folder-level truth of a simulation.
pub fn truth(cfg: &SimConfig, runs: &[SimRun], params_path: &str, scenario_path: &str) -> Truth {
    Truth {
        experiment: cfg.experiment.clone(),
        effects: effect_truth(cfg, runs),
        extras: cfg.extras.iter().map(|x| x.truth(&free_joints(cfg))).collect(),
        forms: cfg.scenario.forms.resolved(),
        runs: runs.iter().map(|r| r.truth.clone()).collect(),
        sensor_noise: !cfg.noise_free,
        controller: cfg.scenario.forms.controller_text(),
        sensors: if cfg.noise_free {
            None
        } else {
            Some(cfg.scenario.forms.sensors(&cfg.scenario.sensors))
        },
        timing: cfg.scenario.timing.clone(),
        seed: cfg.seed,
        tolerances: [cfg.tol.rtol, cfg.tol.atol],
        params: params_path.to_string(),
        vehicle: Some(cfg.params.file.clone()),
        scenario: scenario_path.to_string(),
        note: format!(
            "made by spacearm {} simulate, following conventions.md",
            env!("CARGO_PKG_VERSION")
        ),
    }
}

/// The effects as the truth file has them: with `spread` and `per_run`
/// where they vary from run to run.
pub fn effect_truth(cfg: &SimConfig, runs: &[SimRun]) -> Vec<crate::effects::EffectTruth> {
    let names: Vec<String> = runs.iter().map(|r| r.truth.file.clone()).collect();
    let per_run: Vec<Vec<crate::effects::Effect>> = runs.iter().map(|r| r.effects.clone()).collect();
    crate::effects::EffectTruth::list(&cfg.effects, &cfg.spread, &names, &per_run)
}

/// The joints an experiment leaves free (original numbers).
fn free_joints(cfg: &SimConfig) -> Vec<usize> {
    cfg.scenario
        .maneuver(&cfg.experiment)
        .map(|m| m.joints_moving.clone())
        .unwrap_or_default()
}

fn experiment_toml(cfg: &SimConfig, params_rel: &Path) -> anyhow::Result<String> {
    let m = cfg.scenario.maneuver(&cfg.experiment)?;
    let kind = match cfg.experiment.as_str() {
        "1dof" | "2dof" | "thruster" => cfg.experiment.as_str(),
        _ => "custom",
    };
    let mut s = String::new();
    writeln!(
        s,
        "# Written by `spacearm simulate`: how to read the runs in this folder."
    )?;
    writeln!(s, "experiment = \"{kind}\"")?;
    writeln!(
        s,
        "params = \"{}\"",
        params_rel.display().to_string().replace('\\', "/")
    )?;
    writeln!(
        s,
        "thrusters = [{}]",
        m.thrusters.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(", ")
    )?;
    for l in &m.lock {
        writeln!(s, "[[lock]]\njoint = {}\nangle = \"recorded\"", l.joint)?;
        if let Some(b) = &l.brace {
            writeln!(s, "brace = \"{b}\"")?;
        }
    }
    Ok(s)
}

/// `out` is new or an empty folder, as [`write_folder`] requires.
pub fn check_new_folder(out: &Path) -> anyhow::Result<()> {
    if out.exists() {
        if !out.is_dir() {
            bail!(
                "{} exists and is a file; --out names a new folder for the runs",
                out.display()
            );
        }
        let non_empty = std::fs::read_dir(out)
            .with_context(|| format!("{} exists and cannot be read", out.display()))?
            .next()
            .is_some();
        if non_empty {
            bail!(
                "{} already exists and is not empty; simulated runs go into a new or empty folder, because spacearm never replaces a folder of recordings (remove it yourself if you mean to)",
                out.display()
            );
        }
    }
    Ok(())
}

/// Write the runs, `truth.json` and `experiment.toml` into `out`, which
/// must be new or empty: spacearm never replaces a folder of recordings,
/// whoever made them, and leaves no output marker in one.
pub fn write_folder(
    out: &Path,
    cfg: &SimConfig,
    runs: &[SimRun],
    params_path: &Path,
    scenario_path: &Path,
) -> anyhow::Result<()> {
    check_new_folder(out)?;
    crate::io::build_dir_atomically(out, crate::io::Contents::Recordings, |tmp| {
        for r in runs {
            let text = format_data_txt(&r.recording).with_context(|| format!("cannot format {}", r.truth.file))?;
            let p = tmp.join(&r.truth.file);
            crate::io::atomic_write(&p, text.as_bytes()).with_context(|| format!("cannot write {}", p.display()))?;
        }
        // A built-in file (bundled:/params/abv.toml) is named as it is.
        let rel = |p: &Path| {
            if crate::bundled::is_bundled(p) {
                p.to_path_buf()
            } else {
                relative_path(out, p)
            }
        };
        let params_rel = rel(params_path);
        let scenario_rel = rel(scenario_path);
        let t = truth(
            cfg,
            runs,
            &params_rel.display().to_string(),
            &scenario_rel.display().to_string(),
        );
        let json = serde_json::to_string_pretty(&t)? + "\n";
        crate::io::atomic_write(&tmp.join("truth.json"), json.as_bytes())?;
        crate::io::atomic_write(
            &tmp.join("experiment.toml"),
            experiment_toml(cfg, &params_rel)?.as_bytes(),
        )?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths() {
        assert_eq!(
            relative_path(Path::new("/a/b/data/1dof"), Path::new("/a/b/params/abv.toml")),
            PathBuf::from("../../params/abv.toml")
        );
        assert_eq!(
            relative_path(Path::new("/a/x"), Path::new("/a/x/y.toml")),
            PathBuf::from("y.toml")
        );
    }
}
