//! The Dormand–Prince 5(4) integrator: convergence at its order, dense output
//! at its order, and error control that respects the tolerances, against a
//! tight reference on the vehicle itself.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::ode::{Tolerances, integrate, integrate_dense};
use spacearm::params::Params;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate_run};
use support::repo;

/// y'' = −sin(y) (pendulum) as a first-order system.
fn pendulum(_t: f64, y: &[f64], d: &mut [f64]) {
    d[0] = y[1];
    d[1] = -y[0].sin();
}

fn fixed_step(h: f64) -> Tolerances {
    // Tolerances so loose that every step is accepted: the step is h_max.
    Tolerances {
        rtol: 1e3,
        atol: 1e3,
        h_max: h,
        max_steps: 10_000_000,
    }
}

/// Order of convergence: with fixed steps the global error falls as h⁵.
#[test]
fn converges_at_fifth_order() {
    let reference = {
        let mut y = [1.2, 0.0];
        integrate(
            pendulum,
            0.0,
            &mut y,
            4.0,
            &Tolerances {
                rtol: 1e-13,
                atol: 1e-15,
                ..Default::default()
            },
            |_| {},
        )
        .unwrap();
        y
    };
    let err = |h: f64| {
        let mut y = [1.2, 0.0];
        integrate(pendulum, 0.0, &mut y, 4.0, &fixed_step(h), |_| {}).unwrap();
        ((y[0] - reference[0]).powi(2) + (y[1] - reference[1]).powi(2)).sqrt()
    };
    let (e1, e2, e3) = (err(0.2), err(0.1), err(0.05));
    let p1 = (e1 / e2).log2();
    let p2 = (e2 / e3).log2();
    assert!(
        (4.5..5.6).contains(&p1) && (4.5..5.6).contains(&p2),
        "observed orders {p1:.2}, {p2:.2} (errors {e1:e}, {e2:e}, {e3:e})"
    );
}

/// Dense output: the continuous extension is 4th order, so its error at
/// the step midpoints falls by about 2⁵ per halving (local error O(h⁵)).
#[test]
fn dense_output_converges_at_its_order() {
    let err = |h: f64| {
        let at: Vec<f64> = (0..(1.0 / h) as usize).map(|k| (k as f64 + 0.5) * h).collect();
        let mut worst = 0.0f64;
        let mut y = [1.0];
        integrate_dense(
            |t, y, d| d[0] = -y[0] * t.cos(),
            0.0,
            &mut y,
            1.0,
            &fixed_step(h),
            &at,
            |_, t, y| {
                let exact = (-t.sin()).exp();
                worst = worst.max((y[0] - exact).abs());
            },
        )
        .unwrap();
        worst
    };
    let (e1, e2) = (err(0.1), err(0.05));
    let p = (e1 / e2).log2();
    assert!(p > 3.8, "dense output order {p:.2} ({e1:e}, {e2:e})");
}

/// Error control: on the simulated vehicle, the error against a tight
/// reference (rtol 1e-12) shrinks with the tolerance and stays within a
/// modest multiple of it.
#[test]
fn respects_tolerances_on_the_vehicle() {
    let params = Params::load(&repo("params/abv.toml")).unwrap();
    let scenario = Scenario::load(&repo("params/scenario.toml")).unwrap();
    let cfg = |rtol: f64| SimConfig {
        spread: vec![],
        experiment: "2dof".into(),
        params: params.clone(),
        scenario: scenario.clone(),
        effects: vec![],
        extras: Vec::new(),
        seed: 4,
        noise_free: true,
        tol: Tolerances {
            rtol,
            atol: rtol * 1e-2,
            ..Default::default()
        },
    };
    let reference = simulate_run(&cfg(1e-12), 0).unwrap();
    let mut last = f64::INFINITY;
    for rtol in [1e-5, 1e-7, 1e-9] {
        let run = simulate_run(&cfg(rtol), 0).unwrap();
        // Largest error in joint angles over the run (rad).
        let mut worst = 0.0f64;
        for j in 0..2 {
            for (a, b) in run.recording.q[j].iter().zip(&reference.recording.q[j]) {
                worst = worst.max((a - b).abs());
            }
        }
        assert!(worst < 200.0 * rtol, "rtol {rtol:e}: joint angle error {worst:e}");
        assert!(worst < last, "error did not shrink with the tolerance");
        last = worst;
    }
}
