//! Folders of runs.
//!
//! A run folder holds one file per run: every `*.txt` file directly in it,
//! plus every subdirectory that holds a `Data.txt` (the thesis's layout, one
//! `Data.txt` per run folder). `experiment.toml`, `truth.json` and hidden
//! files (names starting with `.`) are never runs.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::Recording;
use super::columns::ColumnMap;
use super::reader::{RecordingError, read_run};

/// File name of a run inside a per-run subdirectory.
pub const DATA_TXT: &str = "Data.txt";

/// Errors from listing a folder of runs.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The folder does not exist.
    #[error("{dir}: no such folder of runs")]
    NotFound {
        /// The folder.
        dir: PathBuf,
    },
    /// A file was given where a folder of runs is expected.
    #[error(
        "{dir}: is a file, not a folder of runs; give the folder that holds the runs ({parent}), each run a *.txt file or a subfolder holding a Data.txt"
    )]
    NotAFolder {
        /// The path given.
        dir: PathBuf,
        /// The folder that holds it.
        parent: String,
    },
    /// The folder could not be listed.
    #[error("{dir}: cannot list folder: {source}")]
    Io {
        /// The folder.
        dir: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The folder holds no run.
    #[error("{dir}: no runs (expected *.txt files, or subfolders holding a Data.txt)")]
    NoRuns {
        /// The folder.
        dir: PathBuf,
    },
}

/// The runs of a folder, read.
#[derive(Debug)]
pub struct FolderRuns {
    /// The runs that were read, in file-name order.
    pub runs: Vec<Recording>,
    /// The runs that could not be read, in file-name order, with why.
    pub failures: Vec<(PathBuf, RecordingError)>,
}

impl FolderRuns {
    /// True when every run was read.
    pub fn all_ok(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Names that are never runs.
fn excluded(name: &str) -> bool {
    name.starts_with('.') || name == "experiment.toml" || name == "truth.json"
}

/// The run files of a folder, sorted by name (the file name, or the
/// subfolder's name for a `Data.txt` in a subfolder). A symbolic link that
/// points nowhere, named like a run (`*.txt`, or no extension, as a run's
/// subfolder would be), is listed too, so that reading it fails and it is
/// counted and reported as a bad run instead of vanishing. `dir` may be a
/// built-in folder (`bundled:/data/2dof`, see [`crate::bundled`]).
pub fn list_runs(dir: &Path) -> Result<Vec<PathBuf>, FolderError> {
    crate::io::register_input(dir);
    let is_txt = |p: &Path| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("txt"))
    };
    let mut found: Vec<(std::ffi::OsString, PathBuf)> = Vec::new();
    if let Some(entries) = crate::bundled::entries(dir) {
        for (name, sub) in entries {
            if excluded(&name) {
                continue;
            }
            let path = dir.join(&name);
            if !sub && is_txt(&path) {
                found.push((name.into(), path));
            } else if sub && crate::bundled::is_file(&path.join(DATA_TXT)) {
                found.push((name.into(), path.join(DATA_TXT)));
            }
        }
    } else {
        if !crate::bundled::is_dir(dir) {
            if crate::bundled::is_file(dir) {
                let parent = match dir.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p.display().to_string(),
                    _ => ".".to_string(),
                };
                return Err(FolderError::NotAFolder {
                    dir: dir.to_path_buf(),
                    parent,
                });
            }
            return Err(FolderError::NotFound { dir: dir.to_path_buf() });
        }
        let io = |source| FolderError::Io {
            dir: dir.to_path_buf(),
            source,
        };
        for entry in std::fs::read_dir(dir).map_err(io)? {
            let entry = entry.map_err(io)?;
            let name = entry.file_name();
            let Some(name_str) = name.to_str() else {
                continue;
            };
            if excluded(name_str) {
                continue;
            }
            let path = entry.path();
            if path.is_file() {
                if is_txt(&path) {
                    found.push((name, path));
                }
            } else if path.is_dir() {
                let data = path.join(DATA_TXT);
                if data.is_file() {
                    found.push((name, data));
                }
            } else if entry.file_type().is_ok_and(|t| t.is_symlink()) && (is_txt(&path) || path.extension().is_none()) {
                // A link to nothing: a run that moved or was deleted.
                found.push((name, path));
            }
        }
    }
    if found.is_empty() {
        return Err(FolderError::NoRuns { dir: dir.to_path_buf() });
    }
    found.sort();
    Ok(found.into_iter().map(|(_, p)| p).collect())
}

/// Read the given run files in parallel (order preserved), collecting the
/// runs that fail instead of stopping at the first.
pub fn read_paths(paths: &[PathBuf], map: &ColumnMap) -> FolderRuns {
    let results: Vec<(PathBuf, Result<Recording, RecordingError>)> =
        paths.par_iter().map(|p| (p.clone(), read_run(p, map))).collect();
    let mut runs = Vec::with_capacity(results.len());
    let mut failures = Vec::new();
    for (path, r) in results {
        match r {
            Ok(rec) => runs.push(rec),
            Err(e) => failures.push((path, e)),
        }
    }
    FolderRuns { runs, failures }
}

/// List a folder's runs and read them all in parallel (see [`read_paths`]).
/// Only the listing can fail; a run that cannot be read lands in
/// [`FolderRuns::failures`], so that the caller can report and skip it (or
/// refuse the folder when strict).
pub fn read_runs(dir: &Path, map: &ColumnMap) -> Result<FolderRuns, FolderError> {
    Ok(read_paths(&list_runs(dir)?, map))
}

/// Why run `path` failed, starting with its path once: `e`'s message is
/// prefixed with the path unless it already starts with it.
pub fn run_error(path: &Path, e: impl std::fmt::Display) -> String {
    let name = path.display().to_string();
    let msg = e.to_string();
    if msg.starts_with(&name) {
        msg
    } else {
        format!("{name}: {msg}")
    }
}

/// The reasons of `failures` (file, "file: why"), one line each, except
/// that runs failing for the same reason share one line:
/// "run01.txt, run02.txt (2 runs): why".
pub fn group_failures(failures: &[(PathBuf, String)]) -> Vec<String> {
    // (runs, reason): a message that does not start with its run's path
    // stands alone (no runs).
    let mut groups: Vec<(Vec<String>, String)> = Vec::new();
    for (p, e) in failures {
        let name = p.display().to_string();
        match e.strip_prefix(&format!("{name}: ")) {
            Some(why) => match groups.iter_mut().find(|(ps, w)| !ps.is_empty() && w == why) {
                Some(g) => g.0.push(name),
                None => groups.push((vec![name], why.to_string())),
            },
            None => groups.push((Vec::new(), e.clone())),
        }
    }
    groups
        .into_iter()
        .map(|(ps, why)| match ps.len() {
            0 => why,
            1 => format!("{}: {why}", ps[0]),
            n => format!("{} ({n} runs): {why}", ps.join(", ")),
        })
        .collect()
}

/// The rule for runs of a folder that could not be used (`failures`: file
/// and why): with `strict`, any is an error; otherwise they are skipped,
/// unless no run (`good` = 0) is left. `done` says what failed
/// ("analysed", "read"…).
pub fn check_run_failures(
    dir: &Path,
    failures: &[(PathBuf, String)],
    good: usize,
    strict: bool,
    done: &str,
) -> anyhow::Result<()> {
    let list = || group_failures(failures).join("\n  ");
    if strict && !failures.is_empty() {
        anyhow::bail!(
            "{}: {} run(s) could not be {done} (--strict):\n  {}",
            dir.display(),
            failures.len(),
            list()
        );
    }
    if good == 0 {
        anyhow::bail!("{}: no run could be {done}:\n  {}", dir.display(), list());
    }
    Ok(())
}
