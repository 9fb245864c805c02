//! The momentum audit (issue 11): conservation of angular and linear
//! momentum about the system CM predicts the base's rotation and
//! translation along the recorded joint path, with no torque and no clock.

use crate::support;

use spacearm::effects::Effect;
use spacearm::momentum::{BasePath, ExternalModel, Lines, audit_run};
use spacearm::recording::{ExperimentOverrides, read_runs, resolve};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate};
use support::{abv, repo};

fn sim(
    experiment: &str,
    effects: &[Effect],
    noise_free: bool,
    seed: u64,
    runs: usize,
) -> Vec<spacearm::recording::Recording> {
    let cfg = SimConfig {
        spread: vec![],
        experiment: experiment.into(),
        params: abv(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: effects.to_vec(),
        extras: Vec::new(),
        seed,
        noise_free,
        tol: Default::default(),
    };
    simulate(&cfg, runs).unwrap().into_iter().map(|r| r.recording).collect()
}

fn model_for(
    rec: &spacearm::recording::Recording,
    experiment: &str,
    params: &spacearm::params::Params,
) -> spacearm::model::Model {
    let dir = tempfile::tempdir().unwrap();
    let e = resolve(
        dir.path(),
        &ExperimentOverrides {
            experiment: spacearm::recording::ExperimentKind::from_name(experiment),
            params: Some(repo("params/abv.toml")),
            ..Default::default()
        },
        &repo("params/abv.toml"),
    )
    .unwrap();
    spacearm::analysis::run_model(params, &e, rec).unwrap().0
}

/// The audit of a run with the nominal model and no external force.
fn nominal_audit(m: &spacearm::model::Model, rec: &spacearm::recording::Recording) -> spacearm::momentum::RunAudit {
    audit_run(
        m,
        &ExternalModel::default(),
        &BasePath::from_recording(m, rec, false),
        Lines::Quiet,
    )
    .unwrap()
    .audit
}

#[test]
fn conservation_predicts_the_recorded_rotation_on_noise_free_runs() {
    for exp in ["1dof", "2dof", "thruster"] {
        for rec in sim(exp, &[], true, 11, 2) {
            let m = model_for(&rec, exp, &abv());
            let p = BasePath::from_recording(&m, &rec, exp == "thruster");
            let ext = ExternalModel {
                thrusters: if exp == "thruster" { vec![3] } else { vec![] },
                ..Default::default()
            };
            let a = audit_run(&m, &ext, &p, Lines::Quiet).unwrap().audit;
            eprintln!(
                "{exp}: ratio {:.5} ± {:.5}, translation {:.4} ± {:.4}, predicted {:.3} rad, {:.1} mm",
                a.ratio,
                a.ratio_sigma,
                a.translation_ratio,
                a.translation_sigma,
                a.predicted_rotation,
                1e3 * a.predicted_translation
            );
            assert!(a.audited(), "{exp}: {:?}", a.status);
            assert!((a.ratio - 1.0).abs() < 2e-3, "{exp}: ratio {}", a.ratio);
        }
    }
}

/// A base inertia 3 % above the model's: the base turns 2–3 % less than
/// predicted, and the audit says so on runs with the simulator's noise.
#[test]
fn a_few_percent_inertia_error_is_seen_above_the_noise() {
    let truth = [Effect::InertiaError {
        link: 0,
        inertia: 0.251 * 1.03,
    }];
    let mut flagged = 0;
    for rec in sim("2dof", &truth, false, 21, 4) {
        let m = model_for(&rec, "2dof", &abv());
        let p = BasePath::from_recording(&m, &rec, false);
        let a = audit_run(&m, &ExternalModel::default(), &p, Lines::Quiet)
            .unwrap()
            .audit;
        eprintln!(
            "ratio {:.4} ± {:.4} (z {:.1}), translation {:.3} ± {:.3}",
            a.ratio, a.ratio_sigma, a.z, a.translation_ratio, a.translation_sigma
        );
        // The base is about a third of H_θθ here, so 3 % on it is ~0.8 % on the rotation.
        assert!(a.ratio < 0.995 && a.ratio > 0.985, "{}", a.ratio);
        flagged += a.rotation_mismatch as usize;
        let mut p_true = abv();
        p_true.file.links[0].inertia = 0.251 * 1.03;
        let mt = model_for(&rec, "2dof", &p_true);
        let t = audit_run(&mt, &ExternalModel::default(), &p, Lines::Quiet)
            .unwrap()
            .audit;
        assert!(t.z < 3.0, "with the true inertia: {} ± {}", t.ratio, t.ratio_sigma);
        // Inertia does not move the CM: the translation holds.
        assert!(
            (a.translation_ratio - 1.0).abs() < 4.0 * a.translation_sigma + 0.01,
            "{}",
            a.translation_ratio
        );
    }
    assert_eq!(flagged, 4);
}

/// Clean runs with sensor noise: no mismatch beyond the noise, in ours and
/// in the independent simulator's.
#[test]
fn clean_runs_pass_the_audit() {
    let mut seen = 0;
    for rec in sim("2dof", &[], false, 31, 4) {
        let m = model_for(&rec, "2dof", &abv());
        let a = nominal_audit(&m, &rec);
        eprintln!("ours: ratio {:.4} ± {:.4}", a.ratio, a.ratio_sigma);
        assert!(a.z < 4.0, "ratio {} ± {}", a.ratio, a.ratio_sigma);
        seen += 1;
    }
    for name in ["clean-1dof", "clean-2dof", "clean-thruster", "noisefree-2dof"] {
        let dir = support::samples().join(name);
        let e = resolve(&dir, &ExperimentOverrides::default(), &repo("params/abv.toml")).unwrap();
        let params = e.load_params(&dir).unwrap();
        let runs = read_runs(&dir, &e.columns).unwrap();
        for rec in &runs.runs {
            let m = spacearm::analysis::run_model(&params, &e, rec).unwrap().0;
            let ext = ExternalModel {
                thrusters: e.thrusters.clone(),
                ..Default::default()
            };
            let a = audit_run(
                &m,
                &ext,
                &BasePath::from_recording(&m, rec, !e.thrusters.is_empty()),
                Lines::Quiet,
            )
            .unwrap()
            .audit;
            eprintln!(
                "{name}: ratio {:.5} ± {:.5} translation {:.4} ± {:.4}",
                a.ratio, a.ratio_sigma, a.translation_ratio, a.translation_sigma
            );
            assert!(a.audited());
            assert!(
                (a.ratio - 1.0).abs() < 4.0 * a.ratio_sigma + 2e-3,
                "{name}: {} ± {}",
                a.ratio,
                a.ratio_sigma
            );
            assert!(
                !a.drift_mismatch,
                "{name}: quiet rms {} against noise {}",
                a.quiet_rms, a.noise_theta
            );
            seen += 1;
        }
    }
    assert!(seen >= 15);
}

/// Puck drag is an external force: the nominal audit fails, and the audit
/// with the drag in its propagation holds.
#[test]
fn puck_drag_breaks_conservation_and_the_propagation_with_it_restores_it() {
    for rec in sim("2dof", &[Effect::PuckDrag { c: 1.0 }], false, 41, 2) {
        let m = model_for(&rec, "2dof", &abv());
        let p = BasePath::from_recording(&m, &rec, false);
        let nominal = audit_run(&m, &ExternalModel::default(), &p, Lines::Quiet)
            .unwrap()
            .audit;
        let with = audit_run(
            &m,
            &ExternalModel {
                drag: 1.0,
                ..Default::default()
            },
            &p,
            Lines::Quiet,
        )
        .unwrap()
        .audit;
        eprintln!(
            "nominal {:.4} ± {:.4} (quiet rms {:.2e}, noise {:.2e}) → with drag {:.4} ± {:.4} (quiet rms {:.2e})",
            nominal.ratio,
            nominal.ratio_sigma,
            nominal.quiet_rms,
            nominal.noise_theta,
            with.ratio,
            with.ratio_sigma,
            with.quiet_rms
        );
        assert!(nominal.rotation_mismatch && nominal.drift_mismatch);
        assert!(!with.rotation_mismatch && !with.drift_mismatch);
        assert!(with.z < 4.0, "{} ± {}", with.ratio, with.ratio_sigma);
    }
}

#[test]
fn a_stretch_with_no_arm_motion_is_nothing_to_audit_not_a_perfect_ratio() {
    // With the joints still, conservation predicts no rotation at all: a
    // ratio of recorded to predicted would be 0/0, so there is nothing to
    // audit, and it must say so rather than report 1 ± 0.
    let mut rec = sim("2dof", &[], false, 41, 1).remove(0);
    for q in rec.q.iter_mut() {
        let first = q.iter().copied().find(|x| x.is_finite()).unwrap();
        q.iter_mut().for_each(|x| *x = first);
    }
    let m = model_for(&rec, "2dof", &abv());
    let a = nominal_audit(&m, &rec);
    assert!(!a.audited());
    match &a.status {
        spacearm::momentum::AuditStatus::NothingToAudit { reason } => {
            assert!(reason.contains("too small to measure"), "{reason}")
        }
        s => panic!("{s:?}"),
    }
    assert!(a.ratio.is_nan() && !a.rotation_mismatch);
}

#[test]
fn base_friction_in_the_simulator_and_in_the_propagation_agree() {
    // Two implementations of the same physics: the simulator integrates
    // −c v_cm and −c_rot θ̇ as generalized forces; the audit's propagation
    // changes L and v_cm line by line. With the true friction in the
    // propagation, conservation's prediction is the recording again.
    let (c, c_rot) = (0.5, 0.05);
    for rec in sim("2dof", &[Effect::BaseFriction { c, c_rot }], false, 43, 2) {
        let m = model_for(&rec, "2dof", &abv());
        let p = BasePath::from_recording(&m, &rec, false);
        let nominal = audit_run(&m, &ExternalModel::default(), &p, Lines::Quiet)
            .unwrap()
            .audit;
        let with = audit_run(
            &m,
            &ExternalModel {
                base_friction: (c, c_rot),
                ..Default::default()
            },
            &p,
            Lines::Quiet,
        )
        .unwrap()
        .audit;
        assert!(
            nominal.rotation_mismatch || nominal.drift_mismatch,
            "friction must break conservation: {} ± {}",
            nominal.ratio,
            nominal.ratio_sigma
        );
        assert!(
            !with.drift_mismatch,
            "quiet rms {:.2e} noise {:.2e}",
            with.quiet_rms, with.noise_theta
        );
        assert!(with.z < 4.0, "{} ± {}", with.ratio, with.ratio_sigma);
    }
}
