//! The flags every command that reads folders of runs shares: the same
//! choices an `experiment.toml` makes, so that a bare folder of `Data.txt`
//! files works.

use clap::Args;
use spacearm::plot::Format;
use spacearm::recording::{ExperimentKind, ExperimentOverrides, LockAngle, LockSpec};
use std::path::PathBuf;

/// Folder-reading flags.
#[derive(Debug, Args, Clone)]
pub struct RunsArgs {
    /// Folders of runs (each: *.txt run files, or subfolders holding a Data.txt).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Experiment preset: 1dof (joint 2 braced), 2dof (sidearm), thruster (sidearm with thruster 3), custom. Overrides experiment.toml; with neither, it is inferred from the runs (and a note says so).
    #[arg(long, value_name = "KIND")]
    pub experiment: Option<String>,
    /// Vehicle parameter file. Overrides experiment.toml; default params/abv.toml in the working folder if it is there, else the copy built into spacearm (bundled:/params/abv.toml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Thrusters fired when field 8 is non-zero, e.g. `--thrusters 3` or `--thrusters 3,7`.
    #[arg(long, value_name = "IDS", value_delimiter = ',')]
    pub thrusters: Option<Vec<u32>>,
    /// Column map of another logger's layout and of its plausibility limits (TOML; see params/columns/README.md).
    #[arg(long, value_name = "FILE")]
    pub columns: Option<PathBuf>,
    /// Locked joints: JOINT[=ANGLE][:BRACE], e.g. `--lock 2:brace` (angle from the recording) or `--lock 2=0.05`. Repeatable; `--lock none` for no lock.
    #[arg(long, value_name = "SPEC")]
    pub lock: Vec<String>,
    /// Refuse the whole folder if any run is bad (default: report and skip it).
    #[arg(long)]
    pub strict: bool,
    /// Quiet: no progress bar, no notes and nothing on stdout; errors and warnings still go to stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

fn parse_lock(s: &str) -> anyhow::Result<LockSpec> {
    let (head, brace) = match s.split_once(':') {
        Some((h, b)) => (h, Some(b.to_string())),
        None => (s, None),
    };
    let (joint, angle) = match head.split_once('=') {
        Some((j, a)) => (
            j,
            LockAngle::Fixed(
                a.trim()
                    .parse()
                    .map_err(|_| anyhow::anyhow!("--lock {s}: `{a}` is not an angle in rad"))?,
            ),
        ),
        None => (head, LockAngle::Recorded),
    };
    let joint: usize = joint
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--lock {s}: `{joint}` is not a joint number"))?;
    Ok(LockSpec { joint, angle, brace })
}

impl RunsArgs {
    /// How many run files the folders hold (for the progress bar; unreadable folders count 0
    /// here and are reported when they are read).
    pub fn run_count(&self) -> usize {
        // The --columns map decides which files are runs ([runs] pattern);
        // a map that cannot be read is reported when the folders are read.
        let map = self
            .columns
            .as_ref()
            .and_then(|p| spacearm::recording::ColumnMap::load(p).ok())
            .unwrap_or_else(spacearm::recording::ColumnMap::data_txt);
        self.dirs
            .iter()
            .map(|d| {
                spacearm::recording::list_runs_for(d, &map)
                    .map(|v| v.len())
                    .unwrap_or(0)
            })
            .sum()
    }

    /// The experiment overrides these flags make. Every path they name is
    /// registered as an input first, so that no output can land on one.
    pub fn overrides(&self) -> anyhow::Result<ExperimentOverrides> {
        for p in self.dirs.iter().chain(&self.params).chain(&self.columns) {
            spacearm::io::register_input(p);
        }
        let experiment = match &self.experiment {
            Some(e) => Some(
                ExperimentKind::from_name(e)
                    .ok_or_else(|| anyhow::anyhow!("--experiment {e}: expected one of 1dof, 2dof, thruster, custom"))?,
            ),
            None => None,
        };
        // A bad --params or --columns is the same for every folder: said
        // once, as the whole command's error, before any folder is read.
        if let Some(p) = &self.params {
            spacearm::params::Params::load(p).map_err(|e| {
                anyhow::anyhow!("--params: {e}\n  (--params applies to every folder given, so no folder can be read)")
            })?;
        }
        if let Some(c) = &self.columns {
            spacearm::recording::ColumnMap::load(c).map_err(|e| {
                anyhow::anyhow!("--columns: {e}\n  (--columns applies to every folder given, so no folder can be read)")
            })?;
        }
        let locks = if self.lock.is_empty() {
            None
        } else if self.lock.iter().any(|l| l == "none") {
            let others: Vec<&String> = self.lock.iter().filter(|l| *l != "none").collect();
            anyhow::ensure!(
                others.is_empty(),
                "--lock none says that no joint is locked, and --lock {} locks one; give one or the other",
                others.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(" --lock ")
            );
            Some(Vec::new())
        } else {
            Some(
                self.lock
                    .iter()
                    .map(|l| parse_lock(l))
                    .collect::<anyhow::Result<Vec<LockSpec>>>()
                    .and_then(|v| {
                        for i in 0..v.len() {
                            if let Some(j) = (0..i).find(|&j| v[j].joint == v[i].joint) {
                                anyhow::bail!(
                                    "--lock {} and --lock {} both lock joint {}; give one --lock per joint",
                                    self.lock[j],
                                    self.lock[i],
                                    v[i].joint
                                );
                            }
                        }
                        Ok(v)
                    })?,
            )
        };
        Ok(ExperimentOverrides {
            experiment,
            params: self.params.clone(),
            thrusters: self.thrusters.clone(),
            columns: self.columns.clone(),
            locks,
        })
    }
}

/// Output subfolder names for the input folders: the last path component,
/// or the last two joined by `-` where two inputs share a last component
/// (`data/2dof` and `data/clean/2dof` → `2dof` and `clean-2dof`).
pub fn dest_names(dirs: &[PathBuf]) -> Vec<String> {
    let last = |p: &PathBuf| {
        p.file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "runs".into())
    };
    let two = |p: &PathBuf| {
        let parent = p
            .parent()
            .and_then(|q| q.file_name())
            .map(|s| s.to_string_lossy().to_string());
        match parent {
            Some(pp) if !pp.is_empty() && pp != "." => format!("{pp}-{}", last(p)),
            _ => last(p),
        }
    };
    dirs.iter()
        .map(|d| {
            let clash = dirs.iter().filter(|o| last(o) == last(d)).count() > 1;
            if clash { two(d) } else { last(d) }
        })
        .collect()
}

/// Check, before any work, that each input folder's output folder
/// `out/<name>` may be written: neither `out` nor it overlaps an input,
/// and it is new, empty or spacearm's own.
pub fn check_out_dirs(out: &std::path::Path, dirs: &[PathBuf]) -> anyhow::Result<()> {
    spacearm::io::check_output_dir(out)?;
    anyhow::ensure!(
        !out.exists() || out.is_dir(),
        "--out {}: exists and is a file; --out names a folder, in which each input folder gets a subfolder of results",
        out.display()
    );
    for name in dest_names(dirs) {
        let d = out.join(name);
        spacearm::io::check_output_dir(&d)?;
        spacearm::io::check_replaceable(&d)?;
    }
    Ok(())
}

/// The figure flags of every command that draws figures.
#[derive(Debug, Args)]
pub struct FigureArgs {
    /// Figure formats.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Format::Png, Format::Svg])]
    pub format: Vec<Format>,
    /// Skip the figures.
    #[arg(long, conflicts_with = "format")]
    pub no_figures: bool,
}

/// The note printed when a folder's experiment was inferred from its runs.
pub fn inferred_note(dir: &std::path::Path, e: &spacearm::recording::Experiment) -> Option<String> {
    e.inferred.as_ref().map(|why| {
        format!(
            "note: {}: no experiment.toml and no --experiment; taken as {} because {why} (say --experiment to be explicit)",
            dir.display(),
            e.kind.name()
        )
    })
}

/// Say on stderr what the runs of `dir` told about its experiment: the
/// inference note (not with `--quiet`) and the warnings (always).
pub fn report_experiment(
    dir: &std::path::Path,
    e: &spacearm::recording::Experiment,
    quiet: bool,
    pb: &indicatif::ProgressBar,
) {
    if !quiet && let Some(n) = inferred_note(dir, e) {
        pb.suspend(|| eprintln!("{n}"));
    }
    for w in &e.warnings {
        pb.suspend(|| eprintln!("warning: {}: {w}", dir.display()));
    }
    for g in &e.glitches {
        pb.suspend(|| eprintln!("warning: physically impossible, taken out: {}", g.describe()));
    }
}

/// Say on stderr which runs were skipped and why (also with `--quiet`);
/// runs skipped for the same reason (the copies of one run) share a line.
pub fn report_skipped(failures: &[(PathBuf, String)], pb: &indicatif::ProgressBar) {
    // Most reasons already start with the file (and line): not twice.
    let with_path: Vec<(PathBuf, String)> = failures
        .iter()
        .map(|(p, e)| {
            let path = p.display().to_string();
            let e = if e.starts_with(&path) {
                e.clone()
            } else {
                format!("{path}: {e}")
            };
            (p.clone(), e)
        })
        .collect();
    for line in spacearm::recording::folder::group_failures(&with_path) {
        pb.suspend(|| eprintln!("warning: skipped {line}"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dest_names_disambiguate() {
        let d = dest_names(&[
            PathBuf::from("data/2dof"),
            PathBuf::from("data/clean/2dof"),
            PathBuf::from("x/1dof"),
        ]);
        assert_eq!(d, vec!["data-2dof", "clean-2dof", "1dof"]);
    }

    #[test]
    fn lock_specs_parse() {
        let l = parse_lock("2:brace").unwrap();
        assert_eq!(
            (l.joint, l.angle, l.brace.as_deref()),
            (2, LockAngle::Recorded, Some("brace"))
        );
        let l = parse_lock("1=0.25").unwrap();
        assert_eq!((l.joint, l.angle, l.brace), (1, LockAngle::Fixed(0.25), None));
        assert!(parse_lock("x").is_err());
    }
}

/// Folders that failed as a whole (missing, unreadable, no good run). One
/// bad folder does not stop the others: it is reported and the command goes
/// on, then exits non-zero; with `--strict` the first one ends the command.
#[derive(Debug, Default)]
pub struct FolderFailures(Vec<PathBuf>);

impl FolderFailures {
    /// Record that `dir` failed with `e` (or return `e` under `--strict`).
    pub fn record(
        &mut self,
        dir: &std::path::Path,
        e: anyhow::Error,
        strict: bool,
        pb: &indicatif::ProgressBar,
    ) -> anyhow::Result<()> {
        if strict {
            return Err(e);
        }
        pb.suspend(|| {
            eprintln!(
                "error: {}\n  (this folder is skipped; the others go on)",
                super::error_text(&e)
            )
        });
        self.0.push(dir.to_path_buf());
        Ok(())
    }

    /// An error naming the failed folders, if any: call it after the good
    /// folders' outputs are written and summarised.
    pub fn finish(self, total: usize, done: &str) -> anyhow::Result<()> {
        if self.0.is_empty() {
            return Ok(());
        }
        anyhow::bail!(
            "{} of {total} folder(s) could not be {done} (errors above): {}",
            self.0.len(),
            self.0
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}
