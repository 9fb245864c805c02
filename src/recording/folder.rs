//! Folders of runs.
//!
//! By default a run folder holds one file per run: every `*.txt` file
//! directly in it, plus every subdirectory that holds a `Data.txt` (the
//! thesis's layout, one `Data.txt` per run folder). A column map with a
//! `[runs] pattern` instead makes every file whose name matches the pattern,
//! at any depth below the folder, a run, named by its path relative to the
//! folder (`ExperimentData_RED_2023_3_25_11_0/ExpLog3`, SPOT's `Saved
//! Data/` layout); files that do not match (`Untitled.m`) are not runs.
//! `experiment.toml`, `truth.json` and hidden files and folders (names
//! starting with `.`) are never runs.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::Recording;
use super::columns::{ColumnMap, RunPattern};
use super::reader::{RecordingError, read_run};

/// File name of a run inside a per-run subdirectory.
pub const DATA_TXT: &str = "Data.txt";

/// Errors from listing a folder of runs.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The folder does not exist.
    #[error("{dir}: no such folder of runs{}", crate::bundled::twin_hint(.dir))]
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
    #[error("{dir}: no runs (expected {expected})")]
    NoRuns {
        /// The folder.
        dir: PathBuf,
        /// What a run is, in words.
        expected: String,
    },
}

/// What a run of a folder is, in words, for messages.
fn expected_runs(pattern: Option<&RunPattern>) -> String {
    match pattern {
        None => "*.txt files, or subfolders holding a Data.txt".into(),
        Some(p) => format!(
            "files named like `{}` at any depth below it, the column map's [runs] pattern",
            p.as_str()
        ),
    }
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
    list_runs_for(dir, &ColumnMap::data_txt())
}

/// The run files of `dir` for the layout `map`: by its `[runs] pattern` at
/// any depth, sorted by relative path, or else as [`list_runs`].
pub fn list_runs_for(dir: &Path, map: &ColumnMap) -> Result<Vec<PathBuf>, FolderError> {
    crate::io::register_input(dir);
    if let Some(pattern) = map.run_pattern() {
        return list_matching(dir, pattern);
    }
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
        return Err(FolderError::NoRuns {
            dir: dir.to_path_buf(),
            expected: expected_runs(None),
        });
    }
    found.sort();
    Ok(found.into_iter().map(|(_, p)| p).collect())
}

/// The folder `dir` checked as a folder of runs (built in or on disk).
fn check_folder(dir: &Path) -> Result<(), FolderError> {
    if crate::bundled::is_dir(dir) {
        return Ok(());
    }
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
    Err(FolderError::NotFound { dir: dir.to_path_buf() })
}

/// Every file below `dir`, at any depth, whose name matches `pattern`,
/// sorted by relative path. Links to nothing named like a run are listed
/// too (reading them fails, so they are reported, not lost); links to
/// folders are not followed (a loop would never end).
fn list_matching(dir: &Path, pattern: &RunPattern) -> Result<Vec<PathBuf>, FolderError> {
    check_folder(dir)?;
    let mut found: Vec<PathBuf> = Vec::new();
    let mut stack: Vec<PathBuf> = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        if let Some(entries) = crate::bundled::entries(&d) {
            for (name, sub) in entries {
                if excluded(&name) {
                    continue;
                }
                let path = d.join(&name);
                if sub {
                    stack.push(path);
                } else if pattern.matches(&name) {
                    found.push(path);
                }
            }
            continue;
        }
        let io = |source| FolderError::Io { dir: d.clone(), source };
        for entry in std::fs::read_dir(&d).map_err(io)? {
            let entry = entry.map_err(io)?;
            let Some(name) = entry.file_name().to_str().map(str::to_string) else {
                continue;
            };
            if excluded(&name) {
                continue;
            }
            let path = entry.path();
            let kind = entry.file_type().map_err(io)?;
            if kind.is_dir() {
                stack.push(path);
            } else if pattern.matches(&name) && (kind.is_file() || kind.is_symlink()) {
                if kind.is_symlink() && path.is_dir() {
                    continue;
                }
                found.push(path);
            }
        }
    }
    if found.is_empty() {
        return Err(FolderError::NoRuns {
            dir: dir.to_path_buf(),
            expected: expected_runs(Some(pattern)),
        });
    }
    found.sort();
    Ok(found)
}

/// The name of the run `path` of the folder `dir` under `map`: its path
/// relative to `dir` (with `/`) when the map discovers runs by a pattern,
/// else the file stem (or the folder of a `Data.txt`).
pub fn run_name_in(dir: &Path, path: &Path, map: &ColumnMap) -> String {
    if map.run_pattern().is_some()
        && let Ok(rel) = path.strip_prefix(dir)
    {
        return rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy())
            .collect::<Vec<_>>()
            .join("/");
    }
    super::default_run_name(path)
}

/// Read the run `path` of the folder `dir`, named as [`run_name_in`] says.
pub fn read_run_in(dir: &Path, path: &Path, map: &ColumnMap) -> Result<Recording, RecordingError> {
    let mut rec = read_run(path, map)?;
    rec.name = run_name_in(dir, path, map);
    Ok(rec)
}

/// Read the given run files of the folder `dir` in parallel (order
/// preserved), collecting the runs that fail instead of stopping at the
/// first.
pub fn read_paths(dir: &Path, paths: &[PathBuf], map: &ColumnMap) -> FolderRuns {
    let results: Vec<(PathBuf, Result<Recording, RecordingError>)> = paths
        .par_iter()
        .map(|p| (p.clone(), read_run_in(dir, p, map)))
        .collect();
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
    Ok(read_paths(dir, &list_runs_for(dir, map)?, map))
}

/// The runs of `paths` whose content is not a copy of an earlier one, and
/// the copies with why they are left out ("the same content as …"):
/// identical bytes under two names (a copy, a hard link, a link) are one
/// run, which must not count twice in any pooled result. Files are
/// compared by length and a 64-bit hash, then byte for byte, in parallel;
/// a file that cannot be read is kept (reading it reports why).
pub fn distinct_runs(paths: &[PathBuf]) -> (Vec<PathBuf>, Vec<(PathBuf, String)>) {
    let keys = content_keys(paths);
    let mut first: std::collections::HashMap<(usize, u64), Vec<usize>> = std::collections::HashMap::new();
    let mut keep = Vec::with_capacity(paths.len());
    let mut copies = Vec::new();
    for (i, (p, k)) in paths.iter().zip(&keys).enumerate() {
        let Some(k) = k else {
            keep.push(p.clone());
            continue;
        };
        let same = first.get(k).and_then(|earlier| {
            let mine = crate::bundled::read(p).ok()?;
            earlier
                .iter()
                .copied()
                .find(|&e| crate::bundled::read(&paths[e]).is_ok_and(|b| b == mine))
        });
        match same {
            Some(e) => copies.push((
                p.clone(),
                format!(
                    "{}: the same content as {}, byte for byte (a copy of one run, used once)",
                    p.display(),
                    paths[e].display()
                ),
            )),
            None => {
                first.entry(*k).or_default().push(i);
                keep.push(p.clone());
            }
        }
    }
    (keep, copies)
}

/// Each file's length and 64-bit content hash (`None` when it cannot be
/// read), in parallel.
fn content_keys(paths: &[PathBuf]) -> Vec<Option<(usize, u64)>> {
    use std::hash::{Hash, Hasher};
    paths
        .par_iter()
        .map(|p| {
            let bytes = crate::bundled::read(p).ok()?;
            let mut h = std::collections::hash_map::DefaultHasher::new();
            bytes.hash(&mut h);
            Some((bytes.len(), h.finish()))
        })
        .collect()
}

/// The pairs (a run of `a`, a run of `b`) with the same content, byte for
/// byte: two folders that share runs (`diagnose A --check-on B`).
pub fn shared_runs(a: &[PathBuf], b: &[PathBuf]) -> Vec<(PathBuf, PathBuf)> {
    let (ka, kb) = (content_keys(a), content_keys(b));
    let mut out = Vec::new();
    for (pb, k) in b.iter().zip(&kb) {
        let Some(k) = k else { continue };
        for (pa, _) in a.iter().zip(&ka).filter(|(_, x)| x.as_ref() == Some(k)) {
            if let (Ok(x), Ok(y)) = (crate::bundled::read(pa), crate::bundled::read(pb))
                && x == y
            {
                out.push((pa.clone(), pb.clone()));
                break;
            }
        }
    }
    out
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
