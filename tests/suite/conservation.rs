//! Conservation laws of the free-floating model, integrated with a fixed-step
//! RK4 inside the test. The invariants are measured by the independent
//! direct-kinematics code (tests/suite/support/lagrange.rs), not by the model.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::math::{Vec2, rotate};
use spacearm::model::{Assembly, Model, Workspace};
use support::lagrange::Direct;
use support::{abv, random_chain};

/// State y = (x_cm, y_cm, θ, q…, ẋ_cm, ẏ_cm, θ̇, q̇…) with the CM inertial.
fn rhs(model: &Model, ws: &mut Workspace, t: f64, y: &[f64], torque: &dyn Fn(f64, usize) -> f64) -> Vec<f64> {
    let n = model.n_joints();
    let d = n + 3;
    let q = &y[3..d];
    let rates = &y[d + 2..2 * d];
    ws.update(model, q, rates);
    let tau: Vec<f64> = (0..n).map(|j| torque(t, j)).collect();
    let acc = ws.forward(model, &tau, &model.zero_force());
    let a_cm = rotate(y[2], acc.cm);
    let mut dy = vec![0.0; 2 * d];
    dy[..d].copy_from_slice(&y[d..]);
    dy[d] = a_cm.x;
    dy[d + 1] = a_cm.y;
    dy[d + 2..].copy_from_slice(acc.rot());
    dy
}

fn rk4(model: &Model, y0: &[f64], t_end: f64, dt: f64, torque: &dyn Fn(f64, usize) -> f64) -> Vec<f64> {
    let mut ws = Workspace::new();
    let mut y = y0.to_vec();
    let steps = (t_end / dt).round() as usize;
    let axpy = |y: &[f64], k: &[f64], h: f64| -> Vec<f64> { y.iter().zip(k).map(|(a, b)| a + h * b).collect() };
    for s in 0..steps {
        let t = s as f64 * dt;
        let k1 = rhs(model, &mut ws, t, &y, torque);
        let k2 = rhs(model, &mut ws, t + dt / 2.0, &axpy(&y, &k1, dt / 2.0), torque);
        let k3 = rhs(model, &mut ws, t + dt / 2.0, &axpy(&y, &k2, dt / 2.0), torque);
        let k4 = rhs(model, &mut ws, t + dt, &axpy(&y, &k3, dt), torque);
        for i in 0..y.len() {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    y
}

fn invariants(direct: &Direct, y: &[f64]) -> ([f64; 2], f64, f64) {
    let d = direct.n_dof();
    direct.invariants(&y[..d], &y[d..])
}

fn initial_state(n: usize) -> Vec<f64> {
    let d = n + 3;
    let mut y = vec![0.0; 2 * d];
    y[0] = 0.1;
    y[1] = -0.2;
    y[2] = 0.3;
    for j in 0..n {
        y[3 + j] = 0.4 - 0.3 * j as f64;
        y[d + 3 + j] = 0.8 * (j as f64 + 1.0) * if j % 2 == 0 { 1.0 } else { -1.0 };
    }
    y[d] = 0.012;
    y[d + 1] = -0.007;
    y[d + 2] = 0.25;
    y
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

/// Momentum conservation: with only internal joint torques acting, linear
/// momentum and angular momentum about the system CM stay constant over 5 s.
#[test]
fn internal_torques_conserve_momentum() {
    for (name, params) in [
        ("abv", abv()),
        ("random N=3", random_chain(3, 77)),
        ("random N=5", random_chain(5, 78)),
    ] {
        let model = Model::new(&params, &Assembly::default()).unwrap();
        let direct = Direct::from_params(&params);
        let n = model.n_joints();
        let y0 = initial_state(n);
        let torque = |t: f64, j: usize| 0.4 * ((1.3 + 0.7 * j as f64) * t + j as f64).sin();
        let y1 = rk4(&model, &y0, 5.0, 5e-4, &torque);
        let (p0, l0, _) = invariants(&direct, &y0);
        let (p1, l1, _) = invariants(&direct, &y1);
        let pn = (p0[0].powi(2) + p0[1].powi(2)).sqrt();
        let dp = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt() / pn;
        assert!(dp < 1e-9, "{name}: linear momentum drifted by {dp:e} (relative)");
        assert!(rel(l1, l0) < 1e-9, "{name}: angular momentum {l0} → {l1}");
        // The model's own angular momentum agrees with the direct one.
        let mut ws = Workspace::new();
        let d = n + 3;
        ws.update(&model, &y1[3..d], &y1[d + 2..]);
        assert!(
            rel(ws.angular_momentum(&model), l1) < 1e-12,
            "{name}: model L vs direct L"
        );
        // The model's own linear momentum, body by body, agrees with the
        // direct one (in the Table frame), and its part relative to the CM
        // vanishes: Σ m_k ρ̇_k = 0 is what makes the CM the barycenter.
        let p_model = rotate(
            y1[2],
            ws.linear_momentum(&model, rotate(-y1[2], Vec2::new(y1[d], y1[d + 1]))),
        );
        assert!(
            (p_model - Vec2::new(p1[0], p1[1])).norm() < 1e-12 * pn.max(1.0),
            "{name}: model p vs direct p"
        );
        let relative = ws.linear_momentum(&model, Vec2::zeros()).norm();
        assert!(relative < 1e-12, "{name}: Σ m_k ρ̇_k = {relative:e}");
        // The motion was not trivial: the joints moved.
        assert!((y1[3] - y0[3]).abs() > 0.1, "{name}: joints barely moved");
    }
}

/// Energy conservation: with no torque and no friction, kinetic energy stays
/// constant over 5 s (as do both momenta).
#[test]
fn free_motion_conserves_energy() {
    for (name, params) in [("abv", abv()), ("random N=3", random_chain(3, 91))] {
        let model = Model::new(&params, &Assembly::default()).unwrap();
        let direct = Direct::from_params(&params);
        let n = model.n_joints();
        let y0 = initial_state(n);
        let y1 = rk4(&model, &y0, 5.0, 5e-4, &|_, _| 0.0);
        let (_, l0, t0) = invariants(&direct, &y0);
        let (_, l1, t1) = invariants(&direct, &y1);
        assert!(rel(t1, t0) < 1e-9, "{name}: energy {t0} → {t1}");
        assert!(rel(l1, l0) < 1e-9, "{name}: angular momentum {l0} → {l1}");
        let mut ws = Workspace::new();
        let d = n + 3;
        ws.update(&model, &y1[3..d], &y1[d + 2..]);
        let t_model = ws.kinetic_energy(&model, Vec2::new(y1[d], y1[d + 1]));
        assert!(rel(t_model, t1) < 1e-12, "{name}: model T vs direct T");
    }
}

/// An external force breaks conservation (the check is not vacuous): a
/// thruster's force changes linear momentum by F·t.
#[test]
fn thruster_changes_momentum_by_impulse() {
    let params = abv();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    let direct = Direct::from_params(&params);
    let d = 5;
    let y0 = initial_state(2);
    // Fixed inertial force via the CM only: integrate with a thruster by hand.
    let mut ws = Workspace::new();
    let mut y = y0.clone();
    let dt = 1e-3;
    let t3 = *model.thruster(3).unwrap();
    for _ in 0..1000 {
        let f = |y: &[f64], ws: &mut Workspace| -> Vec<f64> {
            ws.update(&model, &y[3..d], &y[d + 2..]);
            let mut g = model.zero_force();
            ws.add_point_force(&model, &t3.point, t3.direction * t3.force, &mut g);
            let acc = ws.forward(&model, &[0.0, 0.0], &g);
            let a = rotate(y[2], acc.cm);
            let mut dy = vec![0.0; 2 * d];
            dy[..d].copy_from_slice(&y[d..]);
            dy[d] = a.x;
            dy[d + 1] = a.y;
            dy[d + 2..].copy_from_slice(acc.rot());
            dy
        };
        let k1 = f(&y, &mut ws);
        let y2: Vec<f64> = y.iter().zip(&k1).map(|(a, b)| a + dt / 2.0 * b).collect();
        let k2 = f(&y2, &mut ws);
        let y3: Vec<f64> = y.iter().zip(&k2).map(|(a, b)| a + dt / 2.0 * b).collect();
        let k3 = f(&y3, &mut ws);
        let y4: Vec<f64> = y.iter().zip(&k3).map(|(a, b)| a + dt * b).collect();
        let k4 = f(&y4, &mut ws);
        for i in 0..y.len() {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let (p0, _, _) = invariants(&direct, &y0);
    let (p1, _, _) = invariants(&direct, &y);
    let dp = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
    // |Δp| = F·1 s exactly when the force magnitude is constant (its direction turns with the base).
    assert!(dp > 0.3 && dp <= 0.383 + 1e-9, "impulse {dp}");
}
