//! The binary does not depend on the checkout it was built from (issue
//! 13): the bundled recordings and parameter files are built in, so every
//! command's defaults work from any folder, and no path of the build
//! machine appears in anything spacearm writes or says.

use assert_cmd::Command;
use std::path::Path;

/// The repository's absolute path, which must appear nowhere.
const REPO: &str = env!("CARGO_MANIFEST_DIR");

fn spacearm_in(cwd: &Path) -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(cwd);
    c
}

/// Every file under `dir`, recursively.
fn files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

fn contains(hay: &[u8], needle: &str) -> bool {
    hay.windows(needle.len()).any(|w| w == needle.as_bytes())
}

/// (One `reproduce` for the page's checks too: each costs seconds.)
#[test]
fn reproduce_from_another_folder_uses_the_built_in_data_and_names_no_build_path() {
    let w = tempfile::tempdir().unwrap();
    assert!(!w.path().starts_with(REPO));
    let out = spacearm_in(w.path())
        .args(["reproduce", "--out", "r"])
        .assert()
        .success();
    let o = out.get_output();
    for (what, bytes) in [("stdout", &o.stdout), ("stderr", &o.stderr)] {
        assert!(!contains(bytes, REPO), "{what} names {REPO}");
    }
    let all = files(&w.path().join("r"));
    assert!(all.len() > 100, "{} files", all.len());
    for f in &all {
        let bytes = std::fs::read(f).unwrap();
        assert!(!contains(&bytes, REPO), "{} names {REPO}", f.display());
    }
    let index = std::fs::read_to_string(w.path().join("r/index.html")).unwrap();
    assert!(
        index.contains("from the bundled recordings (built in) and the bundled vehicle parameters"),
        "the lead names the data"
    );
    assert!(index.contains("bundled:/data/2dof"));
    // The page holds every figure and table of the thesis it reproduces,
    // and every image it shows exists.
    for n in [
        "Figure 4.3",
        "Figure 4.4",
        "Figure 4.5",
        "Figure 4.6",
        "Figure 4.7",
        "Figure 4.8",
        "Figure 4.9",
        "Figure 4.10",
        "Figure 4.11",
        "Figure 4.12",
        "Figure 4.12(b)",
        "Figure 4.13",
        "Figure 4.14",
        "Figure 4.15",
        "Figure 4.16",
        "Figure 4.17",
        "Figure 4.18",
        "Figure 4.19",
        "Figure 4.20",
        "Table 3.2",
        "Table 3.3",
        "Table 3.4",
        "Table 3.5",
        "Table 3.6",
        "Table 4.1",
        "table 4.2",
    ] {
        assert!(index.contains(n), "index.html lacks {n}");
    }
    let out = w.path().join("r");
    for part in index.split("src=\"").skip(1) {
        let src = &part[..part.find('"').unwrap()];
        assert!(out.join(src).exists(), "{src} missing");
    }
    assert!(out.join("chapter3/params.json").exists());
    // The folders inside are spacearm's too: a later command may replace them.
    spacearm_in(w.path())
        .args([
            "diagnose",
            "bundled:/data/2dof",
            "--no-figures",
            "--quiet",
            "--out",
            "r/diagnose",
        ])
        .assert()
        .success();
}

#[test]
fn default_parameter_files_work_from_another_folder() {
    let w = tempfile::tempdir().unwrap();
    let out = spacearm_in(w.path()).args(["params", "--json"]).assert().success();
    assert!(!contains(&out.get_output().stdout, REPO));
    // Simulate with the built-in vehicle and scenario, then analyse the runs
    // with the built-in vehicle: its experiment.toml names the built-in copy.
    spacearm_in(w.path())
        .args([
            "simulate",
            "--experiment",
            "2dof",
            "--runs",
            "2",
            "--seed",
            "4",
            "--out",
            "runs",
            "-q",
        ])
        .assert()
        .success();
    let exp = std::fs::read_to_string(w.path().join("runs/experiment.toml")).unwrap();
    assert!(exp.contains("params = \"bundled:/params/abv.toml\""), "{exp}");
    let truth = std::fs::read(w.path().join("runs/truth.json")).unwrap();
    assert!(!contains(&truth, REPO));
    std::fs::remove_file(w.path().join("runs/experiment.toml")).unwrap();
    let out = spacearm_in(w.path())
        .args(["analyze", "runs", "--no-figures", "--out", "a"])
        .assert()
        .success();
    assert!(!contains(&out.get_output().stdout, REPO));
    for f in files(&w.path().join("a")) {
        assert!(!contains(&std::fs::read(&f).unwrap(), REPO), "{}", f.display());
    }
    // A parameter file in the working folder is the one used.
    std::fs::create_dir_all(w.path().join("params")).unwrap();
    std::fs::write(w.path().join("params/abv.toml"), "not toml [").unwrap();
    let out = spacearm_in(w.path()).args(["params"]).assert().failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("params/abv.toml"), "{err}");
}

#[test]
fn built_in_folders_can_be_named_and_are_read_only() {
    let w = tempfile::tempdir().unwrap();
    let out = spacearm_in(w.path())
        .args(["analyze", "bundled:/data/1dof", "--no-figures", "--out", "a"])
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("1-DOF (bundled:/data/1dof): 10 run(s) analysed"),
        "{stdout}"
    );
    let out = spacearm_in(w.path())
        .args(["analyze", "bundled:/data/1dof", "--out", "bundled:/x"])
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("cannot be written"), "{err}");
    // A folder that is not built in.
    let out = spacearm_in(w.path())
        .args(["analyze", "bundled:/data/clean/5dof", "--out", "a2"])
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("bundled:/data/clean/5dof: no such folder of runs"),
        "{err}"
    );
}
