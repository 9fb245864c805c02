//! The alternate analysis: integrating one run (rtol 1e-8, atol 1e-10), and
//! fitting PD gains (with torque limits) to one run.
//!
//! Run: `cargo bench --bench integrate`.

use criterion::{Criterion, criterion_group, criterion_main};
use spacearm::integrate::fit::fit_pd;
use spacearm::integrate::{IntegrateOptions, PdVariant, THESIS_GAINS, TorqueLaw, integrate_run, prepare, thesis_pd};
use spacearm::params::Params;
use spacearm::recording::{ExperimentOverrides, read_run, resolve};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("data/2dof");
    let exp = resolve(&dir, &ExperimentOverrides::default(), &root.join("params/abv.toml")).unwrap();
    let params = Params::load(&exp.params_path).unwrap();
    let rec = read_run(&dir.join("run01.txt"), &exp.columns).unwrap();
    let (model, _) = spacearm::analysis::run_model(&params, &exp, &rec).unwrap();
    let opt = IntegrateOptions::default();
    let tol = opt.tolerances();
    let p = prepare(&model, &exp.thrusters, &rec, &opt).unwrap();
    let measured = TorqueLaw::Measured { scale: 1.0 };
    let pd = TorqueLaw::Pd(thesis_pd(&THESIS_GAINS, &p.q_ss, PdVariant::Corrected));
    for (name, law) in [("measured", &measured), ("pd", &pd)] {
        let evals = integrate_run(&model, &p, law, &tol).unwrap().evals;
        eprintln!("integrate one run, {name} torques: {evals} right-hand-side evaluations");
    }
    c.bench_function("integrate_one_run_measured", |b| {
        b.iter(|| black_box(integrate_run(&model, &p, &measured, &tol).unwrap().evals))
    });
    c.bench_function("integrate_one_run_pd", |b| {
        b.iter(|| black_box(integrate_run(&model, &p, &pd, &tol).unwrap().evals))
    });
    let mut g = c.benchmark_group("fit");
    g.sample_size(10);
    g.bench_function("fit_pd_gains_with_limits_one_run", |b| {
        b.iter(|| black_box(fit_pd(&model, &p, &tol, true).1.integrations))
    });
    g.finish();
    let (_, f) = fit_pd(&model, &p, &tol, true);
    eprintln!("PD fit: {} iterations, {} integrations", f.iterations, f.integrations);
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
