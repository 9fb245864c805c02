//! The model's speed (issues 2 and 23), single thread, N = 2 ABV.
//!
//! `forward_dynamics_n2`: one scalar evaluation per sample through the
//! `Workspace` (H⁺ and C⁺ at the sample's state, thruster 3 through J⁺,
//! the solve), on 4096 random states.
//!
//! `batch_forward_n2`: the batched model on the C++ anchor's job
//! (`../shared/anchors/closed_form.cpp`): 10⁶ states in a structure of
//! arrays, 7 inputs (q1, q2, θ̇, q̇1, q̇2, τ1, τ2) to 3 outputs (θ̈, q̈1, q̈2),
//! drawn as the anchor draws them; with the best instruction set of this
//! processor and with each one; then 4096 states (in cache), and the
//! sweep's form (torque constants, thrusters, the IMU's ⁰ρ̈). Criterion
//! reports time per iteration and elements per second; ns per sample is
//! time / 10⁶ (or / 4096).
//!
//! Run: `cargo bench --bench model` (beside the anchor, in the same window:
//! `scripts/bench-model.sh`).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use spacearm::model::{Assembly, BatchInputs, BatchModel, BatchOutputs, Isa, Model, Workspace};
use spacearm::params::Params;
use spacearm::rng::Rng;
use std::hint::black_box;

fn abv() -> Model {
    let params = Params::load(concat!(env!("CARGO_MANIFEST_DIR"), "/params/abv.toml").as_ref()).unwrap();
    Model::new(&params, &Assembly::default()).unwrap()
}

fn scalar(c: &mut Criterion) {
    let model = abv();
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

/// The anchor's inputs: q ∈ π·U(−1, 1), rates 3·U(−1, 1), τ 5.4·U(−1, 1).
fn anchor_columns(n: usize) -> Vec<Vec<f64>> {
    let mut r = Rng::new(12345);
    let scale = [std::f64::consts::PI, std::f64::consts::PI, 3.0, 3.0, 3.0, 5.4, 5.4];
    let mut cols: Vec<Vec<f64>> = (0..7).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        for (c, s) in cols.iter_mut().zip(scale) {
            c.push(s * r.range(-1.0, 1.0));
        }
    }
    cols
}

fn batch(c: &mut Criterion) {
    let model = abv();
    let plain = BatchModel::new(&model).unwrap();
    let mut g = c.benchmark_group("batch_forward_n2");
    g.sample_size(30);
    for (n, label) in [(1_000_000usize, "1M"), (4096, "4096")] {
        let cols = anchor_columns(n);
        let c: Vec<&[f64]> = cols.iter().map(|v| v.as_slice()).collect();
        let x = BatchInputs {
            q: &c[0..2],
            rates: &c[2..5],
            tau: &c[5..7],
            load: None,
            acc: None,
        };
        let mut out = BatchOutputs::default();
        g.throughput(Throughput::Elements(n as u64));
        let isas: Vec<Option<Isa>> = if n == 1_000_000 {
            std::iter::once(None)
                .chain(Isa::available().into_iter().map(Some))
                .collect()
        } else {
            vec![None]
        };
        for isa in isas {
            let name = match isa {
                None => format!("anchor_job_{label}_best").to_lowercase(),
                Some(i) => format!("anchor_job_{label}_{i:?}").to_lowercase(),
            };
            g.bench_function(&name, |b| {
                b.iter(|| {
                    match isa {
                        None => plain.forward(black_box(&x), &mut out).unwrap(),
                        Some(i) => plain.forward_isa(i, black_box(&x), &mut out).unwrap(),
                    }
                    black_box(out.rot(2)[n - 1])
                })
            });
        }
    }
    // The sweep's form: currents × torque constants, thrusters 1 and 3 sharing
    // the thrust, the IMU's acceleration from measured (θ̈, q̈).
    let n = 4096;
    let cols = anchor_columns(n);
    let mut r = Rng::new(9);
    let extra: Vec<Vec<f64>> = (0..4).map(|_| (0..n).map(|_| r.range(-5.0, 5.0)).collect()).collect();
    let sweep_form = BatchModel::new(&model)
        .unwrap()
        .with_torque_scale(&[6.0, 6.0])
        .with_thrusters(&model, &[1, 3], 0.5)
        .with_point(&model, &model.imu());
    let c: Vec<&[f64]> = cols.iter().map(|v| v.as_slice()).collect();
    let e: Vec<&[f64]> = extra.iter().map(|v| v.as_slice()).collect();
    let x = BatchInputs {
        q: &c[0..2],
        rates: &c[2..5],
        tau: &c[5..7],
        load: Some(e[0]),
        acc: Some(&e[1..4]),
    };
    let mut out = BatchOutputs::default();
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("sweep_form_4096_best", |b| {
        b.iter(|| {
            sweep_form.forward(black_box(&x), &mut out).unwrap();
            black_box(out.point(1)[n - 1])
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = scalar, batch
}
criterion_main!(benches);
