//! The diagnosis of recordings with no torque (issue 11): the momentum
//! audit as the measure of fit, on simulated runs whose truth is known and
//! on the real SPOT excerpt; the simulated folders are SPOT logs with a
//! known truth (issue 19: each effect named or left alone correctly).

/// A SPOT folder simulated with `effects` (TOML text of `[[effect]]` and
/// `[[extra]]` tables), diagnosed by the CLI: the diagnosis JSON.
fn spot_diagnosis(tag: &str, effects: &str, seed: u64, runs: usize) -> serde_json::Value {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join(tag);
    let n = runs.to_string();
    let s = seed.to_string();
    let mut args = vec![
        "simulate",
        "--experiment",
        "spot",
        "--params",
        "params/spot/red.toml",
        "--runs",
        &n,
        "--seed",
        &s,
        "--form",
        "duration=50",
        "--out",
        d.to_str().unwrap(),
    ];
    let fx = tmp.path().join("effects.toml");
    if !effects.is_empty() {
        std::fs::write(&fx, effects).unwrap();
        args.extend(["--effects", fx.to_str().unwrap()]);
    }
    spacearm(&args).success();
    let o = tmp.path().join("out");
    spacearm(&["diagnose", d.to_str().unwrap(), "--out", o.to_str().unwrap(), "-q"]).success();
    serde_json::from_str(&std::fs::read_to_string(o.join(tag).join("diagnosis.json")).unwrap()).unwrap()
}

/// The named effects' (term, first value).
fn named(j: &serde_json::Value) -> Vec<(String, f64)> {
    j["effects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            let id = e["id"].as_str().unwrap().to_string();
            let v = e
                .as_object()
                .unwrap()
                .iter()
                .find(|(k, _)| !matches!(k.as_str(), "id" | "link" | "joint"))
                .and_then(|(_, v)| v.as_f64())
                .unwrap_or(f64::NAN);
            (id, v)
        })
        .collect()
}

#[test]
fn a_base_inertia_error_is_found_from_the_base_motion_alone() {
    // Conservation of angular momentum about the system CM: a base 11 %
    // stiffer in rotation turns less for the same joint path (a ratio near
    // 0.92), while the CM's path, which depends on the masses only, does
    // not change; the shoulder cannot take it (the vehicle file knows it
    // to 5 mm).
    let j = spot_diagnosis(
        "inertia",
        "[[effect]]\nid = \"inertia_error\"\nlink = 0\ninertia = 0.2244\n",
        7,
        8,
    );
    let ratio = j["momentum_audit"]["ratio"].as_f64().unwrap();
    assert!(ratio < 0.95, "{}", j["momentum_audit"]);
    let n = named(&j);
    assert_eq!(n.len(), 1, "{n:?}");
    assert_eq!(n[0].0, "inertia_error");
    assert!((n[0].1 / 0.2244 - 1.0).abs() < 0.05, "{n:?}");
    // Checked run by run on the runs each fit did not see.
    let held = j["held_out"]["runs"].as_array().unwrap();
    let improved = held.iter().filter(|r| r["improved"] == true).count();
    assert!(2 * improved > held.len(), "{improved} of {}", held.len());
}

#[test]
fn a_light_elbow_link_is_told_from_the_base_inertia() {
    // A link 27 % lighter moves the system CM and the arm's share of the
    // angular momentum: the audit sees less rotation, and the fit puts it
    // on the link's mass, not on the base's inertia.
    let j = spot_diagnosis(
        "mass2",
        "[[effect]]\nid = \"mass_error\"\nlink = 2\nmass = 0.2446\n",
        21,
        8,
    );
    let n = named(&j);
    assert_eq!(n.len(), 1, "{n:?}");
    assert_eq!(n[0].0, "mass_error");
    assert!((n[0].1 / 0.2446 - 1.0).abs() < 0.15, "{n:?}");
}

#[test]
fn a_tracked_point_off_the_base_cm_is_found_from_the_translation() {
    // The camera tracks a point 2.5 cm from the base CM: the point moves by
    // the offset turned with the base, the rotation is unchanged, so the
    // rotation audit stays at 1 and the translation names the offset.
    let j = spot_diagnosis(
        "tracked",
        "[[effect]]\nid = \"tracked_point\"\nx = 0.0\ny = 0.025\n",
        21,
        8,
    );
    let ratio = j["momentum_audit"]["ratio"].as_f64().unwrap();
    let sigma = j["momentum_audit"]["ratio_sigma"].as_f64().unwrap();
    assert!((ratio - 1.0).abs() < 3.0 * sigma, "{}", j["momentum_audit"]);
    let e = j["effects"].as_array().unwrap();
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0]["id"], "tracked_point");
    let y = e[0]["y"].as_f64().unwrap();
    assert!((y / 0.025 - 1.0).abs() < 0.15, "{y}");
}

#[test]
fn nothing_is_named_on_clean_runs_nor_on_an_impulse_at_power_on() {
    // Without a wrong parameter the audit holds and no candidate may be
    // named whatever its χ² gain on the noise; an angular impulse at the
    // power-on changes the momentum between the quiet windows, which the
    // audit takes as a step of its own and characterises, but no vehicle
    // parameter may absorb it.
    for (tag, fx) in [
        ("clean", ""),
        (
            "impulse",
            "[[extra]]\nid = \"power_on_impulse\"\nimpulse = 0.0008\nspread = 0.0003\nrandom_sign = true\n",
        ),
    ] {
        let j = spot_diagnosis(tag, fx, 21, 8);
        assert!(named(&j).is_empty(), "{tag}: {:?}", named(&j));
        if tag == "impulse" {
            let u = j["unexplained"].as_array().unwrap();
            assert!(
                u.iter()
                    .any(|u| u["label"].as_str().unwrap().contains("angular momentum step")),
                "{u:?}"
            );
        }
    }
}

fn spacearm(args: &[&str]) -> assert_cmd::assert::Assert {
    assert_cmd::Command::cargo_bin("spacearm")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .assert()
}

const SPOT: [&str; 4] = [
    "--params",
    "params/spot/red.toml",
    "--columns",
    "params/columns/spot-red.toml",
];

/// A copy of the run files of `from` (a repository folder) under `to`,
/// each without its last line: other bytes, so not the same runs (which
/// `--check-on` refuses, issue 20), with nearly the same content, for the
/// mechanics of the check.
fn trimmed_copy(from: &str, to: &std::path::Path, runs: &[&str]) {
    for r in runs {
        let dst = to.join(r);
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        let text =
            std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(from).join(r)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        std::fs::write(&dst, lines[..lines.len() - 1].join("\n") + "\n").unwrap();
    }
}

#[test]
fn the_spot_excerpt_is_diagnosed_by_the_audit_and_checked_on_other_runs() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("dg");
    let other = out.path().join("other");
    trimmed_copy(
        "data/spot",
        &other,
        &[
            "ExperimentData_RED_2023_3_25_11_0/ExpLog3",
            "ExperimentData_RED_2023_3_26_10_16/ExpLog4",
            "ExperimentData_RED_2023_4_7_11_26/ExpLog1",
        ],
    );
    let mut args = vec![
        "diagnose",
        "data/spot",
        "--check-on",
        other.to_str().unwrap(),
        "--out",
        o.to_str().unwrap(),
        "-q",
    ];
    args.extend(SPOT);
    spacearm(&args).success();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("spot/diagnosis.json")).unwrap()).unwrap();
    assert_eq!(j["mode"], "momentum_audit");
    // Three real runs, each with arm motion in the free-floating stretch.
    assert_eq!(j["momentum_audit"]["audited"], 3, "{}", j["momentum_audit"]);
    // Three runs are too few for a jackknife: nothing may be named.
    assert_eq!(j["effects"].as_array().unwrap().len(), 0, "{}", j["effects"]);
    let check = j["check"]["momentum_audit"].as_array().unwrap();
    assert_eq!(check.len(), 3);
    for r in check {
        assert!(
            r["run"].as_str().unwrap().starts_with("ExperimentData_RED_2023_"),
            "{r}"
        );
        let ratio = r["ratio"].as_f64().unwrap();
        assert!(ratio > 0.5 && ratio < 1.5, "{r}");
        assert!(r["ratio_after"].as_f64().is_some(), "{r}");
    }
    for f in [
        "report.md",
        "report.html",
        "momentum_audit.png",
        "momentum_audit.svg",
        "check_momentum_audit.png",
    ] {
        assert!(o.join("spot").join(f).is_file(), "{f}");
    }
    let html = std::fs::read_to_string(o.join("spot/report.html")).unwrap();
    assert!(html.contains("id=\"findings\"") && html.contains("momentum_audit.png"));
}

#[test]
fn check_on_a_folder_that_does_not_exist_is_an_error_naming_it() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("dg");
    let mut args = vec![
        "diagnose",
        "data/spot",
        "--check-on",
        "no/such/days",
        "--out",
        o.to_str().unwrap(),
    ];
    args.extend(SPOT);
    let a = spacearm(&args).failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert!(
        err.contains("--check-on no/such/days") && err.contains("no such folder"),
        "{err}"
    );
    assert!(!o.exists());
}

#[test]
fn check_on_works_for_a_full_diagnosis_too() {
    // The effects found on the thesis's 1-DOF runs, evaluated unchanged on
    // (nearly) the same runs: the JSON, the Markdown and the HTML all carry
    // the check.
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("dg");
    let other = out.path().join("other");
    let runs: Vec<String> = (1..=10).map(|k| format!("run{k:02}.txt")).collect();
    trimmed_copy(
        "data/1dof",
        &other,
        &runs.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
    );
    spacearm(&[
        "diagnose",
        "data/1dof",
        "--experiment",
        "1dof",
        "--check-on",
        other.to_str().unwrap(),
        "--out",
        o.to_str().unwrap(),
        "-q",
    ])
    .success();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("1dof/diagnosis.json")).unwrap()).unwrap();
    assert!(!j["effects"].as_array().unwrap().is_empty());
    let check = j["check"]["momentum_audit"].as_array().unwrap();
    assert_eq!(check.len(), 10);
    assert!(
        check
            .iter()
            .all(|r| r["ratio_after"].is_number() || r["ratio_after"].is_null())
    );
    assert!(
        std::fs::read_to_string(o.join("1dof/report.md"))
            .unwrap()
            .contains(&format!("## Check on {}", other.display()))
    );
    let html = std::fs::read_to_string(o.join("1dof/report.html")).unwrap();
    assert!(
        html.contains("id=\"check\"") && html.contains("check_momentum_audit.png"),
        "check section"
    );
    assert!(o.join("1dof/check_momentum_audit.svg").is_file());
}
