//! The diagnosis's recovery matrix: blind identification of every effect of
//! the vocabulary, at two magnitudes, several seeds and sensor-noise levels,
//! in company (pairs), and of clean runs, on all three experiments.
//!
//! 261 folders of 10 simulated runs each: about 20 s on two cores, so it
//! runs with the rest of `cargo test`. It writes its table to
//! `target/recovery-matrix.md`; `scripts/recovery-matrix.sh` runs it and
//! copies the table into BENCHMARKS.md.
//!
//! A case is *right* when the effects named are exactly the ones switched
//! on (kinds, joints and links) and every parameter is within 15 % of the
//! effect's size (the tolerance; no allowance for the estimate's
//! own uncertainty). A *false positive* is a case that names an effect
//! that was not switched on.

mod support;

use rayon::prelude::*;
use spacearm::diagnose::{Identification, Inputs, identify, select::Thresholds};
use spacearm::effects::Effect;
use spacearm::recording::{ColumnMap, Experiment, ExperimentKind, Recording};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate};
use std::fmt::Write as _;
use support::{abv, effect_sizes, effect_values, repo, same_effect_kind};

struct Case {
    group: String,
    experiment: &'static str,
    effects: Vec<Effect>,
    noise: f64,
    seed: u64,
}

struct Outcome {
    right: bool,
    extra: bool,
    missed: bool,
    worst_error: f64,
    /// Each parameter's error over the effect's size.
    errors: Vec<f64>,
}

fn scaled(s: &Scenario, k: f64) -> Scenario {
    let mut s = s.clone();
    let n = &mut s.sensors;
    n.vision_m *= k;
    n.vision_rad *= k;
    n.gyro_dps *= k;
    n.accel_g *= k;
    n.current_noise *= k;
    n.rate_report_noise *= k;
    s
}

fn identify_case(c: &Case, scenario: &Scenario) -> Identification {
    let params = abv();
    let cfg = SimConfig {
        experiment: c.experiment.into(),
        params: params.clone(),
        scenario: scaled(scenario, c.noise),
        effects: c.effects.clone(),
        extras: Vec::new(),
        seed: c.seed,
        noise_free: false,
        tol: Default::default(),
    };
    let runs = simulate(&cfg, 10).expect("simulate");
    let kind = ExperimentKind::from_name(c.experiment).expect("kind");
    let (thrusters, locks) = kind.preset();
    let exp = Experiment {
        kind,
        params_path: repo("params/abv.toml"),
        thrusters,
        locks,
        columns: ColumnMap::data_txt(),
        inferred: None,
        warnings: Vec::new(),
    };
    let pairs: Vec<(Recording, spacearm::model::Model)> = runs
        .into_iter()
        .map(|r| {
            let (m, _) = spacearm::analysis::run_model(&params, &exp, &r.recording).expect("model");
            (r.recording, m)
        })
        .collect();
    identify(&Inputs {
        runs: &pairs,
        params: &params,
        experiment: &exp,
        thresholds: &Thresholds::default(),
    })
}

fn judge(c: &Case, id: &Identification) -> Outcome {
    let params = abv();
    let found: Vec<&spacearm::diagnose::Found> = id.found.iter().collect();
    let extra = found
        .iter()
        .any(|f| !c.effects.iter().any(|t| same_effect_kind(&f.effect, t)));
    let mut missed = false;
    let mut within = true;
    let mut worst: f64 = 0.0;
    let mut errors = Vec::new();
    for t in &c.effects {
        let Some(f) = found.iter().find(|f| same_effect_kind(&f.effect, t)) else {
            missed = true;
            continue;
        };
        for ((a, b), size) in effect_values(&f.effect)
            .into_iter()
            .zip(effect_values(t))
            .zip(effect_sizes(t, &params))
        {
            let err = (a - b).abs() / size.max(1e-300);
            worst = worst.max(err);
            errors.push(err);
            if err > TOLERANCE {
                within = false;
            }
        }
    }
    Outcome {
        right: !extra && !missed && within,
        extra,
        missed,
        worst_error: worst,
        errors,
    }
}

/// A parameter is right within this fraction of the effect's size.
const TOLERANCE: f64 = 0.15;

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn cases() -> Vec<Case> {
    let full: Vec<(&str, Effect, Effect)> = vec![
        (
            "joint_viscous 1",
            Effect::JointViscous { joint: 1, b: 0.08 },
            Effect::JointViscous { joint: 1, b: 0.04 },
        ),
        (
            "joint_viscous 2",
            Effect::JointViscous { joint: 2, b: 0.04 },
            Effect::JointViscous { joint: 2, b: 0.02 },
        ),
        (
            "joint_coulomb 1",
            Effect::JointCoulomb { joint: 1, f: 0.15 },
            Effect::JointCoulomb { joint: 1, f: 0.075 },
        ),
        (
            "joint_coulomb 2",
            Effect::JointCoulomb { joint: 2, f: 0.1 },
            Effect::JointCoulomb { joint: 2, f: 0.05 },
        ),
        ("puck_drag", Effect::PuckDrag { c: 0.3 }, Effect::PuckDrag { c: 0.15 }),
        (
            "table_tilt",
            Effect::TableTilt { gx: 0.01, gy: -0.005 },
            Effect::TableTilt { gx: -0.004, gy: 0.003 },
        ),
        (
            "torque_constant 1",
            Effect::TorqueConstant { joint: 1, k_tau: 7.2 },
            Effect::TorqueConstant { joint: 1, k_tau: 6.6 },
        ),
        (
            "torque_constant 2",
            Effect::TorqueConstant { joint: 2, k_tau: 5.0 },
            Effect::TorqueConstant { joint: 2, k_tau: 5.5 },
        ),
        (
            "current_clip",
            Effect::CurrentClip { i_max: 0.6 },
            Effect::CurrentClip { i_max: 0.75 },
        ),
        (
            "imu_offset",
            Effect::ImuOffset { x: -0.09, y: 0.03 },
            Effect::ImuOffset { x: -0.105, y: 0.015 },
        ),
        (
            "gyro_bias",
            Effect::GyroBias { bias: 0.5 },
            Effect::GyroBias { bias: -0.25 },
        ),
        (
            "inertia_error 0",
            Effect::InertiaError { link: 0, inertia: 0.30 },
            Effect::InertiaError {
                link: 0,
                inertia: 0.226,
            },
        ),
        (
            "inertia_error 1",
            Effect::InertiaError {
                link: 1,
                inertia: 0.018,
            },
            Effect::InertiaError {
                link: 1,
                inertia: 0.0115,
            },
        ),
        (
            "inertia_error 2",
            Effect::InertiaError {
                link: 2,
                inertia: 0.0075,
            },
            Effect::InertiaError {
                link: 2,
                inertia: 0.0065,
            },
        ),
        (
            "encoder_delay",
            Effect::EncoderDelay { samples: 2 },
            Effect::EncoderDelay { samples: 1 },
        ),
    ];
    let mut v = Vec::new();
    for (group, big, small) in &full {
        for (e, mag) in [(big, "strong"), (small, "weak")] {
            for noise in [1.0, 2.0] {
                for seed in 1..=3 {
                    v.push(Case {
                        group: format!("2dof {group} ({mag})"),
                        experiment: "2dof",
                        effects: vec![*e],
                        noise,
                        seed,
                    });
                }
            }
        }
    }
    let pairs: Vec<Vec<Effect>> = vec![
        vec![Effect::JointViscous { joint: 1, b: 0.08 }, Effect::PuckDrag { c: 0.3 }],
        vec![
            Effect::TorqueConstant { joint: 1, k_tau: 7.2 },
            Effect::JointCoulomb { joint: 2, f: 0.1 },
        ],
        vec![
            Effect::TableTilt { gx: 0.01, gy: -0.005 },
            Effect::GyroBias { bias: 0.5 },
        ],
        vec![
            Effect::ImuOffset { x: -0.09, y: 0.03 },
            Effect::InertiaError { link: 0, inertia: 0.3 },
        ],
        vec![
            Effect::EncoderDelay { samples: 2 },
            Effect::JointViscous { joint: 1, b: 0.08 },
        ],
        vec![Effect::CurrentClip { i_max: 0.6 }, Effect::PuckDrag { c: 0.3 }],
        vec![
            Effect::JointViscous { joint: 1, b: 0.08 },
            Effect::JointCoulomb { joint: 1, f: 0.15 },
        ],
        vec![
            Effect::TorqueConstant { joint: 2, k_tau: 5.0 },
            Effect::InertiaError {
                link: 1,
                inertia: 0.018,
            },
        ],
    ];
    for p in &pairs {
        for seed in 1..=3 {
            v.push(Case {
                group: "2dof pairs".into(),
                experiment: "2dof",
                effects: p.clone(),
                noise: 1.0,
                seed,
            });
        }
    }
    let thesis = vec![
        Effect::PuckDrag { c: 0.3 },
        Effect::JointViscous { joint: 1, b: 0.08 },
        Effect::JointViscous { joint: 2, b: 0.04 },
        Effect::JointCoulomb { joint: 1, f: 0.15 },
        Effect::JointCoulomb { joint: 2, f: 0.1 },
        Effect::TorqueConstant { joint: 1, k_tau: 7.2 },
        Effect::TorqueConstant { joint: 2, k_tau: 7.0 },
    ];
    for seed in 1..=3 {
        v.push(Case {
            group: "2dof the thesis's seven".into(),
            experiment: "2dof",
            effects: thesis.clone(),
            noise: 1.0,
            seed,
        });
    }
    for noise in [0.5, 1.0, 2.0] {
        for seed in 1..=5 {
            v.push(Case {
                group: "2dof clean".into(),
                experiment: "2dof",
                effects: vec![],
                noise,
                seed,
            });
        }
    }
    // Joint 2 is braced in the 1-DOF experiment: its effects cannot show.
    let one: Vec<Vec<Effect>> = vec![
        vec![],
        vec![Effect::JointViscous { joint: 1, b: 0.08 }],
        vec![Effect::JointCoulomb { joint: 1, f: 0.15 }],
        vec![Effect::TorqueConstant { joint: 1, k_tau: 7.2 }],
        vec![Effect::PuckDrag { c: 0.3 }],
        vec![Effect::GyroBias { bias: 0.5 }],
        vec![Effect::TableTilt { gx: 0.01, gy: -0.005 }],
    ];
    let thr: Vec<Vec<Effect>> = vec![
        vec![],
        vec![Effect::PuckDrag { c: 0.3 }],
        vec![Effect::TableTilt { gx: 0.01, gy: -0.005 }],
        vec![Effect::JointViscous { joint: 1, b: 0.08 }],
        vec![Effect::TorqueConstant { joint: 2, k_tau: 5.0 }],
        thesis.clone(),
    ];
    for (exp, list) in [("1dof", &one), ("thruster", &thr)] {
        for e in list {
            let name = if e.is_empty() {
                "clean".to_string()
            } else if e.len() > 2 {
                "the thesis's seven".into()
            } else {
                e.iter().map(|x| x.id()).collect::<Vec<_>>().join(" + ")
            };
            for seed in 1..=3 {
                v.push(Case {
                    group: format!("{exp} {name}"),
                    experiment: exp,
                    effects: e.clone(),
                    noise: 1.0,
                    seed: 100 + seed,
                });
            }
        }
    }
    v
}

#[test]
fn recovery_matrix() {
    let scenario = Scenario::load(&repo("params/scenario.toml")).expect("scenario");
    let cases = cases();
    let t0 = std::time::Instant::now();
    let outcomes: Vec<Outcome> = cases
        .par_iter()
        .map(|c| judge(c, &identify_case(c, &scenario)))
        .collect();
    let elapsed = t0.elapsed().as_secs_f64();

    let mut table = String::new();
    let _ = writeln!(
        table,
        "| case | folders | right | missed | extra named | median error / effect size | worst |"
    );
    let _ = writeln!(table, "|---|---:|---:|---:|---:|---:|---:|");
    let mut groups: Vec<String> = Vec::new();
    for c in &cases {
        if !groups.contains(&c.group) {
            groups.push(c.group.clone());
        }
    }
    let mut failures = Vec::new();
    for g in &groups {
        let idx: Vec<usize> = (0..cases.len()).filter(|&i| &cases[i].group == g).collect();
        let n = idx.len();
        let right = idx.iter().filter(|&&i| outcomes[i].right).count();
        let missed = idx.iter().filter(|&&i| outcomes[i].missed).count();
        let extra = idx.iter().filter(|&&i| outcomes[i].extra).count();
        let worst = idx.iter().map(|&i| outcomes[i].worst_error).fold(0.0, f64::max);
        let med = median(idx.iter().flat_map(|&i| outcomes[i].errors.iter().copied()).collect());
        let (m, w) = if cases[idx[0]].effects.is_empty() {
            ("—".to_string(), "—".to_string())
        } else {
            (format!("{:.1} %", 100.0 * med), format!("{:.0} %", 100.0 * worst))
        };
        let _ = writeln!(table, "| {g} | {n} | {right} | {missed} | {extra} | {m} | {w} |");
        for &i in &idx {
            let o = &outcomes[i];
            if !o.right {
                let why = if o.extra {
                    "an effect named that was not there".to_string()
                } else if o.missed {
                    "missed".to_string()
                } else {
                    format!("a parameter off by {:.0} % of the effect's size", 100.0 * o.worst_error)
                };
                let what: Vec<String> = cases[i].effects.iter().map(|e| format!("{e:?}")).collect();
                failures.push(format!(
                    "{g}, noise ×{}, seed {} [{}]: {why}",
                    cases[i].noise,
                    cases[i].seed,
                    what.join(", ")
                ));
            }
        }
    }
    let n = cases.len();
    let right = outcomes.iter().filter(|o| o.right).count();
    let extra = outcomes.iter().filter(|o| o.extra).count();
    let all_errors: Vec<f64> = outcomes.iter().flat_map(|o| o.errors.iter().copied()).collect();
    let within = all_errors.iter().filter(|e| **e <= TOLERANCE).count();
    let _ = writeln!(
        table,
        "\n{right} of {n} folders right ({:.1} %: exactly the effects switched on, every parameter within {:.0} % of the effect's size), {extra} with an effect named that was not there; of the {} parameters estimated, {within} within {:.0} %, median error {:.1} %; {:.0} s on this machine.",
        100.0 * right as f64 / n as f64,
        100.0 * TOLERANCE,
        all_errors.len(),
        100.0 * TOLERANCE,
        100.0 * median(all_errors.clone()),
        elapsed
    );
    if !failures.is_empty() {
        let _ = writeln!(table, "\nNot right:\n");
        for f in &failures {
            let _ = writeln!(table, "- {f}");
        }
    }
    println!("{table}");
    let out = std::env::var("RECOVERY_MATRIX_OUT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| repo("target/recovery-matrix.md"));
    spacearm::io::atomic_write(&out, table.as_bytes()).expect("write the table");
    assert_eq!(extra, 0, "false positives:\n{table}");
    assert!(right as f64 >= 0.95 * n as f64, "fewer than 95 % right:\n{table}");
}
