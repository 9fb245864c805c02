//! One forward-dynamics evaluation for the N = 2 ABV: H⁺ and C⁺ at the
//! sample's state, the generalized force of thruster 3 through J⁺, and the
//! solve for (⁰r̈_cm, θ̈, q̈). Single thread, random states.
//!
//! Run: `cargo bench --bench model`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use spacearm::model::{Assembly, Model, Workspace};
use spacearm::params::Params;
use spacearm::rng::Rng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let params = Params::load(concat!(env!("CARGO_MANIFEST_DIR"), "/params/abv.toml").as_ref()).unwrap();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    let t3 = *model.thruster(3).unwrap();
    let mut r = Rng::new(1);
    const N: usize = 4096;
    let states: Vec<([f64; 2], [f64; 3], [f64; 2])> = (0..N)
        .map(|_| {
            (
                [r.range(-3.0, 3.0), r.range(-3.0, 3.0)],
                [r.range(-2.0, 2.0), r.range(-10.0, 10.0), r.range(-10.0, 10.0)],
                [r.range(-5.4, 5.4), r.range(-5.4, 5.4)],
            )
        })
        .collect();
    let mut g = c.benchmark_group("forward_dynamics_n2");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("hplus_cplus_jplus_solve", |b| {
        let mut ws = Workspace::new();
        b.iter(|| {
            let mut acc = 0.0;
            for (q, rates, tau) in &states {
                ws.update(&model, black_box(q), black_box(rates));
                let mut f = model.zero_force();
                ws.add_point_force(&model, &t3.point, t3.direction * t3.force, &mut f);
                let a = ws.forward(&model, tau, &f);
                acc += a.rot[0] + a.rot[1] + a.rot[2] + a.cm.x;
            }
            black_box(acc)
        })
    });
    g.bench_function("update_only", |b| {
        let mut ws = Workspace::new();
        b.iter(|| {
            let mut acc = 0.0;
            for (q, rates, _) in &states {
                ws.update(&model, black_box(q), black_box(rates));
                acc += ws.omega()[1];
            }
            black_box(acc)
        })
    });
    g.bench_function("sin_cos_x2", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (q, _, _) in &states {
                let (s1, c1) = spacearm::math::sin_cos(black_box(q[0]));
                let (s2, c2) = spacearm::math::sin_cos(black_box(q[1]));
                acc += s1 + c1 + s2 + c2;
            }
            black_box(acc)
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
