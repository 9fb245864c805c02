//! The SPOT simulator's "done when" (issue 17), checked by an independent
//! audit (tests/suite/support/spot_audit.rs: its own reader and kinematics, none
//! of spacearm's momentum or thrust modules): logs simulated with a thrust
//! scale of 0.8 give a delivered/commanded thrust of 0.8 within 0.03, and
//! logs of a base 10 % more inertial than nominal give a recorded/predicted
//! rotation within 0.02 of what that inertia implies; clean logs give 1.

use crate::support;

use spacearm::effects::Effect;
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::sim::spot::scenario::{SpotForms, SpotScenario};
use spacearm::sim::spot::writer::Layout;
use spacearm::sim::spot::{self, SpotConfig};
use std::path::PathBuf;
use support::repo;
use support::spot_audit::{Lab, rotation_ratio, thrust_ratio};

/// Simulate `runs` logs of `duration` s into a temporary folder; the paths
/// of the logs.
fn simulate(effects: Vec<Effect>, runs: usize, duration: f64, seed: u64) -> (tempfile::TempDir, Vec<PathBuf>) {
    let params = Params::load(&repo("params/spot/red.toml")).unwrap();
    let base = SpotScenario::load(&repo("params/spot/scenario.toml")).unwrap();
    let forms = SpotForms::parse(&[format!("duration={duration}")]).unwrap();
    let cfg = SpotConfig {
        scenario: forms.apply(&base),
        forms,
        params,
        effects,
        spread: vec![],
        extras: vec![],
        seed,
        noise_free: false,
        tol: Tolerances::default(),
        layout: Layout::Fields81,
    };
    let logs = spot::simulate(&cfg, runs).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spot");
    spot::write_folder(
        &out,
        &cfg,
        &logs,
        &repo("params/spot/red.toml"),
        &repo("params/spot/scenario.toml"),
        &repo("params/columns/spot-red.toml"),
    )
    .unwrap();
    let paths = logs.iter().map(|r| out.join(&r.truth.file)).collect();
    (dir, paths)
}

fn pooled_thrust(paths: &[PathBuf]) -> (f64, Vec<f64>) {
    let lab = Lab::nominal();
    let per: Vec<f64> = paths.iter().map(|p| thrust_ratio(p, &lab, 15.0).0).collect();
    (per.iter().sum::<f64>() / per.len() as f64, per)
}

/// Recorded/predicted rotation pooled over runs, each weighted by its
/// predicted rotation squared; and the implied ratio pooled alike.
fn pooled_rotation(paths: &[PathBuf], truth: Option<&Lab>) -> (f64, f64) {
    let lab = Lab::nominal();
    let (mut num, mut den, mut imp) = (0.0, 0.0, 0.0);
    for p in paths {
        let r = rotation_ratio(p, &lab, truth);
        let (ratio, size, implied) = (r.ratio, r.predicted, r.implied);
        eprintln!(
            "  run: ratio {ratio:.4} predicted {size:.4} rad implied {implied:.4} lag {:.3} s",
            r.lag
        );
        num += ratio * size * size;
        imp += implied * size * size;
        den += size * size;
    }
    (num / den, imp / den)
}

#[test]
fn clean_logs_give_the_nominal_thrust_and_rotation() {
    let (_d, paths) = simulate(vec![], 3, 120.0, 11);
    let (k, per) = pooled_thrust(&paths);
    eprintln!("clean: thrust ratio {k:.4} per run {per:.4?}");
    assert!((k - 1.0).abs() < 0.03, "thrust ratio {k} ({per:?})");
    let (rot, _) = pooled_rotation(&paths, None);
    eprintln!("clean: recorded/predicted rotation {rot:.4}");
    assert!((rot - 1.0).abs() < 0.02, "rotation ratio {rot}");
}

#[test]
fn a_thrust_scale_of_0_8_comes_back_within_0_03() {
    let (_d, paths) = simulate(vec![Effect::ThrustScale { k: 0.8 }], 3, 120.0, 12);
    let (k, per) = pooled_thrust(&paths);
    eprintln!("thrust_scale 0.8: thrust ratio {k:.4} per run {per:.4?}");
    assert!((k - 0.8).abs() < 0.03, "thrust ratio {k} ({per:?})");
}

#[test]
fn a_base_inertia_10_percent_high_gives_the_rotation_it_implies() {
    let inertia = 1.1 * 0.20215;
    let (_d, paths) = simulate(vec![Effect::InertiaError { link: 0, inertia }], 6, 50.0, 13);
    let truth = Lab {
        i0: inertia,
        ..Lab::nominal()
    };
    let (rot, implied) = pooled_rotation(&paths, Some(&truth));
    eprintln!("inertia_error[0] +10 %: recorded/predicted {rot:.4}, implied {implied:.4}");
    assert!(implied < 0.97, "a heavier base turns less: implied {implied}");
    assert!(
        (rot - implied).abs() < 0.02,
        "recorded/predicted {rot}, implied {implied}"
    );
}

/// The same audit on the lab's real logs (../shared/spot/logs, when
/// present): the camera's lag behind the servos and the recorded/predicted
/// rotation it finds there, printed for the record (ignored: needs
/// ../shared/spot/logs, or the folder in SPOT_LOGS).
#[test]
#[ignore]
fn the_audit_on_the_real_logs() {
    let root = std::env::var_os("SPOT_LOGS").map_or_else(|| repo("../shared/spot/logs"), PathBuf::from);
    let lab = Lab::nominal();
    let mut paths: Vec<PathBuf> = Vec::new();
    for s in std::fs::read_dir(&root).unwrap_or_else(|e| panic!("{}: {e}", root.display())) {
        for f in std::fs::read_dir(s.unwrap().path()).unwrap() {
            let p = f.unwrap().path();
            if p.file_name().unwrap().to_string_lossy().starts_with("ExpLog") {
                paths.push(p);
            }
        }
    }
    paths.sort();
    for p in &paths {
        let ok = std::panic::catch_unwind(|| rotation_ratio(p, &lab, None));
        match ok {
            Ok(r) if r.predicted.abs() > 0.005 => eprintln!(
                "{}: ratio {:.3} predicted {:.4} rad lag {:.3} s",
                p.strip_prefix(&root).unwrap().display(),
                r.ratio,
                r.predicted,
                r.lag
            ),
            _ => {}
        }
    }
}
