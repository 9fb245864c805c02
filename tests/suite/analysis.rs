//! The chapter-4 analysis: agreement on noise-free runs, agreement at the
//! noise level on the independent simulator's clean runs, a golden summary,
//! figures, and bad folders.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::analysis::folder::{FolderAnalysis, analyze_folder};
use spacearm::analysis::stats::ChannelStats;
use spacearm::analysis::{AnalysisOptions, output};
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::recording::{ExperimentKind, ExperimentOverrides};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, output::write_folder, simulate};
use std::path::Path;
use support::repo;

fn analyze(dir: &Path, kind: Option<ExperimentKind>, opt: &AnalysisOptions) -> FolderAnalysis {
    let ov = ExperimentOverrides {
        experiment: kind,
        params: Some(repo("params/abv.toml")),
        ..Default::default()
    };
    analyze_folder(dir, &ov, &repo("params/abv.toml"), opt, true, &|| {}).unwrap()
}

fn simulated(dir: &Path, experiment: &str, noise_free: bool, seed: u64, runs: usize) {
    let cfg = SimConfig {
        spread: vec![],
        experiment: experiment.into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: vec![],
        extras: Vec::new(),
        seed,
        noise_free,
        tol: Tolerances::default(),
    };
    let r = simulate(&cfg, runs).unwrap();
    write_folder(dir, &cfg, &r, &repo("params/abv.toml"), &repo("params/scenario.toml")).unwrap();
}

fn rows<'a>(fa: &'a FolderAnalysis, ch: &str) -> Vec<&'a ChannelStats> {
    fa.stats.iter().filter(|s| s.channel == ch).collect()
}

/// Noise-free runs with no effect: with exact differencing and the centred
/// filter on both sides, the angular accelerations agree to 1.5 % RMS and
/// the CM acceleration to 0.005 m/s². The tolerance is the five-point
/// stencil's truncation error where the drives switch in and out of
/// saturation (q⃛ jumps there); away from those instants the agreement is
/// at the integrator's tolerance. The thesis's method must not crash; it is
/// off by ~1 m/s² in the CM (no lever arm) and by tens of percent in q̈
/// (its causal filter lags the calculated curve).
#[test]
fn noise_free_runs_agree_and_thesis_mode_is_reported() {
    let tmp = tempfile::tempdir().unwrap();
    for (exp, kind) in [
        ("1dof", ExperimentKind::OneDof),
        ("2dof", ExperimentKind::TwoDof),
        ("thruster", ExperimentKind::Thruster),
    ] {
        let dir = tmp.path().join(exp);
        simulated(&dir, exp, true, 17, 3);
        let fa = analyze(&dir, Some(kind), &AnalysisOptions::default());
        for s in &fa.stats {
            if s.channel.starts_with("cm_") {
                assert!(
                    s.rms_difference < 0.005,
                    "{exp} {} {}: {:.5} m/s²",
                    s.run,
                    s.channel,
                    s.rms_difference
                );
            } else {
                assert!(
                    s.rms_difference < 0.015 * s.rms_observed,
                    "{exp} {} {}: {:.4} of {:.3}",
                    s.run,
                    s.channel,
                    s.rms_difference,
                    s.rms_observed
                );
            }
        }
        // The thesis's differencing (the stencil's mean step) alone, then the
        // whole thesis mode (also its causal filter and no lever arm): how far
        // each is off on the same noise-free runs (BENCHMARKS.md records it).
        let exact_q1 = worst(&fa, "q1_dd", true);
        let mean_step = AnalysisOptions {
            differencing: spacearm::signal::Differencing::Thesis,
            ..AnalysisOptions::default()
        };
        for (mode, opt) in [
            ("--differencing thesis", mean_step),
            ("--thesis", AnalysisOptions::thesis(5)),
        ] {
            let a = analyze(&dir, Some(kind), &opt);
            let (cm, q1) = (worst(&a, "cm_x", false), worst(&a, "q1_dd", true));
            eprintln!(
                "{mode} on noise-free {exp}: CM x residual up to {cm:.3} m/s², q̈1 residual up to {:.1} % of its RMS (exact: {:.1} %)",
                100.0 * q1,
                100.0 * exact_q1
            );
            // It runs, and it is off: the jittered stamps make the mean step wrong.
            assert!(cm.is_finite() && q1.is_finite(), "{mode} {exp}");
            assert!(q1 > 2.0 * exact_q1, "{mode} {exp}: {q1} against exact {exact_q1}");
            assert!(q1 < 0.6, "{mode} {exp}: q̈1 residual {:.0} % of its RMS", 100.0 * q1);
        }
    }
}

/// The largest residual of `channel` over the runs (relative to its RMS when `relative`).
fn worst(fa: &FolderAnalysis, channel: &str, relative: bool) -> f64 {
    rows(fa, channel)
        .iter()
        .map(|s| s.rms_difference / if relative { s.rms_observed } else { 1.0 })
        .fold(0.0, f64::max)
}

/// The independent simulator's clean runs: no channel shows a systematic
/// difference (angular slopes within 5 % of 1, CM means within three
/// standard errors of 0), and the residual is the size that sensor noise
/// alone gives: within a factor 1.4 of spacearm's own clean runs with the
/// same sensor settings, whose residual is noise only (the noise-free check
/// above shows the model error is two orders smaller).
#[test]
fn independent_clean_runs_agree_at_the_noise_level() {
    let samples = support::samples();
    let tmp = tempfile::tempdir().unwrap();
    for (exp, kind) in [
        ("1dof", ExperimentKind::OneDof),
        ("2dof", ExperimentKind::TwoDof),
        ("thruster", ExperimentKind::Thruster),
    ] {
        let theirs = analyze(
            &samples.join(format!("clean-{exp}")),
            Some(kind),
            &AnalysisOptions::default(),
        );
        let dir = tmp.path().join(exp);
        simulated(&dir, exp, false, 99, 6);
        let ours = analyze(&dir, Some(kind), &AnalysisOptions::default());
        let channels: Vec<String> = theirs.runs[0].channels.iter().map(|c| c.id.clone()).collect();
        for ch in &channels {
            let rms = |fa: &FolderAnalysis| {
                let r = rows(fa, ch);
                (r.iter().map(|s| s.rms_difference.powi(2)).sum::<f64>() / r.len() as f64).sqrt()
            };
            let ratio = rms(&theirs) / rms(&ours);
            assert!(
                (0.7..1.4).contains(&ratio),
                "{exp} {ch}: residual {:.4} vs own clean {:.4}",
                rms(&theirs),
                rms(&ours)
            );
            for s in rows(&theirs, ch) {
                if ch.starts_with("cm_") {
                    // Samples are correlated over the filter window: n_eff ≈ n / w.
                    let se = s.rms_difference / (s.samples as f64 / 5.0).sqrt();
                    assert!(
                        s.mean_difference.abs() < 3.0 * se + 0.003,
                        "{exp} {} {ch}: mean {:.4} vs SE {:.4}",
                        s.run,
                        s.mean_difference,
                        se
                    );
                } else {
                    assert!(
                        (0.95..1.05).contains(&s.slope),
                        "{exp} {} {ch}: slope {:.3}",
                        s.run,
                        s.slope
                    );
                    assert!(
                        s.correlation > 0.97,
                        "{exp} {} {ch}: correlation {:.3}",
                        s.run,
                        s.correlation
                    );
                }
            }
        }
    }
}

/// Golden summary on a two-run fixture: any change to the analysis's numbers
/// shows here. Regenerate with `SPACEARM_BLESS=1 cargo test --test suite analysis::`.
#[test]
fn golden_summary() {
    let dir = repo("tests/fixtures/golden");
    let fa = analyze(&dir, None, &AnalysisOptions::default());
    let got = String::from_utf8(output::summary_csv(&fa.stats).unwrap()).unwrap();
    let golden = dir.join("summary.expected.csv");
    if std::env::var_os("SPACEARM_BLESS").is_some() {
        std::fs::write(&golden, &got).unwrap();
    }
    let want = std::fs::read_to_string(&golden).expect("tests/fixtures/golden/summary.expected.csv (bless it once)");
    assert_eq!(got, want, "the summary of the golden fixture changed");
}

/// Every figure is written, as a valid PNG and a valid SVG.
#[test]
fn figures_are_valid_png_and_svg() {
    let tmp = tempfile::tempdir().unwrap();
    let fa = analyze(&repo("data/thruster"), None, &AnalysisOptions::default());
    let figs = spacearm::plot::chapter4::figures(&fa);
    assert_eq!(figs.len(), 5);
    for f in &figs {
        let files = spacearm::plot::render(
            &f.figure,
            tmp.path(),
            &[spacearm::plot::Format::Png, spacearm::plot::Format::Svg],
        )
        .unwrap();
        let png = std::fs::read(&files[0]).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", files[0].display());
        assert_eq!(&png[12..16], b"IHDR");
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert!(w >= 800 && h >= 400, "{w}×{h}");
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(
            svg.trim_start().starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{}",
            files[1].display()
        );
        assert!(svg.contains("time from the alignment line (s)"));
    }
    assert!(figs.iter().any(|f| f.thesis == "4.12(b)"));
}

/// An empty folder is a clear error; a folder with one broken run still
/// analyses the good runs and reports the bad one (and refuses with strict).
#[test]
fn bad_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let ov = ExperimentOverrides::default();
    let e = analyze_folder(
        &empty,
        &ov,
        &repo("params/abv.toml"),
        &AnalysisOptions::default(),
        false,
        &|| {},
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("empty"), "{e:#}");

    let mixed = tmp.path().join("mixed");
    std::fs::create_dir(&mixed).unwrap();
    std::fs::copy(repo("data/clean/2dof/run01.txt"), mixed.join("run01.txt")).unwrap();
    std::fs::copy(repo("data/clean/2dof/run02.txt"), mixed.join("run02.txt")).unwrap();
    let text = std::fs::read_to_string(repo("data/clean/2dof/run03.txt")).unwrap();
    let broken: String = text.lines().take(50).collect::<Vec<_>>().join("\n");
    std::fs::write(mixed.join("run03.txt"), broken).unwrap();
    let fa = analyze_folder(
        &mixed,
        &ov,
        &repo("params/abv.toml"),
        &AnalysisOptions::default(),
        false,
        &|| {},
    )
    .unwrap();
    assert_eq!(fa.runs.len(), 2);
    assert_eq!(fa.failures.len(), 1);
    assert!(
        fa.failures[0].1.contains("run03.txt") && fa.failures[0].1.contains("101"),
        "{}",
        fa.failures[0].1
    );
    let e = analyze_folder(
        &mixed,
        &ov,
        &repo("params/abv.toml"),
        &AnalysisOptions::default(),
        true,
        &|| {},
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("--strict"));
}

/// Not a check: the study behind the default filter window. Prints the RMS
/// residual and the slope per channel for several windows on the
/// independent simulator's clean 2-DOF runs. Run with
/// `cargo test --release --test suite analysis::window_study -- --ignored --nocapture`.
#[test]
#[ignore]
fn window_study() {
    use spacearm::signal::{Filter, FilterKind};
    let dir = support::samples().join("clean-2dof");
    for w in [1usize, 3, 5, 7, 9, 11, 15] {
        let kind = if w == 1 { FilterKind::None } else { FilterKind::Centered };
        let opt = AnalysisOptions {
            filter: Filter { kind, window: w },
            ..Default::default()
        };
        let fa = analyze(&dir, Some(ExperimentKind::TwoDof), &opt);
        let mut line = format!("| {w} |");
        for ch in ["cm_x", "cm_y", "theta_dd", "q1_dd", "q2_dd"] {
            let r = rows(&fa, ch);
            let rms = (r.iter().map(|s| s.rms_difference.powi(2)).sum::<f64>() / r.len() as f64).sqrt();
            let obs = (r.iter().map(|s| s.rms_observed.powi(2)).sum::<f64>() / r.len() as f64).sqrt();
            line += &format!(" {rms:.4} / {obs:.3} |");
        }
        println!("{line}");
    }
}
