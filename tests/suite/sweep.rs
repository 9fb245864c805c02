//! Parameter sweeps (issue 7): the prepared analysis against the chapter-4
//! analysis, a grid that finds a known true parameter, errors that name the
//! variants file, the variant and the key, thread-count independence, the
//! thesis's variants on the bundled data, reuse of unchanged models, and the
//! command end to end.

use crate::support;

use assert_cmd::Command;
use spacearm::analysis::prepared::PreparedRun;
use spacearm::analysis::{AnalysisOptions, analyze_run, run_model};
use spacearm::effects::Effect;
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::recording::{ExperimentOverrides, list_runs, read_run, resolve};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, output::write_folder, simulate};
use spacearm::sweep::data::{SweepData, load};
use spacearm::sweep::score::{self, Scores};
use spacearm::sweep::variants::{VariantSet, VariantsFile};
use spacearm::sweep::{self as sw, SweepOptions, SweepResults};
use std::path::{Path, PathBuf};
use support::repo;

struct Swept {
    set: VariantSet,
    data: SweepData,
    res: SweepResults,
    scores: Scores,
}

fn overrides_abv() -> ExperimentOverrides {
    ExperimentOverrides {
        params: Some(repo("params/abv.toml")),
        ..Default::default()
    }
}

fn sweep_with(
    dirs: &[PathBuf],
    ov: &ExperimentOverrides,
    variants: &str,
    vpath: &Path,
    accel: bool,
    position: bool,
) -> Result<Swept, String> {
    let mut data = load(
        dirs,
        ov,
        &repo("params/abv.toml"),
        &AnalysisOptions::default(),
        true,
        &|| {},
    )
    .map_err(|e| format!("{e:#}"))?;
    let file = VariantsFile::parse(variants, vpath).map_err(|e| e.to_string())?;
    let set = file
        .expand(&data.params[0].table, &data.params[0].path)
        .map_err(|e| e.to_string())?;
    let params = sw::validate(&set, &data, &|| {}).map_err(|e| e.to_string())?;
    let opts = SweepOptions {
        accel,
        position,
        ..Default::default()
    };
    if position {
        let f = data.prepare_position(opts.torque, &opts.integrate, &|| {});
        assert!(f.is_empty(), "{f:?}");
    }
    let res = sw::run(&set, &params, &data, &opts, &|| {});
    let scores = score::score(&set, &data, &res);
    Ok(Swept { set, data, res, scores })
}

/// The prepared analysis (parameter-independent part once, the model per
/// variant) gives exactly the chapter-4 analysis's channels and statistics
/// on every bundled experiment, with the default and the thesis's options.
#[test]
fn prepared_run_reproduces_the_analysis() {
    for exp in ["1dof", "2dof", "thruster"] {
        let dir = repo(&format!("data/{exp}"));
        let e = resolve(&dir, &ExperimentOverrides::default(), &repo("params/abv.toml")).unwrap();
        let params = Params::load(&e.params_path).unwrap();
        for p in list_runs(&dir).unwrap().iter().take(3) {
            let rec = read_run(p, &e.columns).unwrap();
            let (model, locks) = run_model(&params, &e, &rec).unwrap();
            for opt in [AnalysisOptions::default(), AnalysisOptions::thesis(5)] {
                let a = analyze_run(&model, &locks, &e.thrusters, &rec, &opt).unwrap();
                let pr = PreparedRun::new(&model, &locks, &e.thrusters, &rec, &opt).unwrap();
                let ch = pr.channels(&model).unwrap();
                assert_eq!(ch.len(), a.channels.len());
                let mut s = Default::default();
                let fits = pr.fits(&model, &mut s).unwrap();
                for (k, (x, y)) in ch.iter().zip(&a.channels).enumerate() {
                    assert_eq!(x.id, y.id);
                    let same = |u: &[f64], v: &[f64]| u.iter().zip(v).all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(
                        same(&x.observed, &y.observed),
                        "{exp} {} {} observed",
                        p.display(),
                        x.id
                    );
                    assert!(
                        same(&x.calculated, &y.calculated),
                        "{exp} {} {} calculated",
                        p.display(),
                        x.id
                    );
                    let st = spacearm::analysis::stats::channel_stats(&a.name, &a.t, y);
                    assert_eq!(fits[k].samples, st.samples);
                    assert_eq!(fits[k].rms_difference.to_bits(), st.rms_difference.to_bits());
                    assert!(fits[k].correlation.to_bits() == st.correlation.to_bits());
                    assert!(fits[k].slope.to_bits() == st.slope.to_bits());
                }
            }
        }
    }
}

/// Data simulated with a base inertia 20 % above the nominal (0.301 against
/// 0.251 kg m²), sensors noisy: a grid sweep over link[0].inertia puts the
/// optimum within 3 % of the truth at the acceleration level. The position
/// level (PD law fitted under the nominal, held fixed) is reported.
#[test]
fn grid_finds_a_known_base_inertia() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("inertia");
    let cfg = SimConfig {
        spread: vec![],
        experiment: "2dof".into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: vec![Effect::InertiaError {
            link: 0,
            inertia: 0.301,
        }],
        extras: Vec::new(),
        seed: 41,
        noise_free: false,
        tol: Tolerances::default(),
    };
    let runs = simulate(&cfg, 6).unwrap();
    write_folder(
        &dir,
        &cfg,
        &runs,
        &repo("params/abv.toml"),
        &repo("params/scenario.toml"),
    )
    .unwrap();
    let text = r#"
[[grid]]
name = "base inertia"
param = "link[0].inertia"
values = { from = 0.20, to = 0.40, steps = 21 }
"#;
    let s = sweep_with(&[dir], &overrides_abv(), text, Path::new("grid.toml"), true, true).unwrap();
    let grids = score::grids(&s.set, &s.scores);
    let opt = grids[0].optimum.as_ref().unwrap();
    let x = opt.at[0];
    eprintln!(
        "grid optimum (both levels): {x:.4} (truth 0.301), score {:.3}",
        opt.score
    );
    for c in &grids[0].channels {
        if let Some(o) = &c.optimum {
            eprintln!(
                "  {} {}: optimum {:.4} (edge: {})",
                c.level, c.channel, o.at[0], o.at_edge
            );
        }
    }
    // The acceleration level alone.
    let a = sweep_with(
        &[tmp.path().join("inertia")],
        &overrides_abv(),
        text,
        Path::new("grid.toml"),
        true,
        false,
    )
    .unwrap();
    let ga = score::grids(&a.set, &a.scores);
    let oa = ga[0].optimum.as_ref().unwrap();
    eprintln!("grid optimum (acceleration level): {:.4}", oa.at[0]);
    assert!(oa.interpolated && !oa.at_edge, "{oa:?}");
    assert!(
        (oa.at[0] / 0.301 - 1.0).abs() < 0.03,
        "acceleration-level optimum {:.4}",
        oa.at[0]
    );
    assert!((x / 0.301 - 1.0).abs() < 0.03, "combined optimum {x:.4}");
    // The nominal (0.251) is clearly worse than the optimum.
    assert!(oa.score < 0.95, "{oa:?}");
}

fn bad(variants: &str) -> String {
    let dirs = [repo("data/2dof")];
    match sweep_with(
        &dirs,
        &ExperimentOverrides::default(),
        variants,
        Path::new("my-variants.toml"),
        true,
        false,
    ) {
        Ok(_) => panic!("accepted:\n{variants}"),
        Err(e) => e,
    }
}

/// Overrides are validated as parameter files are, and the error names the
/// variants file, the variant and the key.
#[test]
fn bad_overrides_name_file_variant_and_key() {
    let e = bad("[[variant]]\nname = \"typo\"\nset = { \"link[0].masss\" = 14.0 }\n");
    assert!(
        e.contains("my-variants.toml") && e.contains("variant \"typo\"") && e.contains("link[0].masss"),
        "{e}"
    );
    let e = bad("[[variant]]\nname = \"wrong type\"\nset = { \"link[1].mass\" = \"heavy\" }\n");
    assert!(
        e.contains("my-variants.toml")
            && e.contains("variant \"wrong type\"")
            && e.contains("link[1].mass")
            && e.contains("type mismatch"),
        "{e}"
    );
    let e = bad("[[variant]]\nname = \"negative\"\nset = { \"link[2].mass\" = -1.0 }\n");
    assert!(
        e.contains("my-variants.toml")
            && e.contains("variant \"negative\"")
            && e.contains("link[2].mass")
            && e.contains("positive")
            && e.contains("abv.toml"),
        "{e}"
    );
    let e = bad("[[variant]]\nname = \"short\"\nset = { \"imu.at\" = [0.1] }\n");
    assert!(e.contains("variant \"short\"") && e.contains("imu.at"), "{e}");
    let e = bad("[[variant]]\nname = \"index\"\nset = { \"link[5].mass\" = 1.0 }\n");
    assert!(e.contains("variant \"index\"") && e.contains("out of range"), "{e}");
    // Grid and Monte Carlo entries.
    let e = bad("[[grid]]\nname = \"g\"\nparam = \"link[0].inertial\"\nvalues = [0.2, 0.3]\n");
    assert!(
        e.contains("my-variants.toml") && e.contains("grid \"g\"") && e.contains("link[0].inertial"),
        "{e}"
    );
    let e = bad("[[grid]]\nname = \"g\"\nparam = \"link[0].inertia\"\nvalues = [0.2, -0.3]\n");
    assert!(
        e.contains("grid \"g\"") && e.contains("link[0].inertia") && e.contains("positive"),
        "{e}"
    );
    let e = bad(
        "[monte_carlo]\nseed = 1\ndraws = 50\n[[monte_carlo.param]]\nkey = \"link[0].inertia\"\ndist = \"normal\"\nsd = 1.0\n",
    );
    assert!(e.contains("monte_carlo draw") && e.contains("link[0].inertia"), "{e}");
    let e = bad(
        "[monte_carlo]\nseed = 1\ndraws = 5\n[[monte_carlo.param]]\nkey = \"link[0].inertia\"\ndist = \"uniform\"\n",
    );
    assert!(e.contains("monte_carlo.param[0]") && e.contains("lo"), "{e}");
    let e = bad("[[variant]]\nname = \"a\"\nsett = {}\n");
    assert!(e.contains("my-variants.toml") && e.contains("sett"), "{e}");
    let e = bad("[[variant]]\nname = \"a\"\nset = { \"link[0].mass\" = 14.0 }\n[[variant]]\nname = \"a\"\n");
    assert!(e.contains("unique"), "{e}");
}

const MIXED: &str = r#"
[[variant]]
name = "heavier base"
set = { "link[0].mass" = 14.8 }
[[variant]]
name = "brace"
set = { "brace[0].mass" = 0.9 }
[[grid]]
name = "inertia"
param = "link[0].inertia"
values = [0.22, 0.25, 0.28]
[monte_carlo]
seed = 7
draws = 24
[[monte_carlo.param]]
key = "link[1].inertia"
dist = "relative_normal"
sd = 0.1
[[monte_carlo.param]]
key = "link[0].cm[0]"
dist = "uniform"
lo = 0.015
hi = 0.03
"#;

/// The same sweep on 1 and on 2 threads gives bit-identical results: a
/// mixed sweep (named, grid, Monte Carlo; parallel across variants), and the
/// thesis's 9 variants, whose runs are evaluated one after another on one
/// thread but in parallel on two (fewer than 8 variants per thread).
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let thesis = std::fs::read_to_string(repo("params/variants-thesis.toml")).unwrap();
    let run = |threads: usize, text: &str| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let s = sweep_with(
                &[repo("data/1dof"), repo("data/2dof")],
                &ExperimentOverrides::default(),
                text,
                Path::new("mixed.toml"),
                true,
                true,
            )
            .unwrap();
            let summary = spacearm::sweep::output::summarize(&s.set, &s.data, &s.res, &s.scores);
            (
                format!("{:?}", s.res.variants),
                format!("{:?}", s.scores),
                serde_json::to_string(&summary).unwrap(),
            )
        })
    };
    for text in [MIXED, thesis.as_str()] {
        let one = run(1, text);
        let two = run(2, text);
        assert!(one.0 == two.0, "raw results differ");
        assert!(one.1 == two.1, "scores differ");
        assert!(one.2 == two.2, "summaries differ");
    }
}

/// The thesis's variants on data/2dof: the nominal scores 1, the summary
/// names the supported variant, variants that leave the model unchanged
/// reuse the nominal's results without evaluating anything, and the brace
/// (absent from the 2-DOF model) changes nothing there but does on 1-DOF runs.
#[test]
fn thesis_variants_on_the_bundled_data() {
    let text = std::fs::read_to_string(repo("params/variants-thesis.toml")).unwrap();
    let s = sweep_with(
        &[repo("data/2dof")],
        &ExperimentOverrides::default(),
        &text,
        &repo("params/variants-thesis.toml"),
        true,
        true,
    )
    .unwrap();
    assert_eq!(s.set.variants.len(), 9);
    assert_eq!(s.set.variants[0].name, "nominal (conventions.md)");
    assert_eq!(s.scores.variants[0].score, 1.0);
    let by_name = |n: &str| s.set.variants.iter().position(|v| v.name == n).unwrap();
    for n in ["DH offsets (table 2.1)", "brace heavier (1.0 kg)"] {
        let i = by_name(n);
        assert!(s.scores.variants[i].same_as_nominal, "{n}");
        assert_eq!((s.res.variants[i].evaluated, s.res.variants[i].reused), (0, 10), "{n}");
        assert_eq!(s.scores.variants[i].score, 1.0, "{n}");
    }
    // Every other variant changes the model and is evaluated on every run.
    let i = by_name("table 3.3 masses");
    assert_eq!((s.res.variants[i].evaluated, s.res.variants[i].reused), (10, 0));
    let summary = spacearm::sweep::output::summarize(&s.set, &s.data, &s.res, &s.scores);
    let v = &summary.verdict[0];
    assert!(v.contains("the recordings support"), "{v}");
    let winner = s.scores.ranking[0];
    assert!(v.contains(&s.set.variants[winner].name), "{v}");
    assert!(summary.named.len() == 9 && summary.named[0].rank == 1);
    let md = spacearm::sweep::output::markdown(&summary);
    assert!(md.contains("## Verdict") && md.contains("table 3.3 masses"), "{md}");
    // On the 1-DOF runs the brace is part of the model: it is evaluated.
    let s1 = sweep_with(
        &[repo("data/1dof")],
        &ExperimentOverrides::default(),
        "[[variant]]\nname = \"brace\"\nset = { \"brace[0].mass\" = 1.0 }\n",
        Path::new("b.toml"),
        true,
        false,
    )
    .unwrap();
    assert_eq!((s1.res.variants[1].evaluated, s1.res.variants[1].reused), (10, 0));
    assert!(s1.scores.variants[1].score != 1.0);
}

fn spacearm() -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(repo("."));
    c
}

fn valid_png(p: &Path) -> bool {
    let b = std::fs::read(p).unwrap();
    b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n") && b.ends_with(&[0xAE, 0x42, 0x60, 0x82])
}

fn valid_svg(p: &Path) -> bool {
    let s = std::fs::read_to_string(p).unwrap();
    s.contains("<svg") && s.trim_end().ends_with("</svg>")
}

/// `spacearm sweep` end to end: outputs, valid figures, the verdict on
/// stdout, `--help` with examples, and a bad variants file refused with a
/// message naming the file, the variant and the key.
#[test]
fn cli_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let vfile = tmp.path().join("v.toml");
    std::fs::write(&vfile, MIXED).unwrap();
    let out = tmp.path().join("sweep");
    let a = spacearm()
        .args(["sweep", "data/2dof", "--threads", "2", "--variants"])
        .arg(&vfile)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("30 variants × 10 runs"), "{stdout}");
    assert!(
        stdout.contains("Grid \u{201c}inertia\u{201d}") && stdout.contains("Monte Carlo"),
        "{stdout}"
    );
    for f in [
        "results.csv",
        "variants.csv",
        "summary.md",
        "summary.html",
        "summary.json",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    for stem in ["grid-1-inertia", "tornado", "best-vs-nominal"] {
        assert!(valid_png(&out.join(format!("{stem}.png"))), "{stem}.png");
        assert!(valid_svg(&out.join(format!("{stem}.svg"))), "{stem}.svg");
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    // 30 variants × 10 runs × (5 acceleration + 5 position channels) + header.
    assert_eq!(csv.lines().count(), 1 + 30 * 10 * 10);
    assert!(csv.starts_with("variant_index,variant,run,level,channel,"));
    let html = std::fs::read_to_string(out.join("summary.html")).unwrap();
    assert!(html.contains("tornado.png") && html.contains("Verdict"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["n_variants"], 30);

    let help = spacearm().args(["sweep", "--help"]).assert().success();
    let h = String::from_utf8(help.get_output().stdout.clone()).unwrap();
    assert!(
        h.contains("Examples:") && h.contains("--variants") && h.contains("--level"),
        "{h}"
    );

    let badf = tmp.path().join("bad.toml");
    std::fs::write(
        &badf,
        "[[variant]]\nname = \"oops\"\nset = { \"joint[1].torque_constnt\" = 6.5 }\n",
    )
    .unwrap();
    let e = spacearm()
        .args(["sweep", "data/2dof", "--quiet", "--variants"])
        .arg(&badf)
        .arg("--out")
        .arg(tmp.path().join("bad-out"))
        .assert()
        .failure();
    let stderr = String::from_utf8(e.get_output().stderr.clone()).unwrap();
    assert!(
        stderr.contains("bad.toml")
            && stderr.contains("variant \"oops\"")
            && stderr.contains("joint[1].torque_constnt"),
        "{stderr}"
    );
    assert!(!tmp.path().join("bad-out").exists());
}

/// Forty Monte Carlo draws over masses, inertias, the base CM, a torque
/// constant and the brace, with a named variant and a grid: every part of
/// the model the acceleration level reads but the joint zeros (which
/// params/abv.toml does not set; tests/suite/model_batch.rs checks them).
const EVERY_PART: &str = r#"
[[variant]]
name = "heavier base"
set = { "link[0].mass" = 14.8 }
[[grid]]
name = "inertia"
param = "link[0].inertia"
values = [0.22, 0.28]
[monte_carlo]
seed = 23
draws = 40
[[monte_carlo.param]]
key = "link[1].mass"
dist = "relative_normal"
sd = 0.05
[[monte_carlo.param]]
key = "link[2].inertia"
dist = "relative_normal"
sd = 0.1
[[monte_carlo.param]]
key = "link[0].cm[1]"
dist = "normal"
sd = 0.01
[[monte_carlo.param]]
key = "joint[1].torque_constant"
dist = "relative_normal"
sd = 0.05
[[monte_carlo.param]]
key = "brace[0].mass"
dist = "uniform"
lo = 0.3
hi = 0.8
"#;

/// The sweep through the batched model (issue 23) gives the scalar path's
/// results: on the 30 bundled runs (1 and 2 joints, thrusters), 44 variants
/// that change every part of the model, with the default and the thesis's
/// analysis options, every fit has the same sample count and its RMS,
/// correlation and slope, every score, run score and channel ratio agree to
/// 10⁻¹² relative, and the ranking is the same. The validated parameters are
/// those of `Params::from_table`.
#[test]
fn batched_sweep_matches_the_scalar_path() {
    let close = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    for opt in [AnalysisOptions::default(), AnalysisOptions::thesis(5)] {
        let dirs = [repo("data/1dof"), repo("data/2dof"), repo("data/thruster")];
        let data = load(
            &dirs,
            &ExperimentOverrides::default(),
            &repo("params/abv.toml"),
            &opt,
            true,
            &|| {},
        )
        .unwrap();
        let set = VariantsFile::parse(EVERY_PART, Path::new("every-part.toml"))
            .unwrap()
            .expand(&data.params[0].table, &data.params[0].path)
            .unwrap();
        assert_eq!(set.variants.len(), 44);
        let params = sw::validate(&set, &data, &|| {}).unwrap();
        // The validation's parameters are what Params::from_table gives.
        for v in &set.variants {
            let src = &data.params[0];
            let mut table = src.table.clone();
            for (key, value) in &v.overrides {
                spacearm::params::apply_override(&mut table, key, value.clone()).unwrap();
            }
            let slow = Params::from_table(table, &src.path).unwrap();
            let fast = params.params[v.index][0].as_ref().unwrap_or(&src.nominal);
            assert_eq!(fast, &slow, "{}", v.name);
        }
        let opts = SweepOptions {
            accel: true,
            position: false,
            ..Default::default()
        };
        let batch = sw::run_with(&set, &params, &data, &opts, sw::Engine::Batch, &|| {});
        let scalar = sw::run_with(&set, &params, &data, &opts, sw::Engine::Scalar, &|| {});
        let mut worst = 0.0f64;
        for (vb, vs) in batch.variants.iter().zip(&scalar.variants) {
            assert_eq!((vb.evaluated, vb.reused), (vs.evaluated, vs.reused));
            assert!(vb.failures.is_empty() && vs.failures.is_empty(), "{:?}", vb.failures);
            for (fb, fs) in vb.accel.iter().zip(&vs.accel) {
                assert_eq!(fb.samples, fs.samples);
                for (a, b) in [
                    (fb.rms_difference, fs.rms_difference),
                    (fb.correlation, fs.correlation),
                    (fb.slope, fs.slope),
                ] {
                    assert!(close(a, b), "{fb:?} against {fs:?}");
                    if a != b {
                        worst = worst.max((a - b).abs() / a.abs().max(b.abs()));
                    }
                }
            }
        }
        let (sb, ss) = (score::score(&set, &data, &batch), score::score(&set, &data, &scalar));
        for (a, b) in sb.variants.iter().zip(&ss.variants) {
            assert!(
                close(a.score, b.score) && close(a.accel, b.accel),
                "{a:?} against {b:?}"
            );
            let pairs = a
                .per_run
                .iter()
                .zip(&b.per_run)
                .chain(a.accel_channels.iter().zip(&b.accel_channels));
            for (x, y) in pairs.chain(a.correlation.iter().zip(&b.correlation)) {
                assert!(close(*x, *y), "variant {}: {x} against {y}", a.index);
            }
        }
        assert_eq!(sb.ranking, ss.ranking);
        println!(
            "{:?} filter stage: worst relative difference of a fit {worst:.1e}",
            opt.stage
        );
    }
}

/// `results.csv` is read back by a CSV reader as written: a run label
/// (from a folder named with a comma and quotes) and a variant name with a
/// comma, a quote and a line break each stay one field, every row has the
/// header's twelve fields, and the numbers are the results'.
#[test]
fn results_csv_quotes_labels_and_names() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("two, \"dof\"");
    std::fs::create_dir(&dir).unwrap();
    for f in ["experiment.toml", "run01.txt", "run02.txt"] {
        std::fs::copy(repo("data/2dof").join(f), dir.join(f)).unwrap();
    }
    let name = "heavier, \"by 1 kg\"\nbase";
    let variants = "[[variant]]\nname = \"heavier, \\\"by 1 kg\\\"\\nbase\"\nset = { \"link[0].mass\" = 14.8 }\n";
    let s = sweep_with(&[dir], &overrides_abv(), variants, Path::new("q.toml"), true, false).unwrap();
    assert_eq!(s.set.variants[1].name, name);
    let path = tmp.path().join("results.csv");
    spacearm::sweep::output::write_results_csv(&path, &s.set, &s.data, &s.res).unwrap();
    let mut reader = csv::Reader::from_path(&path).unwrap();
    let header = reader.headers().unwrap().clone();
    assert_eq!(
        header.iter().collect::<Vec<_>>(),
        spacearm::sweep::output::RESULTS_HEADER
    );
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    let per_variant = s.res.variants[0].accel.len();
    assert_eq!(rows.len(), 2 * per_variant);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 12, "row {i}: {row:?}");
        let v = i / per_variant;
        assert_eq!(&row[0], v.to_string());
        assert_eq!(&row[1], s.set.variants[v].name);
        assert!(row[2].starts_with("two, \"dof\"/run0"), "{:?}", &row[2]);
        let fit = &s.res.variants[v].accel[i % per_variant];
        assert_eq!(row[7].parse::<usize>().unwrap(), fit.samples);
        let rms: f64 = row[8].parse().unwrap();
        assert!(
            (rms - fit.rms_difference).abs() <= 1e-6 * fit.rms_difference.abs(),
            "{rms} {fit:?}"
        );
    }
}
