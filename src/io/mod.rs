//! Everything spacearm writes to disk goes through this module, which makes
//! two promises:
//!
//! * **A recording is never lost.** Inputs (folders of runs, parameter and
//!   column files) are registered as they are named or read ([`inputs`]);
//!   no output folder may equal, contain or lie inside one, and no output
//!   file may overwrite one. A folder is replaced as a whole only when its
//!   `.spacearm-output` file lists every file in it, unchanged since
//!   spacearm wrote it ([`outdir`]); a folder of recordings never has one.
//! * **Nothing is half-written.** Files are written to a temporary sibling
//!   and renamed into place ([`atomic_write`]); folders are built in a
//!   temporary sibling ([`build_dir_atomically`]). Ctrl-C removes what was
//!   in progress, and the temporary folders of a process that was killed
//!   are removed by the next run ([`interrupt`]).

pub mod inputs;
pub mod interrupt;
pub mod outdir;

pub use inputs::{check_output_dir, check_output_file, register_input};
pub use outdir::{Contents, OUTPUT_MARKER, build_dir_atomically, check_replaceable};

use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` atomically: write a temporary file in the same
/// directory, flush it to disk, then rename it over `path`.
///
/// This is the low-level primitive for files inside folders spacearm is
/// building; a file at a path the user chose goes through
/// [`write_user_file`], which also checks the path against the inputs.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{}: not a file path", path.display()),
        )
    })?;
    let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let guard = interrupt::Pending::temp(&tmp);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    drop(guard);
    result
}

/// Check, before any work, that an output at `path` (a folder built in a
/// temporary sibling and renamed into place, or a file written through a
/// temporary sibling) can be written: a file is created and removed in
/// the nearest existing folder above it, where the temporary sibling (and
/// any missing parent) will go. A read-only mount fails here, not after
/// the work is done.
pub fn check_writable(path: &Path) -> anyhow::Result<()> {
    let mut dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    while !dir.exists() {
        match dir.parent() {
            Some(d) if !d.as_os_str().is_empty() => dir = d.to_path_buf(),
            _ => {
                dir = std::path::PathBuf::from(".");
                break;
            }
        }
    }
    let probe = dir.join(format!(".spacearm-probe.{}", std::process::id()));
    let guard = interrupt::Pending::temp(&probe);
    let made = std::fs::OpenOptions::new().write(true).create_new(true).open(&probe);
    let result = match made {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(anyhow::anyhow!(
            "{}: cannot be written: nothing can be created in {} ({e}); give an output on a writable file system (checked before any work)",
            path.display(),
            dir.display()
        )),
    };
    drop(guard);
    result
}

/// What identifies a JSON file as spacearm's own: its top-level object (or
/// every element of its top-level array) has this key, with a value that
/// starts with "spacearm".
pub const WRITTEN_BY: &str = "written_by";

/// The value of [`WRITTEN_BY`] in the files this version writes.
pub fn written_by(command: &str) -> String {
    format!("spacearm {} {command}", env!("CARGO_PKG_VERSION"))
}

/// Write a JSON report to a path the user named (`--json FILE`): the path
/// must not be, or lie inside, an input ([`check_output_file`]), and an
/// existing file there is replaced only if spacearm wrote it (a JSON file
/// carrying [`WRITTEN_BY`]). The write is atomic.
pub fn write_user_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    check_user_json(path)?;
    let text = serde_json::to_string_pretty(value)? + "\n";
    atomic_write(path, text.as_bytes()).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
}

/// The checks of [`write_user_json`], to make before the work that
/// produces the report, so that a bad path fails at once.
pub fn check_user_json(path: &Path) -> anyhow::Result<()> {
    check_output_file(path)?;
    check_writable(path)?;
    if path.is_dir() {
        anyhow::bail!(
            "{}: is a folder; --json names the file to write the report to",
            path.display()
        );
    }
    if path.exists() {
        let ours = std::fs::read(path)
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .is_some_and(|v| is_spacearm_json(&v));
        anyhow::ensure!(
            ours,
            "{}: exists and spacearm did not write it (it is not a spacearm JSON report), so it will not overwrite it; give another path, or remove the file first",
            path.display()
        );
    }
    Ok(())
}

/// Whether a parsed JSON value is a report spacearm wrote (see [`WRITTEN_BY`]).
pub fn is_spacearm_json(v: &serde_json::Value) -> bool {
    let tagged = |o: &serde_json::Value| {
        o.get(WRITTEN_BY)
            .and_then(|w| w.as_str())
            .is_some_and(|w| w.starts_with("spacearm"))
    };
    match v {
        serde_json::Value::Array(a) => !a.is_empty() && a.iter().all(tagged),
        o => tagged(o),
    }
}

/// Create a directory and its parents, with the path in the error.
pub fn create_dir_all(path: &Path) -> anyhow::Result<()> {
    use anyhow::Context;
    std::fs::create_dir_all(path).with_context(|| format!("cannot create directory {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        atomic_write(&p, b"one").unwrap();
        atomic_write(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn atomic_write_into_missing_dir_fails_cleanly() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing").join("a.txt");
        assert!(atomic_write(&p, b"x").is_err());
    }

    #[test]
    fn user_json_refuses_a_file_spacearm_did_not_write() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("run01.txt");
        std::fs::write(&run, b"0.0\t1\t2\n").unwrap();
        let v = serde_json::json!({ WRITTEN_BY: written_by("test"), "effects": [] });
        let err = write_user_json(&run, &v).unwrap_err().to_string();
        assert!(err.contains("did not write"), "{err}");
        assert_eq!(std::fs::read(&run).unwrap(), b"0.0\t1\t2\n");
        // Its own report is replaced; a fresh path is written.
        let out = dir.path().join("d.json");
        write_user_json(&out, &v).unwrap();
        write_user_json(&out, &v).unwrap();
        // Foreign JSON is refused too.
        let other = dir.path().join("other.json");
        std::fs::write(&other, b"{\"effects\": []}").unwrap();
        assert!(write_user_json(&other, &v).is_err());
    }
}
