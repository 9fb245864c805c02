//! ARCHITECTURE.md stays true: every file and folder of `src/` it names
//! exists, and every top-level room of `src/` has its row.

use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The backticked tokens of a line.
fn ticks(line: &str) -> Vec<&str> {
    line.split('`').skip(1).step_by(2).collect()
}

/// Whether `dir` holds a file or folder named `name` at any depth.
fn holds(dir: &Path, name: &str) -> bool {
    let name = name.trim_end_matches('/');
    std::fs::read_dir(dir).is_ok_and(|rd| {
        rd.filter_map(Result::ok).any(|e| {
            let p = e.path();
            e.file_name() == name || (p.is_dir() && holds(&p, name))
        })
    })
}

#[test]
fn every_room_and_file_architecture_names_exists() {
    let text = std::fs::read_to_string(repo("ARCHITECTURE.md")).unwrap();
    let mut rooms = Vec::new();
    let mut missing = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| `src/")) {
        let cells: Vec<&str> = line.split(" | ").collect();
        let named: Vec<&str> = ticks(cells[0]);
        for room in &named {
            if !repo(room).exists() {
                missing.push(room.to_string());
            }
            rooms.push(room.trim_end_matches('/').trim_start_matches("src/").to_string());
        }
        // Files named in the row live in its room (at any depth).
        let dirs: Vec<PathBuf> = named.iter().filter(|r| r.ends_with('/')).map(|r| repo(r)).collect();
        for t in ticks(cells.get(1).copied().unwrap_or("")) {
            let is_file = t.ends_with(".rs") || (t.ends_with('/') && !t.contains(' '));
            if is_file
                && !t.contains('*')
                && !t.starts_with("src/")
                && !dirs.iter().any(|d| holds(d, t))
                && !repo(t).exists()
            {
                missing.push(format!("{t} (row {})", named.join(", ")));
            }
            if t.starts_with("src/") && !repo(t).exists() {
                missing.push(t.to_string());
            }
        }
    }
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names what does not exist: {missing:?}"
    );
    let mut absent = Vec::new();
    for e in std::fs::read_dir(repo("src")).unwrap().filter_map(Result::ok) {
        let name = e.file_name().to_string_lossy().into_owned();
        let room = name.trim_end_matches(".rs");
        let is_room = e.path().is_dir() || (name.ends_with(".rs") && name != "lib.rs" && name != "main.rs");
        if is_room && !rooms.iter().any(|r| r.trim_end_matches(".rs") == room) {
            absent.push(name);
        }
    }
    assert!(
        absent.is_empty(),
        "rooms of src/ without a row in ARCHITECTURE.md: {absent:?}"
    );
}
