//! The missing-physics diagnosis of a folder: reading, the rows of every
//! hypothesis (encoder delay 0–4 lines, clipped currents), the selection
//! with its leave-one-run-out cross-validation, the held-out before/after
//! analyses and integrations, and locating the mismatches; figures and
//! files are not written.
//!
//! Run: `cargo bench --bench diagnose`.

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::diagnose::{Options, diagnose_folder};
use spacearm::recording::ExperimentOverrides;
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let params = root.join("params/abv.toml");
    let mut g = c.benchmark_group("diagnose");
    g.sample_size(10);
    for folder in ["data/1dof", "data/2dof", "data/thruster"] {
        let dir = root.join(folder);
        let d = diagnose_folder(
            &dir,
            &ExperimentOverrides::default(),
            &params,
            &Options::default(),
            true,
            &|| {},
        )
        .unwrap();
        eprintln!(
            "{folder}: {} runs, {} effects named",
            d.runs.len(),
            d.identification.found.len()
        );
        g.bench_function(format!("{folder} (10 runs)"), |b| {
            b.iter(|| {
                let d = diagnose_folder(
                    &dir,
                    &ExperimentOverrides::default(),
                    &params,
                    &Options::default(),
                    true,
                    &|| {},
                );
                black_box(d.unwrap().identification.found.len())
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
