//! No recording is ever lost, whatever paths the user types (issue 13).
//!
//! Each test makes a scratch copy of the repository's `data/` and `params/`,
//! points a command's `--out` or `--json` at or above an input, and checks
//! that the command refuses and that every input file is byte-identical
//! afterwards. The interrupted-run tests check that a killed or
//! Ctrl-C'd `reproduce` leaves nothing behind for ever.

use crate::support;

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use support::repo;

fn spacearm(cwd: &Path) -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(cwd);
    c
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                m.insert(p.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    m
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let t = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &t);
        } else {
            std::fs::copy(&p, &t).unwrap();
        }
    }
}

/// A scratch workspace holding data/2dof, data/1dof and params/.
fn workspace() -> tempfile::TempDir {
    let w = tempfile::tempdir().unwrap();
    for d in ["data/1dof", "data/2dof"] {
        copy_dir(&repo(d), &w.path().join(d));
    }
    copy_dir(&repo("params"), &w.path().join("params"));
    w
}

fn stderr(c: &mut Command) -> String {
    let out = c.assert().failure();
    String::from_utf8(out.get_output().stderr.clone()).unwrap()
}

/// The five commands of the report, each aimed at the folder of recordings
/// or above it: all refuse, exit non-zero and lose nothing.
#[test]
fn outputs_aimed_at_recordings_are_refused_and_nothing_is_lost() {
    let w = workspace();
    let before = snapshot(&w.path().join("data"));
    let cases: Vec<Vec<&str>> = vec![
        vec!["analyze", "data/2dof", "--out", "data", "--no-figures"],
        vec!["diagnose", "data/2dof", "--out", "data", "--no-figures"],
        vec!["integrate", "data/2dof", "--out", "data", "--no-figures"],
        vec![
            "sweep",
            "data/2dof",
            "--variants",
            "params/variants-thesis.toml",
            "--out",
            "data/2dof",
            "--no-figures",
        ],
        vec!["reproduce", "--data", "data", "--out", "data/1dof"],
        vec!["analyze", "data/2dof", "--out", "data/2dof", "--no-figures"],
        vec!["analyze", "data/2dof", "--out", "data/2dof/analysis", "--no-figures"],
        vec!["analyze", "data/2dof", "--out", "data/../data", "--no-figures"],
        vec!["analyze", "data/2dof", "--out", ".", "--no-figures"],
        vec!["diagnose", "data/2dof", "--json", "data/2dof/run01.txt", "--no-figures"],
        vec![
            "diagnose",
            "data/2dof",
            "--json",
            "data/2dof/experiment.toml",
            "--no-figures",
        ],
    ];
    for args in &cases {
        let err = stderr(spacearm(w.path()).args(args).arg("-q"));
        assert!(
            err.contains("input") || err.contains("recordings"),
            "{args:?}: the refusal should say why: {err}"
        );
        assert_eq!(
            snapshot(&w.path().join("data")),
            before,
            "{args:?} changed the recordings"
        );
    }
}

/// A folder of recordings is never replaced, even one that spacearm's own
/// simulator wrote: simulated runs carry no output marker.
#[test]
fn simulated_recordings_are_never_replaced() {
    let w = workspace();
    let sim = w.path().join("sim");
    spacearm(w.path())
        .args([
            "simulate",
            "--experiment",
            "2dof",
            "--runs",
            "1",
            "--seed",
            "3",
            "-q",
            "--out",
            "sim",
        ])
        .assert()
        .success();
    assert!(!sim.join(".spacearm-output").exists());
    let before = snapshot(&sim);
    // As an output folder of a command reading other runs.
    let err = stderr(spacearm(w.path()).args(["analyze", "data/1dof", "--out", ".", "--no-figures", "-q"]));
    assert!(err.contains("input"), "{err}");
    let parent = w.path().join("outs");
    std::fs::create_dir(&parent).unwrap();
    std::fs::rename(&sim, parent.join("1dof")).unwrap();
    let err = stderr(spacearm(w.path()).args(["analyze", "data/1dof", "--out", "outs", "--no-figures", "-q"]));
    assert!(err.contains("recordings"), "{err}");
    assert_eq!(snapshot(&parent.join("1dof")), before);
    // And by the simulator itself.
    let err = stderr(spacearm(w.path()).args([
        "simulate",
        "--experiment",
        "2dof",
        "--runs",
        "1",
        "-q",
        "--out",
        "outs/1dof",
    ]));
    assert!(err.contains("never replaces a folder of recordings"), "{err}");
    assert_eq!(snapshot(&parent.join("1dof")), before);
}

/// A recording copied into an output folder makes that folder the user's.
#[test]
fn an_output_folder_with_a_recording_in_it_is_kept() {
    let w = workspace();
    spacearm(w.path())
        .args(["analyze", "data/2dof", "--out", "out", "--no-figures", "-q"])
        .assert()
        .success();
    std::fs::copy(
        w.path().join("data/2dof/run01.txt"),
        w.path().join("out/2dof/run01.txt"),
    )
    .unwrap();
    let err = stderr(spacearm(w.path()).args(["analyze", "data/2dof", "--out", "out", "--no-figures", "-q"]));
    assert!(err.contains("recordings") && err.contains("run01.txt"), "{err}");
    assert!(w.path().join("out/2dof/run01.txt").exists());
}

/// `--json` replaces only a report spacearm wrote.
#[test]
fn json_never_overwrites_a_file_spacearm_did_not_write() {
    let w = workspace();
    std::fs::write(w.path().join("notes.json"), b"{\"mine\": true}").unwrap();
    let err = stderr(spacearm(w.path()).args(["diagnose", "data/2dof", "--json", "notes.json", "--no-figures", "-q"]));
    assert!(err.contains("did not write"), "{err}");
    assert_eq!(std::fs::read(w.path().join("notes.json")).unwrap(), b"{\"mine\": true}");
    for _ in 0..2 {
        spacearm(w.path())
            .args([
                "diagnose",
                "data/1dof",
                "--out",
                "o",
                "--json",
                "d.json",
                "--no-figures",
                "-q",
            ])
            .assert()
            .success();
    }
}

/// `--out` naming an existing file is an error that says so.
#[test]
fn out_naming_a_file_is_a_clear_error() {
    let w = workspace();
    std::fs::write(w.path().join("README.md"), b"# mine").unwrap();
    let err = stderr(spacearm(w.path()).args(["analyze", "data/2dof", "--out", "README.md", "-q"]));
    assert!(err.contains("is a file") && !err.contains("os error"), "{err}");
    let err = stderr(spacearm(w.path()).args(["reproduce", "--out", "README.md", "-q"]));
    assert!(err.contains("is a file"), "{err}");
    assert_eq!(std::fs::read(w.path().join("README.md")).unwrap(), b"# mine");
}

#[cfg(unix)]
fn hidden_leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with('.'))
        .collect()
}

/// A `reproduce` killed outright leaves its temporary folder; the next run
/// removes it. One interrupted by Ctrl-C (SIGINT) removes its own.
#[cfg(unix)]
#[test]
fn interrupted_reproduce_leaves_nothing_for_ever() {
    let w = tempfile::tempdir().unwrap();
    // Four runs of each bundled folder: a shorter reproduce, the same code.
    for e in ["1dof", "2dof", "thruster"] {
        let d = w.path().join("data").join(e);
        std::fs::create_dir_all(&d).unwrap();
        for k in 1..=4 {
            let r = format!("run{k:02}.txt");
            std::fs::copy(repo(&format!("data/{e}")).join(&r), d.join(&r)).unwrap();
        }
        std::fs::copy(repo(&format!("data/{e}/experiment.toml")), d.join("experiment.toml")).unwrap();
    }
    let bin = assert_cmd::cargo::cargo_bin("spacearm");
    let start = || {
        std::process::Command::new(&bin)
            .current_dir(w.path())
            .args(["reproduce", "--data", "data", "--out", "r", "-q"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    // Wait until the temporary folder exists, then signal.
    let wait_for_tmp = || {
        for _ in 0..400 {
            if hidden_leftovers(w.path()).iter().any(|n| n.contains(".tmp-")) {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        panic!("reproduce never started writing");
    };
    let mut child = start();
    wait_for_tmp();
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    assert!(
        !hidden_leftovers(w.path()).is_empty(),
        "SIGKILL leaves the temporary folder"
    );
    spacearm(w.path())
        .args(["reproduce", "--data", "data", "--out", "r", "-q"])
        .assert()
        .success();
    assert!(
        hidden_leftovers(w.path()).is_empty(),
        "{:?}",
        hidden_leftovers(w.path())
    );
    assert!(w.path().join("r/index.html").is_file());

    let mut child = start();
    wait_for_tmp();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap();
    assert!(!code.success());
    assert!(
        hidden_leftovers(w.path()).is_empty(),
        "{:?}",
        hidden_leftovers(w.path())
    );
    assert!(w.path().join("r/index.html").is_file(), "the earlier output is kept");
}
