//! Output folders: built in a temporary sibling and renamed into place, and
//! replaced only when spacearm can prove the folder is its own.
//!
//! Every output folder (and every folder inside one) holds a
//! [`OUTPUT_MARKER`] file listing each file of its subtree with its size
//! and FNV-1a hash. A folder may be replaced as a whole only if it is empty
//! or every file in it is on that list, unchanged. A file spacearm did not
//! write (a recording copied in, a `truth.json`, an edited summary) makes
//! the folder the user's, and it is left alone. Folders of recordings,
//! simulated ones included, never carry the marker.
//!
//! The temporary folder `.NAME.tmp-PID` is accompanied by a lock file
//! `.NAME.lock-PID` held for the build; a later build of the same folder
//! removes the leftovers of any build whose lock is free (its process is
//! gone), so a killed run does not leave 16 MB behind for ever.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::interrupt::Pending;

/// The file that marks a folder as spacearm's output and lists its files.
pub const OUTPUT_MARKER: &str = ".spacearm-output";

/// What a folder being built holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contents {
    /// Results: marked with the file list, so that a later run may replace them.
    Output,
    /// Recordings (the simulator's runs): never marked, so never replaced.
    Recordings,
}

#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    written_by: String,
    note: String,
    files: BTreeMap<String, FileSum>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct FileSum {
    bytes: u64,
    fnv1a64: String,
}

/// FNV-1a, 64 bits: enough to notice that a file changed.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn sum(path: &Path) -> std::io::Result<FileSum> {
    let b = std::fs::read(path)?;
    Ok(FileSum {
        bytes: b.len() as u64,
        fnv1a64: format!("{:016x}", fnv1a64(&b)),
    })
}

/// The files under `dir` (relative, `/`-separated), markers left out.
/// Symbolic links and anything that is not a plain file are listed too (as
/// `Err`), so that they can never be mistaken for spacearm's.
fn walk(dir: &Path) -> std::io::Result<Vec<(String, PathBuf, bool)>> {
    let mut out = Vec::new();
    let mut stack = vec![(String::new(), dir.to_path_buf())];
    while let Some((rel, d)) = stack.pop() {
        for e in std::fs::read_dir(&d)? {
            let e = e?;
            let name = e.file_name().to_string_lossy().to_string();
            let r = if rel.is_empty() {
                name.clone()
            } else {
                format!("{rel}/{name}")
            };
            let ft = e.file_type()?;
            if ft.is_dir() {
                stack.push((r, e.path()));
            } else if name != OUTPUT_MARKER {
                out.push((r, e.path(), ft.is_file()));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Write the marker of every folder of the tree at `root`, each listing
/// its own subtree.
fn write_manifests(root: &Path) -> anyhow::Result<()> {
    let files = walk(root).with_context(|| format!("cannot list {}", root.display()))?;
    let mut sums = BTreeMap::new();
    for (rel, path, _) in &files {
        sums.insert(
            rel.clone(),
            sum(path).with_context(|| format!("cannot read {}", path.display()))?,
        );
    }
    let mut dirs: Vec<String> = vec![String::new()];
    for rel in sums.keys() {
        let mut prefix = String::new();
        for part in rel
            .split('/')
            .collect::<Vec<_>>()
            .split_last()
            .map(|(_, d)| d.to_vec())
            .unwrap_or_default()
        {
            prefix = if prefix.is_empty() {
                part.to_string()
            } else {
                format!("{prefix}/{part}")
            };
            if !dirs.contains(&prefix) {
                dirs.push(prefix.clone());
            }
        }
    }
    for d in dirs {
        let files = sums
            .iter()
            .filter_map(|(rel, s)| {
                if d.is_empty() {
                    Some((rel.clone(), s.clone()))
                } else {
                    rel.strip_prefix(&format!("{d}/")).map(|r| (r.to_string(), s.clone()))
                }
            })
            .collect();
        let dir = if d.is_empty() {
            root.to_path_buf()
        } else {
            root.join(&d)
        };
        write_manifest(&dir, files)?;
    }
    Ok(())
}

fn write_manifest(dir: &Path, files: BTreeMap<String, FileSum>) -> anyhow::Result<()> {
    let m = Manifest {
        written_by: super::written_by("output"),
        note: "This folder was written by spacearm. It replaces the folder as a whole when it writes here again, \
               but only while every file below is as listed: add or change a file and the folder is yours."
            .into(),
        files,
    };
    let p = dir.join(OUTPUT_MARKER);
    super::atomic_write(&p, (serde_json::to_string_pretty(&m)? + "\n").as_bytes())
        .with_context(|| format!("cannot write {}", p.display()))
}

fn read_manifest(dir: &Path) -> Option<Manifest> {
    let b = std::fs::read(dir.join(OUTPUT_MARKER)).ok()?;
    serde_json::from_slice(&b).ok()
}

/// Names a reader would take for a recording or a folder's description.
fn recording_like(rel: &str) -> bool {
    let name = rel.rsplit('/').next().unwrap_or(rel);
    name == "truth.json"
        || name == "experiment.toml"
        || name.eq_ignore_ascii_case("data.txt")
        || name.to_ascii_lowercase().ends_with(".txt")
        || name.starts_with("ExpLog")
}

/// Whether `dest` may be replaced as a whole: it does not exist, is an
/// empty folder, or every file in it is listed, unchanged, in its marker.
/// Anything else is refused with the reason, so that neither `--out .`
/// nor `--out data` can delete a repository or a recording.
pub fn check_replaceable(dest: &Path) -> anyhow::Result<()> {
    let meta = match std::fs::symlink_metadata(dest) {
        Ok(m) => m,
        Err(_) => return Ok(()),
    };
    anyhow::ensure!(
        !meta.file_type().is_symlink(),
        "{}: is a symbolic link; spacearm does not replace links, give the output folder itself",
        dest.display()
    );
    anyhow::ensure!(
        meta.is_dir(),
        "{}: exists and is a file, not a folder; the output is a folder of files, so give a folder's path (new, empty, or one spacearm wrote)",
        dest.display()
    );
    let files = walk(dest).with_context(|| format!("cannot list {}", dest.display()))?;
    let has_marker = dest.join(OUTPUT_MARKER).is_file();
    if files.is_empty() && !has_marker {
        let empty = std::fs::read_dir(dest).map(|mut d| d.next().is_none()).unwrap_or(false);
        if empty {
            return Ok(());
        }
    }
    let recordings: Vec<&str> = files
        .iter()
        .map(|(r, _, _)| r.as_str())
        .filter(|r| recording_like(r))
        .collect();
    let Some(m) = read_manifest(dest) else {
        if !recordings.is_empty() {
            anyhow::bail!(
                "{}: holds recordings or their descriptions ({}), and spacearm never replaces a folder of recordings; give another output folder",
                dest.display(),
                short_list(&recordings)
            );
        }
        if has_marker {
            anyhow::bail!(
                "{}: was written by an older spacearm, whose {OUTPUT_MARKER} does not list its files, so spacearm cannot tell its files from yours; remove the folder yourself, or give another output folder",
                dest.display()
            );
        }
        anyhow::bail!(
            "{}: the folder exists and spacearm did not write it (no {OUTPUT_MARKER} file in it), so it will not replace it; give another output folder, or remove this one first",
            dest.display()
        );
    };
    let mut foreign = Vec::new();
    for (rel, path, plain) in &files {
        let ok = *plain && m.files.get(rel).is_some_and(|s| sum(path).is_ok_and(|now| &now == s));
        if !ok {
            foreign.push(rel.as_str());
        }
    }
    if foreign.is_empty() {
        return Ok(());
    }
    let rec: Vec<&str> = foreign.iter().copied().filter(|r| recording_like(r)).collect();
    if !rec.is_empty() {
        anyhow::bail!(
            "{}: holds files spacearm did not write that look like recordings ({}); spacearm never replaces a folder of recordings, give another output folder",
            dest.display(),
            short_list(&rec)
        );
    }
    anyhow::bail!(
        "{}: holds files spacearm did not write, or that changed since it wrote them ({}), so it will not replace the folder; move them out, or give another output folder",
        dest.display(),
        short_list(&foreign)
    )
}

fn short_list(v: &[&str]) -> String {
    let mut s = v.iter().take(4).copied().collect::<Vec<_>>().join(", ");
    if v.len() > 4 {
        s.push_str(&format!(" and {} more", v.len() - 4));
    }
    s
}

/// Remove the leftovers of earlier builds of `parent/name` whose process
/// is gone: `.name.tmp-PID` folders (and the `.name.old-PID` folder an
/// interrupted replacement moved aside, if it is still spacearm's),
/// recognised by their free lock file `.name.lock-PID`. A temporary folder
/// of an older spacearm has no lock file; on Linux it is removed when no
/// process has its PID.
fn remove_stale(parent: &Path, name: &str) {
    let Ok(rd) = std::fs::read_dir(parent) else { return };
    let prefix = format!(".{name}.");
    let me = std::process::id().to_string();
    let mut locks = Vec::new();
    let mut tmps = Vec::new();
    for e in rd.flatten() {
        let n = e.file_name().to_string_lossy().to_string();
        let Some(rest) = n.strip_prefix(&prefix) else { continue };
        if let Some(pid) = rest.strip_prefix("lock-") {
            locks.push(pid.to_string());
        } else if let Some(pid) = rest.strip_prefix("tmp-") {
            tmps.push(pid.to_string());
        }
    }
    for pid in &locks {
        if pid == &me || !pid.chars().all(|c| c.is_ascii_digit()) {
            continue;
        }
        let lock = parent.join(format!(".{name}.lock-{pid}"));
        let Ok(f) = std::fs::OpenOptions::new().write(true).open(&lock) else {
            continue;
        };
        if f.try_lock().is_err() {
            continue; // its process is still building
        }
        let _ = std::fs::remove_dir_all(parent.join(format!(".{name}.tmp-{pid}")));
        let old = parent.join(format!(".{name}.old-{pid}"));
        if old.is_dir() && check_replaceable(&old).is_ok() {
            let dest = parent.join(name);
            if dest.exists() {
                let _ = std::fs::remove_dir_all(&old);
            } else {
                let _ = std::fs::rename(&old, &dest);
            }
        }
        drop(f);
        let _ = std::fs::remove_file(&lock);
    }
    #[cfg(target_os = "linux")]
    for pid in &tmps {
        if pid == &me || locks.contains(pid) || !pid.chars().all(|c| c.is_ascii_digit()) {
            continue;
        }
        if !Path::new("/proc").join(pid).exists() {
            let _ = std::fs::remove_dir_all(parent.join(format!(".{name}.tmp-{pid}")));
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = tmps;
}

/// Build a directory atomically: `fill` writes into a fresh temporary
/// sibling of `dest`, which then replaces `dest` (an existing `dest` is
/// moved aside and deleted only after the rename succeeded). If `fill`
/// fails, or the process is interrupted, nothing at `dest` changes.
///
/// `dest` must not overlap an input ([`super::check_output_dir`]) and must
/// be replaceable ([`check_replaceable`]). An [`Contents::Output`] folder
/// gets its markers; the markers of output folders above it are brought up
/// to date, so that they stay replaceable.
pub fn build_dir_atomically(
    dest: &Path,
    contents: Contents,
    fill: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    super::check_output_dir(dest)?;
    check_replaceable(dest)?;
    if contents == Contents::Recordings && dest.exists() {
        let empty = std::fs::read_dir(dest).map(|mut d| d.next().is_none()).unwrap_or(false);
        anyhow::ensure!(
            empty,
            "{}: exists and is not empty; recordings are written only into a new or empty folder, and spacearm never replaces a folder",
            dest.display()
        );
    }
    let parent = match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    super::create_dir_all(&parent)?;
    let name = dest
        .file_name()
        .with_context(|| format!("{}: not a folder name", dest.display()))?
        .to_string_lossy()
        .to_string();
    remove_stale(&parent, &name);
    let pid = std::process::id();
    let lock_path = parent.join(format!(".{name}.lock-{pid}"));
    let _lock_guard = Pending::temp(&lock_path);
    let lock = std::fs::File::create(&lock_path).with_context(|| format!("cannot create {}", lock_path.display()))?;
    lock.lock()
        .with_context(|| format!("cannot lock {}", lock_path.display()))?;
    let tmp = parent.join(format!(".{name}.tmp-{pid}"));
    let tmp_guard = Pending::temp(&tmp);
    let result = (|| -> anyhow::Result<()> {
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).ok();
        }
        super::create_dir_all(&tmp)?;
        fill(&tmp)?;
        if contents == Contents::Output {
            write_manifests(&tmp)?;
        }
        if dest.exists() {
            // It may have changed while the outputs were computed.
            check_replaceable(dest)?;
            let old = parent.join(format!(".{name}.old-{pid}"));
            let _aside = Pending::aside(&old, dest);
            std::fs::rename(dest, &old).with_context(|| format!("cannot move the old {} aside", dest.display()))?;
            if let Err(e) = std::fs::rename(&tmp, dest) {
                let _ = std::fs::rename(&old, dest);
                return Err(e).with_context(|| format!("cannot rename {} to {}", tmp.display(), dest.display()));
            }
            std::fs::remove_dir_all(&old).ok();
        } else {
            std::fs::rename(&tmp, dest)
                .with_context(|| format!("cannot rename {} to {}", tmp.display(), dest.display()))?;
        }
        Ok(())
    })();
    if result.is_err() {
        std::fs::remove_dir_all(&tmp).ok();
    }
    drop(tmp_guard);
    drop(lock);
    let _ = std::fs::remove_file(&lock_path);
    result?;
    if contents == Contents::Output {
        refresh_ancestors(dest);
    }
    Ok(())
}

/// After `dest` was replaced, bring the file lists of the output folders
/// above it up to date (only those whose list was valid for the rest of
/// their files, which stay the user's otherwise).
fn refresh_ancestors(dest: &Path) {
    let Some(new) = read_manifest(dest) else { return };
    let dest_abs = super::inputs::resolve(dest);
    let mut cur = dest_abs.clone();
    while let Some(up) = cur.parent().map(Path::to_path_buf) {
        let Some(mut m) = read_manifest(&up) else { break };
        let Ok(rel) = dest_abs.strip_prefix(&up) else { break };
        let rel = rel.to_string_lossy().replace('\\', "/");
        m.files.retain(|k, _| !(k == &rel || k.starts_with(&format!("{rel}/"))));
        for (k, s) in &new.files {
            m.files.insert(format!("{rel}/{k}"), s.clone());
        }
        if write_manifest(&up, m.files).is_err() {
            break;
        }
        cur = up;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::atomic_write;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_folder_spacearm_did_not_write_is_never_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("mine");
        std::fs::create_dir_all(dest.join("sub")).unwrap();
        std::fs::write(dest.join("sub/notes.md"), b"keep").unwrap();
        let err =
            build_dir_atomically(&dest, Contents::Output, |d| Ok(atomic_write(&d.join("a.md"), b"x")?)).unwrap_err();
        assert!(err.to_string().contains(OUTPUT_MARKER), "{err}");
        assert_eq!(std::fs::read(dest.join("sub/notes.md")).unwrap(), b"keep");
        // Its own output, and an empty folder, are replaced.
        let out = dir.path().join("out");
        build_dir_atomically(&out, Contents::Output, |d| Ok(atomic_write(&d.join("a.md"), b"1")?)).unwrap();
        build_dir_atomically(&out, Contents::Output, |d| Ok(atomic_write(&d.join("b.md"), b"2")?)).unwrap();
        assert!(!out.join("a.md").exists() && out.join("b.md").exists() && out.join(OUTPUT_MARKER).exists());
        let empty = dir.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        build_dir_atomically(&empty, Contents::Output, |d| Ok(atomic_write(&d.join("c.md"), b"3")?)).unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, b"f").unwrap();
        let err = build_dir_atomically(&file, Contents::Output, |_| Ok(()))
            .unwrap_err()
            .to_string();
        assert!(err.contains("is a file"), "{err}");
        assert_eq!(
            names(dir.path()),
            ["empty", "file", "mine", "out"],
            "no temporary folder left behind"
        );
    }

    #[test]
    fn a_file_added_or_changed_makes_the_folder_the_users() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        build_dir_atomically(&out, Contents::Output, |d| {
            crate::io::create_dir_all(&d.join("fig"))?;
            atomic_write(&d.join("fig/a.svg"), b"<svg/>")?;
            Ok(atomic_write(&d.join("summary.md"), b"# s")?)
        })
        .unwrap();
        // Every folder inside carries its own list.
        assert!(out.join("fig").join(OUTPUT_MARKER).is_file());
        check_replaceable(&out.join("fig")).unwrap();
        // A recording copied in.
        std::fs::write(out.join("fig/run01.txt"), b"0\t1").unwrap();
        let err = check_replaceable(&out).unwrap_err().to_string();
        assert!(err.contains("recordings") && err.contains("fig/run01.txt"), "{err}");
        std::fs::remove_file(out.join("fig/run01.txt")).unwrap();
        check_replaceable(&out).unwrap();
        // An edited summary.
        std::fs::write(out.join("summary.md"), b"# my notes").unwrap();
        let err = check_replaceable(&out).unwrap_err().to_string();
        assert!(err.contains("changed") && err.contains("summary.md"), "{err}");
        // A folder of recordings with a marker of an older spacearm.
        let rec = dir.path().join("rec");
        std::fs::create_dir(&rec).unwrap();
        std::fs::write(rec.join(OUTPUT_MARKER), b"This folder was written by spacearm").unwrap();
        std::fs::write(rec.join("truth.json"), b"{}").unwrap();
        let err = check_replaceable(&rec).unwrap_err().to_string();
        assert!(err.contains("never replaces a folder of recordings"), "{err}");
    }

    #[test]
    fn replacing_a_folder_inside_an_output_keeps_the_outer_one_replaceable() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        build_dir_atomically(&out, Contents::Output, |d| {
            crate::io::create_dir_all(&d.join("inner"))?;
            Ok(atomic_write(&d.join("inner/a.md"), b"1")?)
        })
        .unwrap();
        build_dir_atomically(&out.join("inner"), Contents::Output, |d| {
            Ok(atomic_write(&d.join("b.md"), b"2")?)
        })
        .unwrap();
        check_replaceable(&out).unwrap();
    }

    #[test]
    fn recordings_are_never_marked_and_never_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("runs");
        build_dir_atomically(&rec, Contents::Recordings, |d| {
            Ok(atomic_write(&d.join("run01.txt"), b"0\t1")?)
        })
        .unwrap();
        assert!(!rec.join(OUTPUT_MARKER).exists());
        assert!(build_dir_atomically(&rec, Contents::Recordings, |_| Ok(())).is_err());
        assert!(build_dir_atomically(&rec, Contents::Output, |_| Ok(())).is_err());
        assert_eq!(std::fs::read(rec.join("run01.txt")).unwrap(), b"0\t1");
    }

    #[test]
    fn leftovers_of_a_killed_build_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        // A build by a process that is gone: its lock file is free.
        let dead = 4_000_000_000u32; // no such PID
        let tmp = dir.path().join(format!(".out.tmp-{dead}"));
        std::fs::create_dir_all(tmp.join("chapter4")).unwrap();
        std::fs::write(tmp.join("chapter4/big.png"), vec![0u8; 1000]).unwrap();
        std::fs::write(dir.path().join(format!(".out.lock-{dead}")), b"").unwrap();
        // One of an older spacearm, with no lock file.
        std::fs::create_dir_all(dir.path().join(format!(".out.tmp-{}", dead - 1))).unwrap();
        build_dir_atomically(&dir.path().join("out"), Contents::Output, |d| {
            Ok(atomic_write(&d.join("a.md"), b"1")?)
        })
        .unwrap();
        let left = names(dir.path());
        #[cfg(target_os = "linux")]
        assert_eq!(left, ["out"]);
        #[cfg(not(target_os = "linux"))]
        assert!(!left.contains(&format!(".out.tmp-{dead}")), "{left:?}");
    }
}
