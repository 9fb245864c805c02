//! `spacearm simulate` end to end.

#![allow(clippy::needless_range_loop)]

use crate::support;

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

/// `simulate --experiment spot`: the lab's folder layout, read back by the
/// real column map through the written experiment.toml, and diagnosed and
/// analysed with no flags; the same arguments give the same bytes.
#[test]
fn spot_logs_are_read_diagnosed_and_analysed_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let sim = |out: &std::path::Path| {
        spacearm()
            .args([
                "simulate",
                "--experiment",
                "spot",
                "--params",
                "params/spot/red.toml",
                "--runs",
                "2",
                "--seed",
                "4",
                "--form",
                "duration=60",
                "--quiet",
                "--out",
            ])
            .arg(out)
            .assert()
            .success();
    };
    let out = dir.path().join("spot");
    sim(&out);
    let session = spacearm::sim::spot::session_name(4);
    for log in ["ExpLog", "ExpLog1"] {
        let text = std::fs::read_to_string(out.join(&session).join(log)).unwrap();
        assert!(text.lines().all(|l| l.split(',').count() == 81));
    }
    let map = ColumnMap::load(&repo("params/columns/spot-red.toml")).unwrap();
    let runs = spacearm::recording::read_runs(&out, &map).unwrap();
    assert!(runs.failures.is_empty(), "{:?}", runs.failures);
    assert_eq!(runs.runs.len(), 2);
    let again = dir.path().join("again");
    sim(&again);
    for f in ["truth.json", "experiment.toml", &format!("{session}/ExpLog1")] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["experiment"], "spot");
    assert_eq!(truth["runs"][1]["file"], format!("{session}/ExpLog1"));
    let d = spacearm()
        .args(["diagnose", "--quiet", "--out"])
        .arg(dir.path().join("d"))
        .arg(&out)
        .assert()
        .success();
    let _ = d;
    let a = spacearm()
        .args(["analyze", "--out"])
        .arg(dir.path().join("a"))
        .arg(&out)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(text.contains("thrust check of 2 run(s)"), "{text}");
}

/// What SPOT cannot simulate is refused, naming it and why: an effect on the
/// motor current, joint friction the servos hide, a thruster the vehicle
/// lacks, a run too short for its phases, a layout the lab never wrote, a
/// form of another simulator; and nothing is written into a folder that
/// holds anything.
#[test]
fn spot_refuses_what_it_cannot_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let run = |extra: &[&str], out: &std::path::Path| {
        let mut c = spacearm();
        c.args(["simulate", "--experiment", "spot", "--runs", "1", "--quiet"]);
        c.args(extra);
        c.arg("--out").arg(out);
        let o = c.assert().failure();
        String::from_utf8_lossy(&o.get_output().stderr).to_string()
    };
    let out = dir.path().join("never");
    let clip = write("clip.toml", "[[effect]]\nid = \"current_clip\"\ni_max = 0.5\n");
    let e = run(&["--effects", clip.to_str().unwrap()], &out);
    assert!(
        e.contains("current_clip") && e.contains("no") && e.contains("current"),
        "{e}"
    );
    let visc = write("visc.toml", "[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\n");
    let e = run(&["--effects", visc.to_str().unwrap()], &out);
    assert!(e.contains("joint_viscous") && e.contains("servos"), "{e}");
    let thr = write(
        "thr.toml",
        "[[effect]]\nid = \"thruster_scale\"\nthruster = 9\nk = 0.5\n",
    );
    let e = run(&["--effects", thr.to_str().unwrap()], &out);
    assert!(e.contains("thruster 9"), "{e}");
    let e = run(&["--form", "duration=20"], &out);
    assert!(e.contains("too short") && e.contains("45"), "{e}");
    let e = run(&["--layout", "82"], &out);
    assert!(e.contains("--layout 82"), "{e}");
    let e = run(&["--form", "coulomb_smoothing=0.1"], &out);
    assert!(e.contains("unknown form `coulomb_smoothing`"), "{e}");
    assert!(!out.exists(), "nothing written");
    let full = dir.path().join("full");
    std::fs::create_dir(&full).unwrap();
    std::fs::write(full.join("ExpLog"), "a recording").unwrap();
    let e = run(&[], &full);
    assert!(e.contains("not empty"), "{e}");
    assert_eq!(std::fs::read_to_string(full.join("ExpLog")).unwrap(), "a recording");
    // --layout belongs to SPOT.
    let o = spacearm()
        .args([
            "simulate",
            "--experiment",
            "2dof",
            "--runs",
            "1",
            "--layout",
            "80",
            "--out",
        ])
        .arg(dir.path().join("abv"))
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&o.get_output().stderr).contains("only --experiment spot"));
}
