//! The sweep benchmark (issues 7 and 23): a Monte Carlo over ten vehicle
//! parameters × the 30 bundled runs (data/1dof, data/2dof, data/thruster)
//! at the acceleration level, on all cores, timed phase by phase. A timed
//! binary rather than criterion: one iteration takes seconds, and the figure
//! that matters is the wall time of the whole sweep.
//!
//! Run: `cargo bench --bench sweep` (the 10⁵-draw Monte Carlo of
//! params/variants-mc-100k.toml, three repetitions; prints each phase and
//! the total, min and median). Environment:
//! * `SWEEP_BENCH_VARIANTS=10k` (or `100k`, the default): the variants file;
//! * `SWEEP_BENCH_REPS=N`: repetitions;
//! * `SWEEP_BENCH_ENGINE=scalar` (or `batch`, the default): how the model is
//!   evaluated ([`spacearm::sweep::Engine`]);
//! * `SWEEP_BENCH_CSV=1`: also time writing `results.csv` (145 MB for 10k
//!   variants, 1.45 GB for 100k) to a temporary folder.

use spacearm::analysis::AnalysisOptions;
use spacearm::recording::ExperimentOverrides;
use spacearm::sweep::variants::VariantsFile;
use spacearm::sweep::{self, Engine, SweepOptions, data, score};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn main() {
    let which = std::env::var("SWEEP_BENCH_VARIANTS").unwrap_or_else(|_| "100k".into());
    let name = format!("sweep_{which}_variants_30_runs_accel");
    // `cargo bench` passes `--bench`; a filter argument that does not match skips the run.
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    if !args.is_empty() && !args.iter().any(|a| name.contains(a.as_str())) {
        return;
    }
    let reps: usize = std::env::var("SWEEP_BENCH_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let engine = match std::env::var("SWEEP_BENCH_ENGINE").as_deref() {
        Ok("scalar") => Engine::Scalar,
        _ => Engine::Batch,
    };
    let csv = std::env::var("SWEEP_BENCH_CSV").is_ok_and(|v| v == "1");
    let dirs = [repo("data/1dof"), repo("data/2dof"), repo("data/thruster")];
    let threads = rayon::current_num_threads();
    println!("{name}: {threads} threads, {reps} repetitions, {engine:?} engine");
    let mut totals = Vec::new();
    for rep in 0..reps {
        let t0 = Instant::now();
        let d = data::load(
            &dirs,
            &ExperimentOverrides::default(),
            &repo("params/abv.toml"),
            &AnalysisOptions::default(),
            true,
            &|| {},
        )
        .unwrap();
        let t_load = t0.elapsed();
        let t = Instant::now();
        let set = VariantsFile::load(&repo(&format!("params/variants-mc-{which}.toml")))
            .unwrap()
            .expand(&d.params[0].table, &d.params[0].path)
            .unwrap();
        let params = sweep::validate(&set, &d, &|| {}).unwrap();
        let t_validate = t.elapsed();
        let t = Instant::now();
        let opts = SweepOptions {
            accel: true,
            position: false,
            ..Default::default()
        };
        let res = sweep::run_with(&set, &params, &d, &opts, engine, &|| {});
        let t_run = t.elapsed();
        let t = Instant::now();
        let scores = score::score(&set, &d, &res);
        let summary = sweep::output::summarize(&set, &d, &res, &scores);
        black_box(&summary);
        let t_score = t.elapsed();
        let total = t0.elapsed();
        let evals: usize = res.variants.iter().map(|v| v.evaluated).sum();
        let samples: usize = d.runs.iter().map(|r| r.accel.len()).sum::<usize>() * set.variants.len();
        let csv_time = if csv {
            let tmp = tempfile::tempdir().unwrap();
            let path = tmp.path().join("results.csv");
            let t = Instant::now();
            sweep::output::write_results_csv(&path, &set, &d, &res).unwrap();
            let e = t.elapsed().as_secs_f64();
            let mb = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
            format!(", results.csv {e:.3} s ({mb:.0} MB, {:.0} MB/s)", mb / e)
        } else {
            String::new()
        };
        println!(
            "  rep {}: {} variants × {} runs ({evals} evaluations, {:.0} M samples): read+prepare {:.3} s, overrides+validation {:.3} s, sweep {:.3} s ({:.2} µs per variant × run), scores+summary {:.3} s, total {:.3} s{csv_time}",
            rep + 1,
            set.variants.len(),
            d.runs.len(),
            samples as f64 / 1e6,
            t_load.as_secs_f64(),
            t_validate.as_secs_f64(),
            t_run.as_secs_f64(),
            t_run.as_secs_f64() * 1e6 / evals.max(1) as f64,
            t_score.as_secs_f64(),
            total.as_secs_f64()
        );
        totals.push(total.as_secs_f64());
    }
    totals.sort_by(f64::total_cmp);
    println!(
        "{name}: total min {:.2} s, median {:.2} s (target for 100k: ≤ 30 s)",
        totals[0],
        totals[totals.len() / 2]
    );
}
