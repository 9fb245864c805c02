//! The chapter-4 analysis: the per-sample path (differencing and model) of
//! one run, single thread; and all 30 bundled runs with tables and figures.
//!
//! Run: `cargo bench --bench analysis`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use spacearm::analysis::folder::analyze_folder;
use spacearm::analysis::{AnalysisOptions, analyze_run, output, run_model};
use spacearm::params::Params;
use spacearm::plot::{self, Format};
use spacearm::recording::{ColumnMap, ExperimentOverrides, read_run, resolve};
use std::hint::black_box;
use std::path::Path;

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn bench(c: &mut Criterion) {
    let params = Params::load(&repo("params/abv.toml")).unwrap();
    let dir = repo("data/2dof");
    let exp = resolve(&dir, &ExperimentOverrides::default(), &repo("params/abv.toml")).unwrap();
    let rec = read_run(&dir.join("run01.txt"), &ColumnMap::data_txt()).unwrap();
    let (model, locks) = run_model(&params, &exp, &rec).unwrap();
    let opt = AnalysisOptions::default();
    let mut g = c.benchmark_group("analysis");
    g.throughput(Throughput::Elements(rec.len() as u64));
    g.bench_function("per_sample_path_one_run", |b| {
        b.iter(|| {
            black_box(
                analyze_run(&model, &locks, &exp.thrusters, &rec, &opt)
                    .unwrap()
                    .channels
                    .len(),
            )
        })
    });
    g.finish();

    let tmp = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("bundled");
    g.sample_size(10);
    g.bench_function("analyze_30_runs_with_figures", |b| {
        b.iter(|| {
            use rayon::prelude::*;
            ["1dof", "2dof", "thruster"].par_iter().for_each(|e| {
                let fa = analyze_folder(
                    &repo("data").join(e),
                    &ExperimentOverrides::default(),
                    &repo("params/abv.toml"),
                    &opt,
                    true,
                    &|| {},
                )
                .unwrap();
                let dest = tmp.path().join(e);
                output::write_tables(&dest, &fa.title(), &fa.runs, &fa.stats, &fa.failures).unwrap();
                plot::chapter4::figures(&fa).par_iter().for_each(|f| {
                    plot::render(&f.figure, &dest, &[Format::Png, Format::Svg]).unwrap();
                });
            });
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
