//! `spacearm analyze` and `spacearm reproduce` end to end.

#![allow(clippy::needless_range_loop)]

use crate::support;

use assert_cmd::Command;
use support::repo;

fn spacearm() -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(repo("."));
    c
}

#[test]
fn analyze_writes_tables_and_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let out = spacearm()
        .args(["analyze", "data/2dof", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("q2_dd") && stdout.contains("10 run(s) analysed"),
        "{stdout}"
    );
    let d = tmp.path().join("2dof");
    for f in [
        "summary.csv",
        "summary.md",
        "COLUMNS.md",
        "run01.csv",
        "run10.csv",
        "joint_motion.png",
        "cm_acceleration.svg",
        "cm_acceleration_closeup.png",
        "base_angular_acceleration.png",
        "joint_acceleration.svg",
    ] {
        assert!(d.join(f).exists(), "missing {f}");
    }
    let csv = std::fs::read_to_string(d.join("run01.csv")).unwrap();
    assert!(csv.starts_with("t_s,q1_rad,q2_rad,"));
    assert_eq!(csv.lines().count(), 434);
}

/// A bare folder of Data.txt-format files (no experiment.toml) analyses
/// with the choices given as flags.
#[test]
fn bare_folder_with_flags() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    std::fs::create_dir(&runs).unwrap();
    for r in ["run01.txt", "run02.txt"] {
        std::fs::copy(repo("data/clean/thruster").join(r), runs.join(r)).unwrap();
    }
    spacearm()
        .args([
            "analyze",
            "--experiment",
            "2dof",
            "--params",
            "params/abv.toml",
            "--thrusters",
            "3",
            "--no-figures",
            "--quiet",
            "--out",
        ])
        .arg(tmp.path().join("out"))
        .arg(&runs)
        .assert()
        .success();
    let summary = std::fs::read_to_string(tmp.path().join("out/runs/summary.csv")).unwrap();
    // The thruster's force reaches the calculated CM acceleration: 0.383 N / 22.097 kg.
    let cm_x = summary.lines().find(|l| l.starts_with("run01,cm_x")).unwrap();
    let rms_calc: f64 = cm_x.split(',').nth(5).unwrap().parse().unwrap();
    assert!((rms_calc - 0.383 / 22.097).abs() < 1e-4, "{cm_x}");
}

#[test]
fn broken_run_is_reported_and_skipped() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    std::fs::create_dir(&runs).unwrap();
    std::fs::copy(repo("data/clean/2dof/run01.txt"), runs.join("run01.txt")).unwrap();
    std::fs::write(runs.join("run02.txt"), "1.0\t2.0\n").unwrap();
    let out = spacearm()
        .args(["analyze", "--no-figures", "--quiet", "--out"])
        .arg(tmp.path().join("out"))
        .arg(&runs)
        .assert()
        .success();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("run02.txt") && err.contains("line 1"), "{err}");
    // The summary says so too, not only the terminal.
    let md = std::fs::read_to_string(tmp.path().join("out/runs/summary.md")).unwrap();
    assert!(
        md.contains("## Skipped runs") && md.contains("run02.txt") && md.contains("line 1"),
        "{md}"
    );
    let out = spacearm()
        .args(["analyze", "--strict", "--no-figures", "--quiet", "--out"])
        .arg(tmp.path().join("out2"))
        .arg(&runs)
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("--strict"), "{err}");
}

/// A folder that cannot be read does not stop the others: they are
/// analysed and written, and the command then exits non-zero naming it.
#[test]
fn one_bad_folder_does_not_block_the_others() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    for cmd in ["analyze", "integrate", "diagnose"] {
        let out = spacearm()
            .args([cmd, "--no-figures", "--quiet", "--out"])
            .arg(tmp.path().join(cmd))
            .arg(&empty)
            .arg("data/1dof")
            .assert()
            .failure();
        let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert!(
            err.contains("1 of 2 folder(s)") && err.contains("empty"),
            "{cmd}: {err}"
        );
        assert!(
            tmp.path().join(cmd).join("1dof/.spacearm-output").exists(),
            "{cmd} wrote 1dof"
        );
        // --strict stops at the first bad folder.
        spacearm()
            .args([cmd, "--strict", "--no-figures", "--quiet", "--out"])
            .arg(tmp.path().join(format!("{cmd}-strict")))
            .arg(&empty)
            .arg("data/1dof")
            .assert()
            .failure();
        assert!(
            !tmp.path().join(format!("{cmd}-strict/1dof")).exists(),
            "{cmd} --strict"
        );
    }
    // A sweep compares the folders that can be used, then says which could not.
    let out = spacearm()
        .args([
            "sweep",
            "--variants",
            "params/variants-thesis.toml",
            "--level",
            "accel",
            "--quiet",
            "--out",
        ])
        .arg(tmp.path().join("sweep"))
        .arg(&empty)
        .arg("data/1dof")
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("1 of 2 folder(s)") && err.contains("empty"),
        "sweep: {err}"
    );
    assert!(tmp.path().join("sweep/results.csv").exists());
}

/// `--out` never deletes a folder spacearm did not write.
#[test]
fn output_never_replaces_a_foreign_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let mine = tmp.path().join("mine");
    std::fs::create_dir_all(mine.join("2dof")).unwrap();
    std::fs::write(mine.join("notes.txt"), "keep").unwrap();
    std::fs::write(mine.join("2dof/notes.txt"), "keep").unwrap();
    let out = spacearm()
        .args(["reproduce", "--quiet", "--out"])
        .arg(&mine)
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    // notes.txt is what the reader would take for a run.
    assert!(err.contains("never replaces a folder of recordings"), "{err}");
    spacearm()
        .args(["analyze", "data/2dof", "--no-figures", "--quiet", "--out"])
        .arg(&mine)
        .assert()
        .failure();
    assert_eq!(std::fs::read_to_string(mine.join("notes.txt")).unwrap(), "keep");
    assert_eq!(std::fs::read_to_string(mine.join("2dof/notes.txt")).unwrap(), "keep");
}

#[test]
fn empty_folder_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let out = spacearm()
        .args(["analyze", "--quiet", "--out"])
        .arg(tmp.path().join("o"))
        .arg(tmp.path())
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains(&tmp.path().display().to_string()), "{err}");
}

#[test]
fn help_has_examples() {
    for cmd in [
        "analyze",
        "reproduce",
        "simulate",
        "integrate",
        "sweep",
        "diagnose",
        "params",
    ] {
        let out = spacearm().args([cmd, "--help"]).assert().success();
        assert!(
            String::from_utf8(out.get_output().stdout.clone())
                .unwrap()
                .contains("Examples"),
            "{cmd}"
        );
    }
}

#[test]
fn integrate_writes_figures_tables_and_verdict() {
    let tmp = tempfile::tempdir().unwrap();
    let out = spacearm()
        .args(["integrate", "data/1dof", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("reproduce the motion"), "{stdout}");
    let d = tmp.path().join("1dof");
    for f in [
        "summary.csv",
        "summary.md",
        "summary.json",
        "run01.csv",
        "base_position_pd.png",
        "base_orientation_fitted.svg",
        "joint_position_measured.png",
    ] {
        assert!(d.join(f).exists(), "missing {f}");
    }
    let csv = std::fs::read_to_string(d.join("run01.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("vision_filled"));
}

#[test]
fn same_named_folders_get_distinct_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    spacearm()
        .args([
            "analyze",
            "data/2dof",
            "data/clean/2dof",
            "--no-figures",
            "--quiet",
            "--out",
        ])
        .arg(tmp.path())
        .assert()
        .success();
    assert!(tmp.path().join("data-2dof/summary.csv").exists() && tmp.path().join("clean-2dof/summary.csv").exists());
}

/// A run with no motion after line 101 cannot determine a PD law: the
/// verdict says so instead of quoting its gains as if they meant something.
#[test]
fn a_run_without_motion_is_flagged_in_the_pd_fit() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    std::fs::create_dir(&runs).unwrap();
    let text = std::fs::read_to_string(repo("data/2dof/run01.txt")).unwrap();
    let short: String = text.lines().take(105).map(|l| format!("{l}\n")).collect();
    std::fs::write(runs.join("run01.txt"), short).unwrap();
    std::fs::copy(repo("data/2dof/run02.txt"), runs.join("run02.txt")).unwrap();
    let out = spacearm()
        .args([
            "integrate",
            "--experiment",
            "2dof",
            "--torque",
            "fitted",
            "--no-figures",
            "--out",
        ])
        .arg(tmp.path().join("out"))
        .arg(&runs)
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("not determined in 1 run(s) (run01)"), "{stdout}");
}

/// `spacearm diagnose DIR --json FILE` end to end: it names the bundled
/// data's effects without being told, writes the reports and the
/// before-and-after figures, and the JSON has the shape in the
/// conventions' identifiers.
#[test]
fn diagnose_names_the_effects_and_writes_its_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let json = tmp.path().join("d.json");
    let out = spacearm()
        .args(["diagnose", "data/2dof", "--json"])
        .arg(&json)
        .arg("--out")
        .arg(tmp.path().join("out"))
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("Viscous friction in joint 1"), "{stdout}");
    let d = tmp.path().join("out/2dof");
    for f in [
        "report.md",
        "report.html",
        "diagnosis.json",
        "before_after_q1_dd.png",
        "before_after_q1_dd.svg",
    ] {
        assert!(d.join(f).exists(), "missing {f}");
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let ids: Vec<&str> = v["effects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    for id in ["joint_viscous", "joint_coulomb", "puck_drag", "torque_constant"] {
        assert!(ids.contains(&id), "{id} not in {ids:?}");
    }
    assert!(v["effects"][0]["uncertainty"].is_object() && v["effects"][0]["evidence"].is_object());
    assert!(v["unexplained"].as_array().unwrap().is_empty(), "{}", v["unexplained"]);
    assert!(v["fit"].is_object());
}
