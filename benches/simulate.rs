//! Simulating one 2-DOF run to a file, reading the 30 bundled runs, and
//! simulating a folder of ten 4-minute SPOT logs to disk (issue 17's
//! target: ≤ 2 s).
//!
//! Run: `cargo bench --bench simulate`.

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::recording::{ColumnMap, list_runs, read_paths, read_run};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate_run};
use std::hint::black_box;
use std::path::Path;

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn bench(c: &mut Criterion) {
    let cfg = SimConfig {
        spread: vec![],
        experiment: "2dof".into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: spacearm::effects::load(&repo("params/effects/thesis-suspected.toml"), 2).unwrap(),
        extras: Vec::new(),
        seed: 1,
        noise_free: false,
        tol: Tolerances::default(),
    };
    let dir = tempfile::tempdir().unwrap();
    let mut i = 0;
    c.bench_function("simulate_2dof_run_to_file", |b| {
        b.iter(|| {
            let run = simulate_run(&cfg, i % 10).unwrap();
            let text = spacearm::recording::format_data_txt(&run.recording).unwrap();
            spacearm::io::atomic_write(&dir.path().join("run.txt"), text.as_bytes()).unwrap();
            i += 1;
            black_box(run.truth.rhs_evaluations)
        })
    });
    let mut paths = Vec::new();
    for d in ["data/1dof", "data/2dof", "data/thruster"] {
        paths.extend(list_runs(&repo(d)).unwrap());
    }
    assert_eq!(paths.len(), 30);
    let map = ColumnMap::data_txt();
    c.bench_function("read_30_runs_serial", |b| {
        b.iter(|| {
            let mut n = 0;
            for p in &paths {
                n += read_run(p, &map).unwrap().len();
            }
            black_box(n)
        })
    });
    c.bench_function("read_30_runs_parallel", |b| {
        b.iter(|| black_box(read_paths(&repo("data"), &paths, &map).runs.len()))
    });
}

fn bench_spot(c: &mut Criterion) {
    use spacearm::sim::spot::{self, SpotConfig, scenario::SpotForms, scenario::SpotScenario, writer::Layout};
    let forms = SpotForms::default();
    let base = SpotScenario::load(&repo("params/spot/scenario.toml")).unwrap();
    assert_eq!(
        base.timing.duration, 240.0,
        "the shipped scenario's runs last 4 minutes"
    );
    let cfg = SpotConfig {
        scenario: forms.apply(&base),
        forms,
        params: Params::load(&repo("params/spot/red.toml")).unwrap(),
        effects: vec![spacearm::effects::Effect::ThrustScale { k: 0.9 }],
        spread: vec![],
        extras: Vec::new(),
        seed: 1,
        noise_free: false,
        tol: Tolerances::default(),
        layout: Layout::Fields81,
    };
    let dir = tempfile::tempdir().unwrap();
    let mut i = 0;
    c.bench_function("simulate_spot_10_runs_of_4_min_to_disk", |b| {
        b.iter(|| {
            let runs = spot::simulate(&cfg, 10).unwrap();
            let out = dir.path().join(format!("spot{i}"));
            spot::write_folder(
                &out,
                &cfg,
                &runs,
                &repo("params/spot/red.toml"),
                &repo("params/spot/scenario.toml"),
                &repo("params/columns/spot-red.toml"),
            )
            .unwrap();
            i += 1;
            black_box(runs.len())
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots().sample_size(30);
    targets = bench
}
criterion_group! {
    name = spot_benches;
    config = Criterion::default().without_plots().sample_size(10);
    targets = bench_spot
}
criterion_main!(benches, spot_benches);
