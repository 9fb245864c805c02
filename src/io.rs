//! Output helpers: every file spacearm writes goes through [`atomic_write`],
//! so that an interrupted run never leaves a half-written file behind.

use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` atomically: write a temporary file in the same
/// directory, flush it to disk, then rename it over `path`.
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
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Create a directory and its parents, with the path in the error.
pub fn create_dir_all(path: &Path) -> anyhow::Result<()> {
    use anyhow::Context;
    std::fs::create_dir_all(path).with_context(|| format!("cannot create directory {}", path.display()))
}

/// The file that marks a folder as spacearm's output, which spacearm may
/// therefore replace as a whole.
pub const OUTPUT_MARKER: &str = ".spacearm-output";

const MARKER_TEXT: &str =
    "This folder was written by spacearm, which replaces it as a whole when it writes here again.\n";

/// Mark `dir` as spacearm's output (see [`OUTPUT_MARKER`]): every folder
/// a command writes carries it, including those inside `reproduce`'s, so
/// that a later command may replace them.
pub fn mark_output(dir: &Path) -> anyhow::Result<()> {
    atomic_write(&dir.join(OUTPUT_MARKER), MARKER_TEXT.as_bytes())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", dir.join(OUTPUT_MARKER).display()))
}

/// Whether `dest` may be replaced as a whole: it does not exist, is an
/// empty folder, or holds spacearm's marker. Anything else (a folder of
/// the user's, a file) is refused, so `--out .` cannot delete a repository.
pub fn check_replaceable(dest: &Path) -> anyhow::Result<()> {
    if !dest.exists() {
        return Ok(());
    }
    anyhow::ensure!(
        dest.is_dir(),
        "{}: exists and is not a folder; give another output path",
        dest.display()
    );
    if dest.join(OUTPUT_MARKER).is_file() {
        return Ok(());
    }
    let empty = std::fs::read_dir(dest).map(|mut d| d.next().is_none()).unwrap_or(false);
    anyhow::ensure!(
        empty,
        "{}: the folder exists and spacearm did not write it (no {OUTPUT_MARKER} file in it), so it will not replace it; give another output folder, or remove this one first",
        dest.display()
    );
    Ok(())
}

/// Build a directory atomically: `fill` writes into a fresh temporary
/// sibling of `dest`, which then replaces `dest` (an existing `dest` is moved
/// aside and deleted only after the rename succeeded). If `fill` fails,
/// nothing at `dest` changes. `dest` must be replaceable
/// ([`check_replaceable`]); the new folder gets the marker.
pub fn build_dir_atomically(dest: &Path, fill: impl FnOnce(&Path) -> anyhow::Result<()>) -> anyhow::Result<()> {
    use anyhow::Context;
    check_replaceable(dest)?;
    let parent = match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    create_dir_all(&parent)?;
    let name = dest
        .file_name()
        .with_context(|| format!("{}: not a directory name", dest.display()))?
        .to_string_lossy()
        .to_string();
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).ok();
    }
    create_dir_all(&tmp)?;
    if let Err(e) = fill(&tmp).and_then(|_| mark_output(&tmp)) {
        std::fs::remove_dir_all(&tmp).ok();
        return Err(e);
    }
    if dest.exists() {
        let old = parent.join(format!(".{name}.old-{}", std::process::id()));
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
    fn a_folder_spacearm_did_not_write_is_never_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("mine");
        std::fs::create_dir_all(dest.join("sub")).unwrap();
        std::fs::write(dest.join("sub/notes.txt"), b"keep").unwrap();
        let err = build_dir_atomically(&dest, |d| Ok(atomic_write(&d.join("a.txt"), b"x")?)).unwrap_err();
        assert!(err.to_string().contains(OUTPUT_MARKER), "{err}");
        assert_eq!(std::fs::read(dest.join("sub/notes.txt")).unwrap(), b"keep");
        // Its own output, and an empty folder, are replaced.
        let out = dir.path().join("out");
        build_dir_atomically(&out, |d| Ok(atomic_write(&d.join("a.txt"), b"1")?)).unwrap();
        build_dir_atomically(&out, |d| Ok(atomic_write(&d.join("b.txt"), b"2")?)).unwrap();
        assert!(!out.join("a.txt").exists() && out.join("b.txt").exists() && out.join(OUTPUT_MARKER).exists());
        let empty = dir.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        build_dir_atomically(&empty, |d| Ok(atomic_write(&d.join("c.txt"), b"3")?)).unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, b"f").unwrap();
        assert!(build_dir_atomically(&file, |_| Ok(())).is_err());
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 4, "no temporary folder left behind: {names:?}");
    }

    #[test]
    fn atomic_write_into_missing_dir_fails_cleanly() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing").join("a.txt");
        assert!(atomic_write(&p, b"x").is_err());
    }
}
