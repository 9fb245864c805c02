//! The recovery matrix for recordings without torque: SPOT folders
//! simulated with known truth (`simulate --experiment spot`), read through
//! the real column map, and judged blind, the counterpart of
//! tests/suite/recovery_matrix.rs for the momentum audit and the thruster model.
//!
//! Every class of issue 17 (clean runs; the base's and each link's mass and
//! inertia; the shoulder's position; the tracked point; both inertia and
//! mass; the thrusters' scale overall, per thruster and per axis, and a
//! shared supply; the table's tilt and a slope that varies over it; base
//! friction; a parameter that differs from run to run), two kinds of
//! physics outside the vocabulary (an angular impulse while the arm powers
//! on, a shortest valve opening), an arm left unpowered, and the camera lag
//! of issue 19's hypothesis. Each class has folders on TUNING seeds (the
//! ones to tune a diagnosis on) and on UNTOUCHED seeds (only to score); the
//! table reports both.
//!
//! What is judged, per folder: the torque-free diagnosis (`diagnose`'s
//! momentum audit and its candidates) and its thrust model
//! (`thrusters::fit`, issue 18: the effects it names, `thrust_scale`,
//! `thrust_axis_scale`, `thruster_scale`, `thrust_valve_decay`,
//! `table_slope`). `analyze`'s pooled delivered/commanded ratio names
//! nothing; when the thrust model was not fitted (too few runs or too short
//! a controlled phase) the matrix reads that ratio as naming `thrust_scale`
//! = its ratio when it is more than 5σ and 0.03 from 1. A folder is *right* when the effects named
//! are exactly the truth's, each parameter within 15 % of the effect's size
//! (outside the vocabulary: nothing named). A *false positive* is a named
//! effect the truth does not have. *Honest ambiguity*: nothing named, and
//! the truth's effect is the best-supported candidate or one of the rivals
//! the diagnosis says it cannot tell it from (the table says which pair and
//! their paired t). Everything else is *missed*.
//!
//! `spot_matrix_smoke` runs a few folders with the rest of `cargo test`;
//! the whole matrix is `#[ignore]`d and run by `scripts/spot-matrix.sh`,
//! which copies its table into BENCHMARKS.md. `SPOT_MATRIX_ONLY=text` keeps
//! the classes whose name contains `text`; `SPOT_MATRIX_OUT` names the
//! table's file.

use crate::support;

use rayon::prelude::*;
use spacearm::diagnose::{self, Outcome};
use spacearm::effects::{Effect, Spread, ThrustAxis};
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::sim::extras::Extra;
use spacearm::sim::spot::scenario::{SpotForms, SpotScenario};
use spacearm::sim::spot::writer::Layout;
use spacearm::sim::spot::{self, SpotConfig};
use spacearm::thrusters::measure::{FolderThrust, ThrustOptions, analyze_run_thrust};
use std::fmt::Write as _;
use support::{effect_sizes, effect_values, repo, same_effect_kind};

/// A parameter is right within this fraction of the effect's size.
const TOLERANCE: f64 = 0.15;
/// Seeds to tune on, and seeds only to score.
const TUNING: [u64; 2] = [101, 102];
const UNTOUCHED: [u64; 3] = [202, 203, 204];
/// Runs per folder and each run's experiment time (s) in the whole matrix:
/// the power-on motion the torque-free audit reads, and a controlled phase
/// of 45 s, longer than the thrust check's shortest (22 s).
const RUNS: usize = 5;
const DURATION: f64 = 60.0;

#[derive(Clone)]
struct Class {
    name: &'static str,
    effects: Vec<Effect>,
    spread: Vec<Spread>,
    extras: Vec<Extra>,
    forms: Vec<&'static str>,
}

fn class(name: &'static str, effects: Vec<Effect>) -> Class {
    Class {
        name,
        effects,
        spread: vec![],
        extras: vec![],
        forms: vec![],
    }
}

fn classes() -> Vec<Class> {
    let p = red();
    let l = &p.file.links;
    let shoulder = l[0].next;
    vec![
        class("clean", vec![]),
        class(
            "inertia_error[0] +10 %",
            vec![Effect::InertiaError {
                link: 0,
                inertia: 1.1 * l[0].inertia,
            }],
        ),
        class(
            "inertia_error[0] −10 %",
            vec![Effect::InertiaError {
                link: 0,
                inertia: 0.9 * l[0].inertia,
            }],
        ),
        class(
            "mass_error[0] +5 %",
            vec![Effect::MassError {
                link: 0,
                mass: 1.05 * l[0].mass,
            }],
        ),
        class(
            "mass_error[1] +30 %",
            vec![Effect::MassError {
                link: 1,
                mass: 1.3 * l[1].mass,
            }],
        ),
        class(
            "mass_error[2] −27 %",
            vec![Effect::MassError {
                link: 2,
                mass: 0.73 * l[2].mass,
            }],
        ),
        class(
            "mass_error[3] +50 %",
            vec![Effect::MassError {
                link: 3,
                mass: 1.5 * l[3].mass,
            }],
        ),
        class(
            "inertia_error[1] +50 %",
            vec![Effect::InertiaError {
                link: 1,
                inertia: 1.5 * l[1].inertia,
            }],
        ),
        class(
            "joint_position[1] 2 cm",
            vec![Effect::JointPosition {
                joint: 1,
                x: shoulder[0] + 0.02,
                y: shoulder[1],
            }],
        ),
        class("tracked_point 2.5 cm", vec![Effect::TrackedPoint { x: 0.025, y: 0.0 }]),
        class(
            "inertia_error[0] +10 % and mass_error[2] −27 %",
            vec![
                Effect::InertiaError {
                    link: 0,
                    inertia: 1.1 * l[0].inertia,
                },
                Effect::MassError {
                    link: 2,
                    mass: 0.73 * l[2].mass,
                },
            ],
        ),
        class("thrust_scale 0.8", vec![Effect::ThrustScale { k: 0.8 }]),
        class(
            "thruster_scale[1] 0.7",
            vec![Effect::ThrusterScale { thruster: 1, k: 0.7 }],
        ),
        class(
            "thrust_axis_scale[y] 0.85",
            vec![Effect::ThrustAxisScale {
                axis: ThrustAxis::Y,
                k: 0.85,
            }],
        ),
        class(
            "thrust_valve_decay m 0.15, n0 2",
            vec![Effect::ThrustValveDecay { m: 0.15, n0: 2.0 }],
        ),
        class(
            "table_tilt 0.5 mrad",
            vec![Effect::TableTilt { gx: 0.0045, gy: -0.002 }],
        ),
        class(
            "table_slope varying over the table",
            vec![Effect::TableSlope {
                gx: 0.002,
                gy: 0.001,
                gxx: 0.002,
                gxy: 0.0,
                gyx: 0.0,
                gyy: -0.002,
            }],
        ),
        class("base_friction", vec![Effect::BaseFriction { c: 0.2, c_rot: 0.005 }]),
        Class {
            spread: vec![[("k".to_string(), 0.1)].into_iter().collect()],
            ..class(
                "thrust_scale 0.8, 1σ 0.1 between runs",
                vec![Effect::ThrustScale { k: 0.8 }],
            )
        },
        Class {
            extras: vec![Extra::PowerOnImpulse {
                impulse: 0.002,
                spread: 0.0005,
                duration: 0.5,
                random_sign: true,
            }],
            ..class("power_on_impulse (outside the vocabulary)", vec![])
        },
        Class {
            forms: vec!["min_pulse=0.02"],
            ..class("shortest valve opening 20 ms (a form, outside the vocabulary)", vec![])
        },
        Class {
            // 75 s: a thrusters-only log needs 1200 lines kept (60 s at 20 Hz keeps fewer).
            forms: vec!["arm=unpowered", "duration=75"],
            ..class("arm unpowered, thrust_scale 0.8", vec![Effect::ThrustScale { k: 0.8 }])
        },
        Class {
            forms: vec!["camera_lag=[0.25,0.4]"],
            ..class("clean, camera lag 0.25-0.4 s", vec![])
        },
    ]
}

fn red() -> Params {
    Params::load(&repo("params/spot/red.toml")).unwrap()
}

/// What the tools said about one folder.
struct Outcomes {
    named: Vec<Effect>,
    ambiguous: Option<(Effect, Vec<String>, Vec<f64>)>,
    audit: Option<(f64, f64)>,
    thrust: Option<(f64, f64)>,
    /// The thrust model's form and scales, or why it was not fitted.
    model: String,
    note: String,
}

/// Simulate a folder, write it, and judge it blind.
fn run_folder(c: &Class, seed: u64, runs: usize, duration: f64) -> Outcomes {
    let base = SpotScenario::load(&repo("params/spot/scenario.toml")).unwrap();
    let mut pairs: Vec<String> = vec![format!("duration={duration}")];
    pairs.extend(c.forms.iter().map(|s| s.to_string()));
    let forms = SpotForms::parse(&pairs).unwrap();
    let cfg = SpotConfig {
        scenario: forms.apply(&base),
        forms,
        params: red(),
        effects: c.effects.clone(),
        spread: c.spread.clone(),
        extras: c.extras.clone(),
        seed,
        noise_free: false,
        tol: Tolerances::default(),
        layout: Layout::Fields81,
    };
    let logs: Vec<_> = (0..runs).map(|i| spot::simulate_run(&cfg, i).unwrap()).collect();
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
    let mut o = Outcomes {
        named: vec![],
        ambiguous: None,
        audit: None,
        thrust: None,
        model: String::new(),
        note: String::new(),
    };
    let folder = match diagnose::read_folder(&out, &Default::default(), &repo("params/spot/red.toml"), false) {
        Ok(f) => f,
        Err(e) => {
            let e = e.to_string().replace(&format!("{}: ", out.display()), "");
            // The first run skipped, by its reason (after its path).
            let why = e
                .lines()
                .nth(1)
                .and_then(|l| l.split_once(": "))
                .map(|(_, r)| format!(" (first skipped: {})", r.trim()))
                .unwrap_or_default();
            o.note = format!("not read: {}{}", first_line(&e), first_line(&why));
            return o;
        }
    };
    let opt = ThrustOptions::default();
    let thrust: Vec<_> = folder
        .runs
        .iter()
        .map(|(r, m)| analyze_run_thrust(m, r, &opt))
        .collect();
    let proxy = FolderThrust::new(thrust, &opt).pooled.map(|p| {
        let (r, s) = (p.acceleration.ratio, p.acceleration.ratio_sigma);
        o.thrust = Some((r, s));
        ((r - 1.0).abs() > (5.0 * s).max(0.03)).then_some(Effect::ThrustScale { k: r })
    });
    match diagnose::diagnose_any(
        &out,
        &Default::default(),
        &repo("params/spot/red.toml"),
        &Default::default(),
        false,
        &|| {},
    ) {
        Ok(Outcome::TorqueFree(d)) => {
            o.audit = d.nominal.pooled.as_ref().map(|p| (p.ratio, p.sigma));
            o.named.extend(d.effects());
            match d.thrust.as_ref().filter(|t| t.status == "fitted") {
                Some(t) => {
                    o.named.extend(t.effects.iter().cloned());
                    o.model = format!(
                        "{:?}{} {}",
                        t.form,
                        if t.m > 0.0 {
                            format!(" m {:.2}", t.m)
                        } else {
                            String::new()
                        },
                        t.groups
                            .iter()
                            .map(|g| format!("{} {:.3}±{:.3}", g.group, g.k, g.sigma))
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                }
                None => {
                    o.named.extend(proxy.flatten());
                    o.model = d.thrust.as_ref().map_or("no wrench".into(), |t| t.status.clone());
                }
            }
            if let Some(a) = &d.selection.ambiguous {
                o.ambiguous = Some((a.best.effect(), a.alternatives.clone(), a.paired_t.clone()));
            }
        }
        Ok(Outcome::Full(_)) => o.note = "diagnosed in full (it should not be: no current)".into(),
        Err(e) => o.note = format!("diagnosis failed: {}", first_line(&e.to_string())),
    }
    o
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").chars().take(160).collect()
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Right,
    FalsePositive,
    Ambiguous,
    Missed,
}

/// The verdict and, for the table, a note.
fn judge(c: &Class, o: &Outcomes) -> (Verdict, String) {
    let p = red();
    let truth = &c.effects;
    let extra_fp = o.named.iter().any(|f| !truth.iter().any(|t| same_effect_kind(f, t)));
    let mut note = String::new();
    for f in &o.named {
        let _ = write!(note, "named {}; ", label(f));
    }
    if let Some((b, alt, t)) = &o.ambiguous {
        if alt.is_empty() {
            let _ = write!(note, "best supported, not named: {}; ", label(b));
        } else {
            let _ = write!(
                note,
                "ambiguous: best {} ~ {} (paired t {}); ",
                label(b),
                alt.join(", "),
                t.iter().map(|x| format!("{x:.1}")).collect::<Vec<_>>().join(", ")
            );
        }
    }
    if !o.note.is_empty() {
        let _ = write!(note, "{}; ", o.note);
    }
    if extra_fp {
        return (Verdict::FalsePositive, note);
    }
    let within = |t: &Effect, f: &Effect| {
        let (tv, fv, size) = (effect_values(t), effect_values(f), effect_sizes(t, &p));
        tv.iter()
            .zip(&fv)
            .zip(&size)
            .all(|((a, b), s)| (a - b).abs() <= TOLERANCE * s.max(1e-12))
    };
    let all_named = truth
        .iter()
        .all(|t| o.named.iter().any(|f| same_effect_kind(f, t) && within(t, f)));
    if all_named && o.named.len() == truth.len() && o.note.is_empty() {
        return (Verdict::Right, note);
    }
    let in_ambiguity = o.named.is_empty()
        && !truth.is_empty()
        && o.ambiguous.as_ref().is_some_and(|(b, alt, _)| {
            truth
                .iter()
                .all(|t| same_effect_kind(b, t) || alt.iter().any(|a| *a == spacearm::diagnose::term_name(t)))
        });
    if in_ambiguity {
        return (Verdict::Ambiguous, note);
    }
    if note.is_empty() {
        note = "nothing named".into();
    }
    (Verdict::Missed, note)
}

fn label(e: &Effect) -> String {
    let v = effect_values(e);
    format!(
        "{} = {}",
        spacearm::diagnose::term_name(e),
        v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ")
    )
}

fn only() -> Option<String> {
    std::env::var("SPOT_MATRIX_ONLY").ok()
}

/// Run the classes on both seed sets; the table and (right, false
/// positives, folders) per set.
fn run_matrix(
    classes: &[Class],
    sets: [&[u64]; 2],
    runs: usize,
    duration: f64,
) -> (String, [(usize, usize, usize); 2]) {
    let only = only();
    let kept: Vec<&Class> = classes
        .iter()
        .filter(|c| only.as_ref().is_none_or(|o| c.name.contains(o.as_str())))
        .collect();
    let jobs: Vec<(usize, usize, u64)> = kept
        .iter()
        .enumerate()
        .flat_map(|(ci, _)| {
            sets[0]
                .iter()
                .map(move |&s| (ci, 0usize, s))
                .chain(sets[1].iter().map(move |&s| (ci, 1usize, s)))
        })
        .collect();
    let t0 = std::time::Instant::now();
    let results: Vec<(Verdict, String, Outcomes)> = jobs
        .par_iter()
        .map(|&(ci, _, seed)| {
            let o = run_folder(kept[ci], seed, runs, duration);
            let (v, n) = judge(kept[ci], &o);
            (v, n, o)
        })
        .collect();
    let elapsed = t0.elapsed().as_secs_f64();
    let mut t = String::new();
    let mut totals = [(0, 0, 0); 2];
    let mut ambiguous = [0; 2];
    for (set, set_name) in [(0usize, "TUNING"), (1, "UNTOUCHED")] {
        let seeds = sets[set];
        let _ = writeln!(
            t,
            "\n**{set_name} seeds {seeds:?}**\n\n| class | folders | right | false positives | honest ambiguity | missed | audit ratio (nominal) | thrust ratio | thrust model | what the tools said |\n|---|---:|---:|---:|---:|---:|---:|---:|---|---|"
        );
        for (ci, c) in kept.iter().enumerate() {
            let idx: Vec<usize> = (0..jobs.len())
                .filter(|&i| jobs[i].0 == ci && jobs[i].1 == set)
                .collect();
            let count = |v: Verdict| idx.iter().filter(|&&i| results[i].0 == v).count();
            let audit: Vec<String> = idx
                .iter()
                .filter_map(|&i| results[i].2.audit.map(|(r, s)| format!("{r:.3} ± {s:.3}")))
                .collect();
            let thrust: Vec<String> = idx
                .iter()
                .filter_map(|&i| results[i].2.thrust.map(|(r, s)| format!("{r:.3} ± {s:.3}")))
                .collect();
            let models: Vec<String> = idx.iter().map(|&i| results[i].2.model.replace('|', "/")).collect();
            let notes: Vec<String> = idx
                .iter()
                .map(|&i| results[i].1.trim_end_matches("; ").to_string())
                .collect();
            let (r, fp) = (count(Verdict::Right), count(Verdict::FalsePositive));
            totals[set].0 += r;
            totals[set].1 += fp;
            totals[set].2 += idx.len();
            ambiguous[set] += count(Verdict::Ambiguous);
            let _ = writeln!(
                t,
                "| {} | {} | {r} | {fp} | {} | {} | {} | {} | {} | {} |",
                c.name,
                idx.len(),
                count(Verdict::Ambiguous),
                count(Verdict::Missed),
                if audit.is_empty() {
                    "—".into()
                } else {
                    audit.join("; ")
                },
                if thrust.is_empty() {
                    "—".into()
                } else {
                    thrust.join("; ")
                },
                models.join(" / "),
                notes.join(" / ").replace('|', "/")
            );
        }
        let (r, fp, n) = totals[set];
        let a = ambiguous[set];
        let _ = writeln!(
            t,
            "\n{set_name}: {r} of {n} folders right, {fp} with a false positive, {a} honestly ambiguous, {} missed.",
            n - r - fp - a
        );
    }
    let _ = writeln!(
        t,
        "\n{runs} runs of {duration} s per folder; {} folders in {elapsed:.0} s on this machine.",
        jobs.len()
    );
    println!("{t}");
    (t, totals)
}

/// A few folders with the rest of the suite: the matrix runs end to end.
#[test]
fn spot_matrix_smoke() {
    let keep = ["clean", "thrust_scale 0.8", "inertia_error[0] +10 %"];
    let cs: Vec<Class> = classes().into_iter().filter(|c| keep.contains(&c.name)).collect();
    assert_eq!(cs.len(), keep.len());
    let (t, totals) = run_matrix(&cs, [&TUNING[..1], &UNTOUCHED[..1]], 3, 50.0);
    assert!(t.contains("| clean |") && t.contains("UNTOUCHED"), "{t}");
    let folders = totals[0].2 + totals[1].2;
    assert!(only().is_some() || folders == 2 * keep.len());
    // Today's thrust check gets a scale of 0.8 back (analyze: 0.797 on
    // 6 runs; the matrix reads it as naming thrust_scale).
    assert!(
        t.contains("thrust_scale = 0.7") || t.contains("thrust_scale = 0.8"),
        "{t}"
    );
}

/// The whole matrix (`scripts/spot-matrix.sh`).
#[test]
#[ignore]
fn spot_matrix() {
    let cs = classes();
    assert!((TUNING.len() + UNTOUCHED.len()) * cs.len() >= 40, "at least 40 folders");
    let (t, _) = run_matrix(&cs, [&TUNING, &UNTOUCHED], RUNS, DURATION);
    let out = std::env::var("SPOT_MATRIX_OUT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| repo("target/spot-matrix.md"));
    spacearm::io::atomic_write(&out, t.as_bytes()).expect("write the table");
}
