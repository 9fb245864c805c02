//! The inputs of this process, so that no output can land on one.
//!
//! Every folder of runs and every file spacearm reads is registered here,
//! by the command line as soon as the paths are known and again by the
//! readers themselves, so that a command cannot forget one. Paths are
//! compared after resolving symbolic links and `..`, so `--out data/..`,
//! `--out ./data` and a link to `data` are all seen for what they are.

use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

/// One registered input: the path as the user gave it and as resolved.
#[derive(Debug, Clone)]
struct Input {
    given: PathBuf,
    resolved: PathBuf,
    is_dir: bool,
}

static INPUTS: Mutex<Vec<Input>> = Mutex::new(Vec::new());

/// Register `path` (a folder of runs, or a file that is read) as an input
/// of this process. Paths that do not exist are ignored: nothing there
/// can be lost.
pub fn register_input(path: &Path) {
    let mut v = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    if v.iter().any(|i| i.given == path) || !path.exists() {
        return;
    }
    let resolved = resolve(path);
    if v.iter().any(|i| i.resolved == resolved) {
        return;
    }
    v.push(Input {
        given: path.to_path_buf(),
        resolved,
        is_dir: path.is_dir(),
    });
}

/// The absolute form of `path` with every symbolic link and `..` resolved,
/// for a path that may not exist yet: the longest existing prefix is
/// canonicalised and the rest is appended lexically (components that do
/// not exist cannot be links).
pub fn resolve(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut cur = PathBuf::new();
    let mut existing = true;
    for c in abs.components() {
        match c {
            Component::Prefix(_) | Component::RootDir => cur.push(c.as_os_str()),
            Component::CurDir => {}
            Component::ParentDir => {
                cur.pop();
            }
            Component::Normal(n) => {
                cur.push(n);
                if existing {
                    match cur.canonicalize() {
                        Ok(c) => cur = c,
                        Err(_) => existing = false,
                    }
                }
            }
        }
    }
    cur
}

/// The files built into the binary (`bundled:/…`) are read-only.
fn refuse_built_in(path: &Path) -> anyhow::Result<()> {
    anyhow::ensure!(
        !crate::bundled::is_bundled(path),
        "{}: names the files built into spacearm, which cannot be written; give a folder or file on disk",
        path.display()
    );
    Ok(())
}

/// An output folder must not equal, contain, or lie inside any input
/// folder, nor equal or contain any input file.
pub fn check_output_dir(dest: &Path) -> anyhow::Result<()> {
    refuse_built_in(dest)?;
    let d = resolve(dest);
    let v = INPUTS.lock().unwrap_or_else(|e| e.into_inner()).clone();
    for i in &v {
        let what = if i.is_dir { "input folder" } else { "input file" };
        if d == i.resolved {
            anyhow::bail!(
                "{}: is the {what} {} of this command; outputs never go into their inputs, give another --out",
                dest.display(),
                i.given.display()
            );
        }
        if i.resolved.starts_with(&d) {
            anyhow::bail!(
                "{}: contains the {what} {} of this command, and writing there could replace it; give an output folder outside the inputs",
                dest.display(),
                i.given.display()
            );
        }
        if i.is_dir && d.starts_with(&i.resolved) {
            anyhow::bail!(
                "{}: lies inside the input folder {} of this command; give an output folder outside the inputs",
                dest.display(),
                i.given.display()
            );
        }
    }
    super::check_writable(dest)
}

/// An output file must not be an input file, nor lie inside an input folder.
pub fn check_output_file(path: &Path) -> anyhow::Result<()> {
    refuse_built_in(path)?;
    let p = resolve(path);
    let v = INPUTS.lock().unwrap_or_else(|e| e.into_inner()).clone();
    for i in &v {
        if p == i.resolved {
            anyhow::bail!(
                "{}: is an input of this command ({}), and spacearm never overwrites an input; give another path",
                path.display(),
                i.given.display()
            );
        }
        if i.is_dir && p.starts_with(&i.resolved) {
            anyhow::bail!(
                "{}: lies inside the input folder {} of this command; write it outside the inputs",
                path.display(),
                i.given.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolve_sees_through_dots_and_links() {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("data");
        std::fs::create_dir_all(data.join("2dof")).unwrap();
        let canon = data.canonicalize().unwrap();
        assert_eq!(resolve(&data.join("2dof/..")), canon);
        assert_eq!(resolve(&data.join("./2dof/../")), canon);
        assert_eq!(resolve(&data.join("new/../2dof")), canon.join("2dof"));
        #[cfg(unix)]
        {
            let link = dir.path().join("link");
            std::os::unix::fs::symlink(&data, &link).unwrap();
            assert_eq!(resolve(&link.join("2dof")), canon.join("2dof"));
            assert_eq!(resolve(&link.join("missing/x")), canon.join("missing/x"));
        }
    }

    #[test]
    fn outputs_never_touch_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("inputs-test-data");
        std::fs::create_dir_all(data.join("2dof")).unwrap();
        std::fs::write(data.join("2dof/run01.txt"), b"x").unwrap();
        register_input(&data.join("2dof"));
        assert!(check_output_dir(&data).is_err(), "contains");
        assert!(check_output_dir(&data.join("2dof")).is_err(), "equals");
        assert!(check_output_dir(&data.join("2dof/out")).is_err(), "inside");
        assert!(check_output_dir(&data.join("other")).is_ok());
        assert!(check_output_file(&data.join("2dof/run01.txt")).is_err());
        assert!(check_output_file(&data.join("2dof/new.json")).is_err());
        assert!(check_output_file(&data.join("d.json")).is_ok());
    }
}
