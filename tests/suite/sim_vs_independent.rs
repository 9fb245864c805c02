//! Two implementations agree, or one is wrong: the accelerations the model
//! calculates from a recording's state and currents must match the
//! derivatives of the recorded signals, on the independent simulator's
//! noise-free runs and on spacearm's own.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::math::Vec2;
use spacearm::model::{Assembly, Model, Workspace};
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::recording::{ColumnMap, Recording, read_run};
use spacearm::signal::{Differencing, Stencil};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate_run};
use support::repo;

/// RMS of observed and of observed − calculated for (CM x, CM y, θ̈, q̈₁, q̈₂),
/// skipping the 50 ms around the command step, where q̈ jumps and no
/// five-point stencil can follow it.
fn residuals(rec: &Recording, imu_lever_arm: bool) -> ([f64; 5], [f64; 5]) {
    let params = Params::load(&repo("params/abv.toml")).unwrap();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    let st = Stencil::new(&rec.t, Differencing::Exact);
    let qd: Vec<Vec<f64>> = rec.q.iter().map(|q| st.apply(q)).collect();
    let qdd: Vec<Vec<f64>> = qd.iter().map(|q| st.apply(q)).collect();
    let thdd = st.apply(&rec.gyro_rate);
    let tt = rec.realigned_time();
    let imu = if imu_lever_arm { model.imu() } else { model.body_cm(0) };
    let mut ws = Workspace::new();
    let (mut so, mut sr, mut n) = ([0.0; 5], [0.0; 5], 0.0);
    for i in 4..rec.len() - 4 {
        if tt[i].abs() < 0.05 {
            continue;
        }
        ws.update(
            &model,
            &[rec.q[0][i], rec.q[1][i]],
            &[rec.gyro_rate[i], qd[0][i], qd[1][i]],
        );
        let a = ws.forward(
            &model,
            &[6.0 * rec.current[0][i], 6.0 * rec.current[1][i]],
            &model.zero_force(),
        );
        let rho = ws.acceleration(&model, &imu, &[thdd[i], qdd[0][i], qdd[1][i]]);
        let cm = Vec2::new(rec.accel_x[i], rec.accel_y[i]) - rho;
        let obs = [cm.x, cm.y, thdd[i], qdd[0][i], qdd[1][i]];
        let calc = [a.cm.x, a.cm.y, a.rot[0], a.rot[1], a.rot[2]];
        for k in 0..5 {
            so[k] += obs[k] * obs[k];
            sr[k] += (obs[k] - calc[k]).powi(2);
        }
        n += 1.0;
    }
    (so.map(|v| (v / n).sqrt()), sr.map(|v| (v / n).sqrt()))
}

/// The agreement a consistent pair of simulator and model reaches: angular
/// accelerations within 5 % RMS (the five-point stencil's error where the
/// drives saturate and q̈ jumps), and the CM still to 0.02 m/s² after the
/// accelerometer's ~3 m/s² of lever-arm acceleration is removed.
fn assert_consistent(label: &str, rec: &Recording) {
    let (obs, res) = residuals(rec, true);
    for k in 2..5 {
        assert!(
            res[k] < 0.05 * obs[k],
            "{label}: channel {k}: residual {:.3} vs signal {:.3}",
            res[k],
            obs[k]
        );
    }
    for k in 0..2 {
        assert!(res[k] < 0.02, "{label}: CM channel {k}: residual {:.4} m/s²", res[k]);
    }
    // Negative control: without the IMU lever arm the CM check fails by far.
    let (_, res_no_arm) = residuals(rec, false);
    assert!(
        res_no_arm[0].max(res_no_arm[1]) > 0.2,
        "{label}: the lever arm should matter"
    );
}

#[test]
fn independent_noise_free_runs_match_the_model() {
    let dir = support::samples().join("noisefree-2dof");
    for f in ["run01.txt", "run02.txt"] {
        let rec = read_run(&dir.join(f), &ColumnMap::data_txt()).unwrap();
        assert_consistent(f, &rec);
    }
}

#[test]
fn own_noise_free_runs_match_the_model() {
    let cfg = SimConfig {
        spread: vec![],
        experiment: "2dof".into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: vec![],
        extras: Vec::new(),
        seed: 5,
        noise_free: true,
        tol: Tolerances::default(),
    };
    for i in 0..3 {
        let run = simulate_run(&cfg, i).unwrap();
        assert_consistent(&format!("own run {i}"), &run.recording);
    }
}

/// A convention error is caught: flipping the IMU y sign (reading field 7
/// as link-0 y) breaks the agreement.
#[test]
fn a_sign_error_in_the_imu_frame_is_caught() {
    let dir = support::samples().join("noisefree-2dof");
    let mut rec = read_run(&dir.join("run01.txt"), &ColumnMap::data_txt()).unwrap();
    for a in rec.accel_y.iter_mut() {
        *a = -*a;
    }
    let (_, res) = residuals(&rec, true);
    assert!(res[1] > 0.5, "flipped IMU y should show: {:.3}", res[1]);
}
