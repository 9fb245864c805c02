//! Builds the table of the files `spacearm` carries inside the binary
//! (`src/bundled.rs`): the bundled recordings `reproduce` reads and the
//! parameter files the commands' defaults name, so that the binary works
//! from any folder and on any machine, whatever became of the checkout it
//! was built from. The generated file holds one `include_bytes!` per file;
//! no path of the build machine ends up in the binary's data.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The folders built in, relative to the package root: the recordings and
/// their clean twins (`reproduce` fits §4.6's torque scale on both to
/// reconcile it with the diagnosis), the SPOT excerpt (287 KB of real logs,
/// for `reproduce`'s SPOT section), and the parameter files.
const ROOTS: [&str; 6] = [
    "data/1dof",
    "data/2dof",
    "data/thruster",
    "data/clean",
    "data/spot",
    "params",
];

fn collect(root: &Path, rel: &Path, out: &mut Vec<(String, PathBuf)>) {
    let dir = root.join(rel);
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().expect("a name").to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        let r = rel.join(&name);
        if p.is_dir() {
            collect(root, &r, out);
        } else if p.is_file() {
            let key = r
                .components()
                .map(|c| c.as_os_str().to_string_lossy())
                .collect::<Vec<_>>()
                .join("/");
            out.push((key, p));
        }
    }
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for r in ROOTS {
        println!("cargo:rerun-if-changed={r}");
        collect(&root, Path::new(r), &mut files);
    }
    println!("cargo:rerun-if-changed=build.rs");
    files.sort();
    let mut src = String::from("&[\n");
    for (key, path) in &files {
        writeln!(src, "    ({key:?}, include_bytes!({:?})),", path.display().to_string()).expect("write");
    }
    src.push_str("]\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("bundled_files.rs");
    std::fs::write(&out, src).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
}
