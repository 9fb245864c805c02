//! The batched model on the C++ anchor's job, timed the anchor's way
//! (../shared/anchors/closed_form.cpp): N states of the N = 2 ABV in a
//! structure of arrays, 7 inputs (q1, q2, θ̇, q̇1, q̇2, τ1, τ2) drawn as the
//! anchor draws them, to 3 outputs (θ̈, q̈1, q̈2), REPS repetitions; per
//! repetition the wall time per sample, and also the thread's CPU time per
//! sample (from /proc/thread-self/schedstat, which leaves out the time the
//! thread waited for a core: on a shared machine, the nearest measure of an
//! idle core). Median and minimum of each, for every instruction set.
//!
//!   cargo run --release --example batch_forward -- [N=1000000] [REPS=7]
//!
//! `scripts/bench-model.sh` runs it beside the anchor.

use spacearm::model::{Assembly, BatchInputs, BatchModel, BatchOutputs, Isa, Model};
use spacearm::params::Params;
use spacearm::rng::Rng;
use std::time::Instant;

/// CPU time of this thread (ns), or NaN where procfs does not say.
fn thread_cpu_ns() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|t| t.parse::<f64>().ok()))
        .unwrap_or(f64::NAN)
}

fn median_min(v: &mut [f64]) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0])
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    let reps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(7);
    let params = Params::load(concat!(env!("CARGO_MANIFEST_DIR"), "/params/abv.toml").as_ref()).unwrap();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    let batch = BatchModel::new(&model).unwrap();
    let mut r = Rng::new(12345);
    let scale = [std::f64::consts::PI, std::f64::consts::PI, 3.0, 3.0, 3.0, 5.4, 5.4];
    let cols: Vec<Vec<f64>> = {
        let mut c: Vec<Vec<f64>> = (0..7).map(|_| Vec::with_capacity(n)).collect();
        for _ in 0..n {
            for (col, s) in c.iter_mut().zip(scale) {
                col.push(s * r.range(-1.0, 1.0));
            }
        }
        c
    };
    let c: Vec<&[f64]> = cols.iter().map(|v| v.as_slice()).collect();
    let x = BatchInputs {
        q: &c[0..2],
        rates: &c[2..5],
        tau: &c[5..7],
        load: None,
        acc: None,
    };
    let mut out = BatchOutputs::default();
    println!(
        "batched model, N = 2, {n} states, {reps} repetitions (best: {:?})",
        Isa::detect()
    );
    for isa in Isa::available().into_iter().rev() {
        batch.forward_isa(isa, &x, &mut out).unwrap(); // warm: pages of the outputs
        let (mut wall, mut cpu) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            let (t0, c0) = (Instant::now(), thread_cpu_ns());
            batch.forward_isa(isa, &x, &mut out).unwrap();
            cpu.push((thread_cpu_ns() - c0) / n as f64);
            wall.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
        }
        let checksum: f64 = (0..3).map(|k| out.rot(k).iter().sum::<f64>()).sum();
        let (wm, wmin) = median_min(&mut wall);
        let (cm, cmin) = median_min(&mut cpu);
        println!(
            "  {:<9} wall median {wm:6.2} ns/sample (min {wmin:5.2}), CPU median {cm:6.2} ns/sample (min {cmin:5.2})  (checksum {checksum:.6e})",
            format!("{isa:?}")
        );
    }
}
