//! `spacearm simulate` end to end.

#![allow(clippy::needless_range_loop)]

mod support;

use assert_cmd::Command;
use spacearm::recording::{ColumnMap, read_runs};
use support::repo;

fn spacearm() -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(repo("."));
    c
}

#[test]
fn writes_readable_runs_truth_and_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    spacearm()
        .args([
            "simulate",
            "--experiment",
            "1dof",
            "--runs",
            "3",
            "--seed",
            "9",
            "--effects",
            "params/effects/thesis-suspected.toml",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let runs = read_runs(&out, &ColumnMap::data_txt()).unwrap();
    assert!(runs.failures.is_empty(), "{:?}", runs.failures);
    assert_eq!(runs.runs.len(), 3);
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["experiment"], "1dof");
    assert!(
        truth["effects"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["id"] == "torque_constant" && e["k_tau"] == 7.2)
    );
    assert!(truth["runs"][0]["q2_locked"].is_f64());
    let exp = spacearm::recording::resolve(&out, &Default::default(), &repo("params/abv.toml")).unwrap();
    assert_eq!(exp.kind.name(), "1dof");
    assert!(
        exp.params_path.exists(),
        "experiment.toml points at the parameter file: {}",
        exp.params_path.display()
    );
}

#[test]
fn same_arguments_give_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["a", "b"] {
        spacearm()
            .args([
                "simulate",
                "--experiment",
                "thruster",
                "--runs",
                "2",
                "--seed",
                "4",
                "--quiet",
                "--out",
            ])
            .arg(dir.path().join(name))
            .assert()
            .success();
    }
    for f in ["run01.txt", "run02.txt", "truth.json", "experiment.toml"] {
        assert_eq!(
            std::fs::read(dir.path().join("a").join(f)).unwrap(),
            std::fs::read(dir.path().join("b").join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn never_writes_into_a_folder_that_holds_anything() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("keep.txt"), "mine").unwrap();
    let out = spacearm()
        .args(["simulate", "--experiment", "2dof", "--runs", "1", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("never replaces a folder of recordings"), "{err}");
    assert_eq!(std::fs::read_to_string(dir.path().join("keep.txt")).unwrap(), "mine");
}

#[test]
fn bad_effects_file_names_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let eff = dir.path().join("e.toml");
    std::fs::write(&eff, "[[effect]]\nid = \"joint_viscous\"\njoint = 4\nb = 0.1\n").unwrap();
    let out = spacearm()
        .args(["simulate", "--experiment", "2dof", "--runs", "1", "--effects"])
        .arg(&eff)
        .arg("--out")
        .arg(dir.path().join("o"))
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("e.toml") && err.contains("joint"), "{err}");
    assert!(!dir.path().join("o").exists(), "nothing written on failure");
}

#[test]
fn unknown_experiment_lists_the_known_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = spacearm()
        .args(["simulate", "--experiment", "3dof", "--out"])
        .arg(dir.path().join("o"))
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("1dof") && err.contains("thruster"), "{err}");
}
