//! The thrust model (issue 18) on SPOT simulations whose truth is known:
//! each thruster effect and the table's slope named within 15 %, nothing
//! named on clean runs. Kept small: four runs of 90 s (75 s controlled).

use crate::support;

use spacearm::effects::Effect;
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::sim::spot::scenario::{SpotForms, SpotScenario};
use spacearm::sim::spot::writer::Layout;
use spacearm::sim::spot::{self, SpotConfig};
use spacearm::thrusters::fit::{Form, ThrustFit};
use support::repo;

/// Simulate `runs` SPOT logs with `effects`, write them as the lab does and
/// read them back as `diagnose` does; the thrust model of the folder.
fn fit(effects: Vec<Effect>, seed: u64, runs: usize) -> ThrustFit {
    let tmp = tempfile::tempdir().unwrap();
    let out = simulated(tmp.path(), effects, seed, runs);
    let f = spacearm::diagnose::read_folder(&out, &Default::default(), &repo("params/spot/red.toml"), false).unwrap();
    spacearm::thrusters::fit::diagnose(&f.runs, &f.params).expect("the runs command a wrench")
}

/// Simulate `runs` SPOT logs with `effects` and write them as the lab does
/// into `dir`/f.
fn simulated(dir: &std::path::Path, effects: Vec<Effect>, seed: u64, runs: usize) -> std::path::PathBuf {
    let params = Params::load(&repo("params/spot/red.toml")).unwrap();
    let base = SpotScenario::load(&repo("params/spot/scenario.toml")).unwrap();
    let forms = SpotForms::parse(&["duration=90".to_string()]).unwrap();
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
    let sims = spot::simulate(&cfg, runs).unwrap();
    let out = dir.join("f");
    spot::write_folder(
        &out,
        &cfg,
        &sims,
        &repo("params/spot/red.toml"),
        &repo("params/spot/scenario.toml"),
        &repo("params/columns/spot-red.toml"),
    )
    .unwrap();
    out
}

fn show(f: &ThrustFit) -> String {
    format!(
        "{}\n{}\ncandidates {:?}",
        f.findings.join("\n"),
        serde_json::to_string(&f.effects).unwrap(),
        f.candidates
            .iter()
            .map(|c| (c.form, c.m, c.held_out_sse))
            .collect::<Vec<_>>()
    )
}

/// Clean runs: nothing named, every scale within 5 % of 1.
#[test]
fn clean_runs_name_no_thrust_effect() {
    let f = fit(vec![], 3, 4);
    assert_eq!(f.status, "fitted", "{}", show(&f));
    assert!(f.effects.is_empty(), "{}", show(&f));
    assert!(f.warnings.is_empty(), "{:?}", f.warnings);
    // Newton's law on average: the fitted model's acceleration is the
    // observed one (the delivered figure's slopes), and both figures draw.
    let s = spacearm::thrusters::fit::figures::delivered_slopes(&f);
    assert!(s.iter().all(|ax| (ax[1] - 1.0).abs() < 0.1), "{s:?}");
    assert_eq!(f.figures, ["thrust_delivered", "table_slope_map"]);
    let tmp = tempfile::tempdir().unwrap();
    for n in spacearm::plot::thrust_fit::fit_figures(&f) {
        let files = spacearm::plot::render(
            &n.figure,
            tmp.path(),
            &[spacearm::plot::Format::Png, spacearm::plot::Format::Svg],
        )
        .unwrap();
        assert_eq!(files.len(), 2);
        assert!(files.iter().all(|p| std::fs::metadata(p).unwrap().len() > 1000));
    }
}

/// A column map that names the wrench fields wrongly is told, not read as
/// a ratio: the same simulated folder read through a copy of the map with
/// the force fields 2 and 3 exchanged, and through one with both force
/// signs flipped, warns naming the map's wrench entries and names no effect.
#[test]
fn a_wrong_wrench_map_is_warned_about() {
    let tmp = tempfile::tempdir().unwrap();
    let out = simulated(tmp.path(), vec![], 5, 3);
    let text = std::fs::read_to_string(repo("params/columns/spot-red.toml")).unwrap();
    let (fx, fy) = (
        "index = 2\nquantity = \"base_force_x\"",
        "index = 3\nquantity = \"base_force_y\"",
    );
    assert!(text.contains(fx) && text.contains(fy));
    let swapped = text
        .replace(fx, "index = 3\nquantity = \"base_force_x\"")
        .replace(fy, "index = 2\nquantity = \"base_force_y\"");
    let flipped = text
        .replace(fx, &format!("{fx}\nsign = -1"))
        .replace(fy, &format!("{fy}\nsign = -1"));
    for (name, map, what) in [("swapped", swapped, "swapped"), ("flipped", flipped, "negative")] {
        let path = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&path, map).unwrap();
        let over = spacearm::recording::ExperimentOverrides {
            columns: Some(path.clone()),
            ..Default::default()
        };
        let f = spacearm::diagnose::read_folder(&out, &over, &repo("params/spot/red.toml"), false).unwrap();
        let t = spacearm::thrusters::fit::diagnose(&f.runs, &f.params).expect("the runs command a wrench");
        assert!(
            t.warnings
                .iter()
                .any(|w| w.contains(what) && w.contains("base_force_x")),
            "{name}: {:?}\n{}",
            t.warnings,
            show(&t)
        );
        assert!(t.effects.is_empty(), "{name}: {}", show(&t));
        assert!(t.findings[0].starts_with("Thrusters: warning:"), "{name}: {}", show(&t));
        // The command line says it on stderr (the library only returns it).
        if name == "flipped" {
            let o = assert_cmd::Command::cargo_bin("spacearm")
                .unwrap()
                .args(["diagnose", "--quiet", "--no-figures", "--params"])
                .arg(repo("params/spot/red.toml"))
                .arg("--columns")
                .arg(&path)
                .arg("--out")
                .arg(tmp.path().join("report"))
                .arg(&out)
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "{err}");
            assert!(
                err.lines()
                    .any(|l| l.starts_with("warning: ") && l.contains("thrusters: ") && l.contains(what)),
                "{err}"
            );
        }
    }
}

/// Newton's law for the system CM with the thrusters along link 0's x at
/// 0.8 of their force: named as such (an axis or its thrusters), within 15 %.
#[test]
fn an_axis_scale_is_found() {
    let f = fit(
        vec![Effect::ThrustAxisScale {
            axis: spacearm::effects::ThrustAxis::X,
            k: 0.8,
        }],
        3,
        4,
    );
    let ks: Vec<f64> = f
        .effects
        .iter()
        .filter_map(|e| match *e {
            Effect::ThrustAxisScale {
                axis: spacearm::effects::ThrustAxis::X,
                k,
            } => Some(k),
            Effect::ThrusterScale { thruster, k } if [1, 2, 5, 6].contains(&thruster) => Some(k),
            Effect::ThrustScale { .. } => Some(f64::NAN),
            _ => None,
        })
        .collect();
    assert!(
        !ks.is_empty() && ks.iter().all(|k| (k - 0.8).abs() < 0.12),
        "{}",
        show(&f)
    );
    assert!(f.form != Form::Scale, "{}", show(&f));
}

/// A table slope g = g₀ + G r: its constant part at the runs' mean
/// position named within 15 %.
#[test]
fn a_table_slope_is_found() {
    let g = [0.002, -0.0015, 0.001, 0.0, 0.0, -0.0008];
    let f = fit(
        vec![Effect::TableSlope {
            gx: g[0],
            gy: g[1],
            gxx: g[2],
            gxy: g[3],
            gyx: g[4],
            gyy: g[5],
        }],
        3,
        4,
    );
    let d = &f.days[0];
    let r = d.reference;
    let want = [g[0] + g[2] * r[0] + g[3] * r[1], g[1] + g[4] * r[0] + g[5] * r[1]];
    for (got, want) in d.at_reference.iter().zip(want) {
        assert!((got - want).abs() < 0.15 * want.abs(), "{}", show(&f));
    }
    assert!(f.effects.iter().any(|e| e.id() == "table_slope"), "{}", show(&f));
}

/// One thruster (3, pushing +y) at 0.7: the per-thruster form is chosen
/// and thruster 3 named within 15 %.
#[test]
fn one_weak_thruster_is_found() {
    let f = fit(vec![Effect::ThrusterScale { thruster: 3, k: 0.7 }], 3, 4);
    let k3: Vec<f64> = f
        .effects
        .iter()
        .filter_map(|e| match *e {
            Effect::ThrusterScale { thruster: 3, k } => Some(k),
            _ => None,
        })
        .collect();
    assert!(k3.len() == 1 && (k3[0] - 0.7).abs() < 0.105, "{}", show(&f));
    assert!(
        f.effects
            .iter()
            .all(|e| matches!(e, Effect::ThrusterScale { thruster: 3, .. })),
        "{}",
        show(&f)
    );
}

/// A shared air supply (m = 0.15 beyond two valves): named within 15 %, or
/// not named with the truth within 3σ of the estimate (four 75 s runs may
/// not resolve it at 5σ), and never a false thruster scale beyond 15 %.
#[test]
fn a_valve_decay_is_found_or_honestly_unresolved() {
    let f = fit(vec![Effect::ThrustValveDecay { m: 0.15, n0: 2.0 }], 3, 4);
    let named = f.effects.iter().find_map(|e| match *e {
        Effect::ThrustValveDecay { m, .. } => Some(m),
        _ => None,
    });
    match named {
        Some(m) => assert!((m - 0.15).abs() < 0.0225, "{}", show(&f)),
        None => assert!((f.m - 0.15).abs() < 3.0 * f.m_sigma, "{}", show(&f)),
    }
    assert!(
        f.effects.iter().all(
            |e| !matches!(e, Effect::ThrusterScale { k, .. } | Effect::ThrustScale { k } if (k - 1.0).abs() > 0.15)
        ),
        "{}",
        show(&f)
    );
}

/// Euler's equation about the system CM, dL/dt = the thrusters' torque:
/// the base's rotation under the delivered torque measures its inertia,
/// but only as well as the delay of the pose behind the command is known
/// (the lab's attitude loop is damped, its torque about −kd ω, so a delay δ
/// reads as an inertia kd δ more). Clean runs read the vehicle file's
/// 0.2022 within 2σ of the honest σ, a base 11 % heavier (0.2244) reads
/// its truth within 2σ, and the same runs read the heavier base heavier by
/// its 0.022 within 0.015 (the delay's error is common to both).
#[test]
fn the_attitude_under_the_torque_measures_the_base_inertia() {
    let clean = fit(vec![], 3, 4);
    let a = clean.base_inertia().expect("a usable measurement");
    assert!((a.0 - 0.20215).abs() < 2.0 * a.1, "{a:?} {:?}", clean.attitude);
    let heavy = fit(
        vec![Effect::InertiaError {
            link: 0,
            inertia: 0.2244,
        }],
        3,
        4,
    );
    let b = heavy.base_inertia().expect("a usable measurement");
    assert!((b.0 - 0.2244).abs() < 2.0 * b.1, "{b:?} {:?}", heavy.attitude);
    assert!(((b.0 - a.0) - 0.0222).abs() < 0.015, "{a:?} {b:?}");
}
