//! The diagnosis of recordings with no torque (issue 11): the momentum
//! audit as the measure of fit, on simulated runs whose truth is known and
//! on the real SPOT excerpt.

mod support;

use spacearm::diagnose::torque_free::{self, TorqueFree};
use spacearm::effects::Effect;
use spacearm::recording::{ExperimentOverrides, resolve};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate};
use support::{abv, repo};

/// Simulated 2-DOF runs with the currents taken away, diagnosed by the audit.
fn diagnose_sim(effects: &[Effect], seed: u64, runs: usize) -> TorqueFree {
    let cfg = SimConfig {
        spread: vec![],
        experiment: "2dof".into(),
        params: abv(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: effects.to_vec(),
        extras: Vec::new(),
        seed,
        noise_free: false,
        tol: Default::default(),
    };
    let dir = tempfile::tempdir().unwrap();
    let e = resolve(
        dir.path(),
        &ExperimentOverrides {
            experiment: spacearm::recording::ExperimentKind::from_name("2dof"),
            params: Some(repo("params/abv.toml")),
            ..Default::default()
        },
        &repo("params/abv.toml"),
    )
    .unwrap();
    let p = abv();
    let runs: Vec<_> = simulate(&cfg, runs)
        .unwrap()
        .into_iter()
        .map(|r| {
            let mut rec = r.recording;
            rec.current_recorded = false;
            for c in rec.current.iter_mut() {
                c.iter_mut().for_each(|x| *x = f64::NAN);
            }
            let m = spacearm::analysis::run_model(&p, &e, &rec).unwrap().0;
            (rec, m)
        })
        .collect();
    assert!(spacearm::diagnose::audit_fit::torque_free(&runs));
    torque_free::diagnose(dir.path(), e, p, &runs, Vec::new())
}

#[test]
fn a_base_inertia_error_is_found_from_the_base_motion_alone() {
    // Conservation of angular momentum about the CM: a base 15 % stiffer in
    // rotation turns less for the same joint path, and nothing else changes
    // (the CM and the base origin's offset depend on masses only).
    let truth = abv().file.links[0].inertia * 1.15;
    let d = diagnose_sim(
        &[Effect::InertiaError {
            link: 0,
            inertia: truth,
        }],
        5,
        8,
    );
    let best = d.selection.best_supported();
    assert!(!best.is_empty(), "{:#?}", d.selection.steps);
    let f = best[0];
    assert_eq!(f.term, "inertia_error[0]", "{:#?}", d.selection.steps);
    assert!(
        (f.value[0] - truth).abs() < 3.0 * f.sigma[0].max(0.01 * truth),
        "{} ± {} against {truth}",
        f.value[0],
        f.sigma[0]
    );
    // The pooled ratio moves to 1 with it.
    assert!(
        (d.after.ratio - 1.0).abs() < 3.0 * d.after.ratio_sigma.max(0.005),
        "{}",
        d.after.ratio
    );
    // The base is only part of the system's rotational inertia about the
    // CM, so 15 % on it is a few percent of rotation: seen above the noise.
    assert!(
        1.0 - d.nominal.ratio > 3.0 * d.nominal.ratio_sigma,
        "{} ± {}",
        d.nominal.ratio,
        d.nominal.ratio_sigma
    );
}

#[test]
fn nothing_is_named_on_runs_that_conserve_momentum() {
    // Without an external force or a wrong parameter the audit holds and
    // no candidate may be named, whatever its χ² gain on the noise.
    let d = diagnose_sim(&[], 9, 8);
    assert!(
        d.selection.found.is_empty(),
        "{:?}",
        d.selection
            .found
            .iter()
            .map(|f| (&f.term, &f.value, f.z))
            .collect::<Vec<_>>()
    );
    assert!((d.nominal.ratio - 1.0).abs() < 3.0 * d.nominal.ratio_sigma.max(1e-3));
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

#[test]
fn the_spot_excerpt_is_diagnosed_by_the_audit_and_checked_on_other_runs() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("dg");
    let mut args = vec![
        "diagnose",
        "data/spot",
        "--check-on",
        "data/spot",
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
    // the same runs: the JSON, the Markdown and the HTML all carry the check.
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("dg");
    spacearm(&[
        "diagnose",
        "data/1dof",
        "--check-on",
        "data/1dof",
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
            .contains("## Check on data/1dof")
    );
    let html = std::fs::read_to_string(o.join("1dof/report.html")).unwrap();
    assert!(
        html.contains("id=\"check\"") && html.contains("check_momentum_audit.png"),
        "check section"
    );
    assert!(o.join("1dof/check_momentum_audit.svg").is_file());
}
