//! Physics checks of the barycentric model against laws and against an
//! independent derivation. Each test names the law it verifies.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::math::{Vec2, rotate};
use spacearm::model::{Assembly, Lock, Model, Workspace};
use spacearm::rng::Rng;
use support::lagrange::Direct;
use support::{abv, max_abs, random_chain};

fn random_state(r: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>) {
    let u: Vec<f64> = (0..n + 3).map(|_| r.range(-3.0, 3.0)).collect();
    let ud: Vec<f64> = (0..n + 3).map(|_| r.range(-4.0, 4.0)).collect();
    (u, ud)
}

/// Lagrange's equations: H⁺ and C⁺ of the barycentric model equal those of
/// the kinetic energy of the link CMs, differentiated exactly, for chains of
/// 1, 2, 3 and 5 links.
#[test]
fn h_and_c_match_independent_lagrangian() {
    for &n in &[1usize, 2, 3, 5] {
        for seed in 0..6u64 {
            let params = random_chain(n, 100 * n as u64 + seed);
            let model = Model::new(&params, &Assembly::default()).unwrap();
            let direct = Direct::from_params(&params);
            let mut r = Rng::new(seed + 17);
            let mut ws = Workspace::new();
            for _ in 0..5 {
                let (u, ud) = random_state(&mut r, n);
                ws.update(&model, &u[3..], &ud[2..]);
                let h = ws.h_plus(&model);
                let c = ws.c_plus();
                let (hl, _) = direct.h_and_hdot(&u, &ud);
                let cl = direct.c(&u, &ud);
                let hscale = max_abs(hl.iter().flatten().copied());
                let herr = max_abs(
                    (0..n + 3)
                        .flat_map(|i| (0..n + 3).map(move |j| (i, j)))
                        .map(|(i, j)| h[(i, j)] - hl[i][j]),
                );
                assert!(
                    herr <= 1e-8 * hscale,
                    "N={n} seed={seed}: H⁺ error {herr:e} vs scale {hscale:e}"
                );
                let cscale = max_abs(cl.iter().copied()).max(1e-12);
                let cerr = max_abs((0..n + 3).map(|i| c[i] - cl[i]));
                assert!(
                    cerr <= 1e-8 * cscale,
                    "N={n} seed={seed}: C⁺ error {cerr:e} vs scale {cscale:e}\n{c:?}\n{cl:?}"
                );
            }
        }
    }
}

/// Positive definiteness: H⁺ is a symmetric positive-definite matrix at every
/// pose (it is the metric of the kinetic energy), and the link CMs balance
/// about the system CM, Σ m_k ρ_k = 0.
#[test]
fn h_is_spd_and_cms_balance() {
    for &n in &[1usize, 2, 3, 5] {
        let params = random_chain(n, 7 + n as u64);
        let model = Model::new(&params, &Assembly::default()).unwrap();
        let mut ws = Workspace::new();
        let mut r = Rng::new(99);
        for _ in 0..200 {
            let (u, ud) = random_state(&mut r, n);
            ws.update(&model, &u[3..], &ud[2..]);
            let h = ws.h_plus(&model);
            let asym = (&h - h.transpose()).abs().max();
            assert!(asym <= 1e-12 * h.abs().max(), "H⁺ not symmetric: {asym:e}");
            let eig = h.clone().symmetric_eigen();
            assert!(
                eig.eigenvalues.min() > 0.0,
                "H⁺ not positive definite: {}",
                eig.eigenvalues
            );
            let rho = ws.body_positions(&model);
            let sum: Vec2 = (0..=n).map(|k| rho[k] * model.mass(k)).sum();
            assert!(sum.norm() < 1e-12 * model.total_mass(), "Σ m ρ = {sum:?}");
        }
    }
}

/// Barycentric kinematics against direct kinematics: r_cm + T₀ρ_k is the
/// link CM position the joint chain gives, and its derivative is the link
/// CM velocity.
#[test]
fn barycentric_positions_match_direct_kinematics() {
    for &n in &[1usize, 2, 3, 5] {
        let params = random_chain(n, 31 + n as u64);
        let model = Model::new(&params, &Assembly::default()).unwrap();
        let direct = Direct::from_params(&params);
        let mut ws = Workspace::new();
        let mut r = Rng::new(5);
        for _ in 0..20 {
            let (u, ud) = random_state(&mut r, n);
            ws.update(&model, &u[3..], &ud[2..]);
            let (p, v, _, _) = direct.velocities(&u, &ud);
            let theta = u[2];
            // ⁰ṙ_cm: the inertial CM velocity in link 0 components.
            let vcm0 = rotate(-theta, Vec2::new(ud[0], ud[1]));
            for k in 0..=n {
                let pt = model.body_cm(k);
                let pos = Vec2::new(u[0], u[1]) + rotate(theta, ws.position(&model, &pt));
                let vel = rotate(theta, vcm0 + ws.velocity(&model, &pt));
                assert!(
                    (pos - Vec2::new(p[k][0], p[k][1])).norm() < 1e-12,
                    "position of link {k}"
                );
                assert!(
                    (vel - Vec2::new(v[k][0], v[k][1])).norm() < 1e-11,
                    "velocity of link {k}"
                );
            }
        }
    }
}

/// Virtual work: the generalized force of a point force is F·∂r_p/∂u, and
/// the thesis's J_S⁺ᵀ[f; n] route gives the same numbers at the base CM.
#[test]
fn point_force_matches_virtual_work_and_jacobian_transpose() {
    let params = abv();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    let mut ws = Workspace::new();
    let mut r = Rng::new(11);
    for _ in 0..20 {
        let q = [r.range(-2.0, 2.0), r.range(-2.0, 2.0)];
        ws.update(&model, &q, &[0.0, 0.0, 0.0]);
        let f0 = Vec2::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0));
        // Virtual work by finite differences of the point position.
        for point in model.pucks().iter().chain(std::iter::once(&model.imu())) {
            let mut g = model.zero_force();
            ws.add_point_force(&model, point, f0, &mut g);
            let h = 1e-6;
            for m in 0..3 {
                // perturb θ (m=0) or q_m
                let mut qp = q;
                let mut qm = q;
                let (dp, dm);
                if m == 0 {
                    // rotating the whole system about the CM by δθ moves the point by δθ ẑ×ρ.
                    let rho = ws.position(&model, point);
                    dp = rotate(h, rho);
                    dm = rotate(-h, rho);
                } else {
                    qp[m - 1] += h;
                    qm[m - 1] -= h;
                    let mut w = Workspace::new();
                    w.update(&model, &qp, &[0.0; 3]);
                    dp = w.position(&model, point);
                    w.update(&model, &qm, &[0.0; 3]);
                    dm = w.position(&model, point);
                }
                let vw = f0.dot(&((dp - dm) / (2.0 * h)));
                assert!((g.v[m + 2] - vw).abs() < 1e-8, "Q[{m}] {} vs {}", g.v[m + 2], vw);
            }
        }
        // J_S⁺ᵀ route for a wrench at the base CM.
        let n0 = r.range(-0.3, 0.3);
        let gj = ws.base_wrench(&model, f0, n0);
        let mut gp = model.zero_force();
        ws.add_point_force(&model, &model.body_cm(0), f0, &mut gp);
        ws.add_body_torque(0, n0, &mut gp);
        for i in 0..5 {
            assert!((gj.v[i] - gp.v[i]).abs() < 1e-12);
        }
    }
}

/// Locked joints: a model with joint j welded at angle a is the full model
/// with q_j = a and q̇_j = q̈_j = 0 (rows and columns of the free
/// coordinates of H⁺ and C⁺ coincide).
#[test]
fn locked_model_equals_full_model_with_joint_held() {
    for &(n, lock, zeros) in &[
        (2usize, 2usize, false),
        (2, 1, false),
        (3, 2, false),
        (5, 3, false),
        (3, 2, true),
        (3, 1, true),
    ] {
        // With `zeros`, joints off the link axes and with joint zeros: the
        // weld must add the locked joint's zero to its angle.
        let params = if zeros {
            off_axis_chain(n, 700 + lock as u64)
        } else {
            random_chain(n, 400 + (n * 10 + lock) as u64)
        };
        let full = Model::new(&params, &Assembly::default()).unwrap();
        let mut r = Rng::new(3);
        for _ in 0..10 {
            let a = r.range(-2.0, 2.0);
            let locked = Model::new(
                &params,
                &Assembly {
                    locks: vec![Lock { joint: lock, angle: a }],
                    braces: vec![],
                },
            )
            .unwrap();
            let (u, mut ud) = random_state(&mut r, n);
            let mut q: Vec<f64> = u[3..].to_vec();
            q[lock - 1] = a;
            ud[2 + lock] = 0.0;
            let mut ws_f = Workspace::new();
            ws_f.update(&full, &q, &ud[2..]);
            let free: Vec<usize> = (0..n + 3).filter(|&i| i != 2 + lock).collect();
            let ql: Vec<f64> = (1..=n).filter(|&j| j != lock).map(|j| q[j - 1]).collect();
            let rl: Vec<f64> = free[2..].iter().map(|&i| ud[i]).collect();
            let mut ws_l = Workspace::new();
            ws_l.update(&locked, &ql, &rl);
            let hf = ws_f.h_plus(&full);
            let hl = ws_l.h_plus(&locked);
            let cf = ws_f.c_plus();
            let cl = ws_l.c_plus();
            let scale = hf.abs().max();
            for (a_, &i) in free.iter().enumerate() {
                for (b_, &j) in free.iter().enumerate() {
                    assert!((hf[(i, j)] - hl[(a_, b_)]).abs() < 1e-11 * scale, "H n={n} lock={lock}");
                }
                assert!(
                    (cf[i] - cl[a_]).abs() < 1e-10 * (1.0 + cf.abs().max()),
                    "C n={n} lock={lock}"
                );
            }
        }
    }
}

/// The brace of the 1-DOF experiment: welding joint 2 with the brace
/// attached gives the same free-coordinate dynamics as the free model of the
/// vehicle with the brace as an extra body and joint 2 held.
#[test]
fn brace_locked_model_equals_extra_body_model_held() {
    let text = std::fs::read_to_string(support::repo("params/abv.toml")).unwrap();
    let with_body = text.replace("[[brace]]", "[[extra_body]]");
    let p_body = spacearm::params::Params::from_str(&with_body, "abv-extra.toml".as_ref()).unwrap();
    let p = abv();
    let full = Model::new(&p_body, &Assembly::default()).unwrap();
    let q2 = 0.0194;
    let locked = Model::new(
        &p,
        &Assembly {
            locks: vec![Lock { joint: 2, angle: q2 }],
            braces: vec!["brace".into()],
        },
    )
    .unwrap();
    assert!((locked.total_mass() - (14.39 + 4.189 + 3.518 + 0.5)).abs() < 1e-12);
    let mut wf = Workspace::new();
    let mut wl = Workspace::new();
    wf.update(&full, &[1.2, q2], &[0.3, -2.0, 0.0]);
    wl.update(&locked, &[1.2], &[0.3, -2.0]);
    let hf = wf.h_plus(&full);
    let hl = wl.h_plus(&locked);
    for i in 0..4 {
        for j in 0..4 {
            assert!((hf[(i, j)] - hl[(i, j)]).abs() < 1e-12, "H[{i},{j}]");
        }
        assert!((wf.c_plus()[i] - wl.c_plus()[i]).abs() < 1e-12);
    }
}

/// Inverse dynamics inverts forward dynamics.
#[test]
fn inverse_dynamics_inverts_forward() {
    let params = random_chain(3, 5);
    let model = Model::new(&params, &Assembly::default()).unwrap();
    let mut ws = Workspace::new();
    let mut r = Rng::new(8);
    for _ in 0..50 {
        let (u, ud) = random_state(&mut r, 3);
        ws.update(&model, &u[3..], &ud[2..]);
        let tau = [r.range(-5.0, 5.0), r.range(-5.0, 5.0), r.range(-5.0, 5.0)];
        let mut q = model.zero_force();
        ws.add_point_force(&model, &model.pucks()[1], Vec2::new(0.3, -0.2), &mut q);
        let acc = ws.forward(&model, &tau, &q);
        let g = ws.inverse(&model, &acc);
        for i in 0..6 {
            let expect = q.v[i] + if i >= 3 { tau[i - 3] } else { 0.0 };
            assert!(
                (g.v[i] - expect).abs() < 1e-9 * (1.0 + expect.abs()),
                "{i}: {} vs {expect}",
                g.v[i]
            );
        }
    }
}

/// Lagrange's equations in momentum form: p = H⁺u̇ and ∂T/∂q from the
/// workspace equal ∂T/∂u̇ and ∂T/∂u of the independent direct-kinematics
/// Lagrangian, and dp/dt = Q + ∂T/∂q holds along the forward dynamics.
#[test]
fn momentum_form_matches_lagrangian() {
    for &n in &[1usize, 2, 3, 5] {
        let params = random_chain(n, 900 + n as u64);
        let model = Model::new(&params, &Assembly::default()).unwrap();
        let direct = Direct::from_params(&params);
        let mut r = Rng::new(4);
        let mut ws = Workspace::new();
        for _ in 0..5 {
            let (u, ud) = random_state(&mut r, n);
            ws.update(&model, &u[3..], &ud[2..]);
            let p = ws.generalized_momentum();
            let (h, _) = direct.h_and_hdot(&u, &ud);
            let g = direct.dt_du(&u, &ud);
            let kg = ws.kinetic_gradient();
            for m in 0..=n {
                let pl: f64 = (0..n + 3).map(|k| h[m + 2][k] * ud[k]).sum();
                assert!((p[m] - pl).abs() < 1e-9 * (1.0 + pl.abs()), "N={n} p[{m}]");
                assert!(
                    (kg[m] - g[m + 2]).abs() < 1e-9 * (1.0 + g[m + 2].abs()),
                    "N={n} dT/dq[{m}]: {} vs {}",
                    kg[m],
                    g[m + 2]
                );
            }
            // dp/dt = τ + ∂T/∂q along the dynamics, by a central difference in time.
            let tau: Vec<f64> = (0..n).map(|k| 0.3 * (k as f64 + 1.0)).collect();
            let dt = 1e-6;
            let step = |sgn: f64, ws: &mut Workspace| -> [f64; spacearm::model::MAX_BODIES] {
                ws.update(&model, &u[3..], &ud[2..]);
                let a = ws.forward(&model, &tau, &model.zero_force());
                let q2: Vec<f64> = (0..n).map(|k| u[3 + k] + sgn * dt * ud[3 + k]).collect();
                let r2: Vec<f64> = (0..=n).map(|k| ud[2 + k] + sgn * dt * a.rot[k]).collect();
                ws.update(&model, &q2, &r2);
                ws.generalized_momentum()
            };
            let pp = step(1.0, &mut ws);
            let pm = step(-1.0, &mut ws);
            ws.update(&model, &u[3..], &ud[2..]);
            let kg = ws.kinetic_gradient();
            for m in 0..=n {
                let dpdt = (pp[m] - pm[m]) / (2.0 * dt);
                let rhs = if m == 0 { 0.0 } else { tau[m - 1] } + kg[m];
                assert!(
                    (dpdt - rhs).abs() < 1e-5 * (1.0 + rhs.abs()),
                    "N={n} m={m}: dp/dt {dpdt} vs {rhs}"
                );
            }
        }
    }
}

/// Virtual work on a general chain, checked against the independent direct
/// kinematics: a force F at any point of any link has generalized force
/// Q_i = F·∂r_p/∂u_i (the CM-translation part is F itself, in link-0
/// components), and a pure torque n on link k does work n δφ_k, so it acts
/// on θ and on q_1..q_k and on nothing else.
#[test]
fn forces_and_torques_on_any_link_do_their_virtual_work() {
    for (n, seed) in [(2usize, 5u64), (3, 6), (5, 7)] {
        let params = random_chain(n, seed);
        let model = Model::new(&params, &Assembly::default()).unwrap();
        let direct = Direct::from_params(&params);
        let mut ws = Workspace::new();
        let mut r = Rng::new(seed + 100);
        for _ in 0..10 {
            let mut u = vec![r.range(-0.5, 0.5), r.range(-0.5, 0.5), r.range(-3.0, 3.0)];
            u.extend((0..n).map(|_| r.range(-2.0, 2.0)));
            ws.update(&model, &u[3..], &vec![0.0; n + 1]);
            let theta = u[2];
            for link in 0..=n {
                let at = Vec2::new(r.range(-0.3, 0.3), r.range(-0.3, 0.3));
                let f = Vec2::new(r.range(-2.0, 2.0), r.range(-2.0, 2.0)); // Table frame
                let mut g = model.zero_force();
                ws.add_point_force(&model, &model.point_on_link(link, at), rotate(-theta, f), &mut g);
                // The point in the Table frame by direct kinematics.
                let point = |u: &[f64]| -> Vec2 {
                    let (p, phi) = direct.kinematics::<f64>(u);
                    let c = direct.cm[link];
                    Vec2::new(p[link][0], p[link][1]) + rotate(phi[link], at - Vec2::new(c[0], c[1]))
                };
                let h = 1e-6;
                let mut q_fd = Vec::new();
                for i in 0..u.len() {
                    let (mut up, mut um) = (u.clone(), u.clone());
                    up[i] += h;
                    um[i] -= h;
                    q_fd.push(f.dot(&((point(&up) - point(&um)) / (2.0 * h))));
                }
                // Translation: Q = F, expressed in link-0 components by the model.
                let trans = rotate(theta, Vec2::new(g.v[0], g.v[1]));
                assert!(
                    (trans - Vec2::new(q_fd[0], q_fd[1])).norm() < 1e-7,
                    "N={n} link {link}: translation"
                );
                for i in 2..u.len() {
                    assert!(
                        (g.v[i] - q_fd[i]).abs() < 1e-7 * (1.0 + q_fd[i].abs()),
                        "N={n} link {link}: Q[{i}] {} vs virtual work {}",
                        g.v[i],
                        q_fd[i]
                    );
                }
                // A pure torque on the same link.
                let torque = r.range(-1.0, 1.0);
                let mut gt = model.zero_force();
                ws.add_body_torque(link, torque, &mut gt);
                for i in 0..u.len() {
                    let expected = if (2..=2 + link).contains(&i) { torque } else { 0.0 };
                    assert!(
                        (gt.v[i] - expected).abs() < 1e-15,
                        "N={n} torque on link {link}: Q[{i}] = {}",
                        gt.v[i]
                    );
                }
            }
        }
    }
}

/// A random chain whose joints sit far off link x axes (joint 1 at up to
/// 80° from link 0's x, as SPOT's shoulder at 73°) and whose joints have a
/// `zero` (the link's rotation from the previous one at a recorded q = 0).
fn off_axis_chain(n: usize, seed: u64) -> spacearm::params::Params {
    let mut r = Rng::new(seed);
    let mut s = String::new();
    for k in 0..=n {
        let (len, ang) = (r.range(0.1, 0.3), r.range(-1.4, 1.4));
        s += &format!(
            "[[link]]\nmass = {}\ninertia = {}\ncm = [{}, {}]\nnext = [{}, {}]\n",
            if k == 0 { r.range(5.0, 15.0) } else { r.range(0.1, 2.0) },
            r.range(0.0005, 0.3),
            r.range(-0.05, 0.2),
            r.range(-0.05, 0.05),
            len * ang.cos(),
            len * ang.sin()
        );
    }
    for _ in 0..n {
        s += &format!(
            "[[joint]]\nzero = {}\ntorque_constant = 1.0\ncurrent_limit = 0.1\n",
            r.range(-3.0, 3.0)
        );
    }
    s += "[imu]\nat = [0.0, 0.0]\n";
    spacearm::params::Params::from_str(&s, std::path::Path::new("off-axis.toml")).unwrap()
}

/// Lagrange's equations with joints off the link axes and non-zero joint
/// zeros: H⁺, C⁺ and the link CM positions of the barycentric model equal
/// the independent derivation's, which rotates link k by q_k + zero_k.
#[test]
fn joint_zeros_and_off_axis_joints_match_independent_lagrangian() {
    for &n in &[1usize, 3, 4] {
        for seed in 0..4u64 {
            let params = off_axis_chain(n, 900 + 10 * n as u64 + seed);
            let model = Model::new(&params, &Assembly::default()).unwrap();
            let direct = Direct::from_params(&params);
            let mut r = Rng::new(seed + 3);
            let mut ws = Workspace::new();
            for _ in 0..5 {
                let (u, ud) = random_state(&mut r, n);
                ws.update(&model, &u[3..], &ud[2..]);
                let h = ws.h_plus(&model);
                let c = ws.c_plus();
                let (hl, _) = direct.h_and_hdot(&u, &ud);
                let cl = direct.c(&u, &ud);
                let hscale = max_abs(hl.iter().flatten().copied());
                let herr = max_abs(
                    (0..n + 3)
                        .flat_map(|i| (0..n + 3).map(move |j| (i, j)))
                        .map(|(i, j)| h[(i, j)] - hl[i][j]),
                );
                assert!(herr <= 1e-8 * hscale, "N={n} seed={seed}: H⁺ error {herr:e}");
                let cscale = max_abs(cl.iter().copied()).max(1e-12);
                let cerr = max_abs((0..n + 3).map(|i| c[i] - cl[i]));
                assert!(cerr <= 1e-8 * cscale, "N={n} seed={seed}: C⁺ error {cerr:e}");
                let (p, _, _, _) = direct.velocities(&u, &ud);
                for k in 0..=n {
                    let pos = Vec2::new(u[0], u[1]) + rotate(u[2], ws.position(&model, &model.body_cm(k)));
                    assert!((pos - Vec2::new(p[k][0], p[k][1])).norm() < 1e-12, "link {k}");
                }
            }
        }
    }
}

/// The vehicle file of SPOT's RED (params/spot/red.toml) against the lab's
/// own equations (DynamicEquationDerivation_Symbolic_PSFrame.m): the link
/// CMs r1, r2, r3 relative to the base CM r0, and the kinetic energy
/// Σ ½ m_k |ṙ_k|² + ½ I_k ω_k² with the lab's masses and inertias
/// (Run_Initializer.m), at random poses and rates.
#[test]
fn spot_vehicle_file_matches_the_labs_derivation() {
    let params = spacearm::params::Params::load(&support::repo("params/spot/red.toml")).unwrap();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    let d2r = std::f64::consts::PI / 180.0;
    let (phi, b0) = (73.2749 * d2r, 0.25);
    let a = [0.196822, 0.198152, 0.062097];
    let b = [0.107678, 0.106348, 0.025153];
    let m = [11.211, 0.345, 0.335, 0.111];
    let inertia = [0.20215, 0.003704, 0.003506, 0.000106];
    assert!((model.total_mass() - m.iter().sum::<f64>()).abs() < 1e-12);
    let hp = std::f64::consts::FRAC_PI_2;
    // r_k − r0 of the derivation, for attitude q0 and joints q.
    let lab = |q0: f64, q: [f64; 3]| -> [Vec2; 4] {
        let dir = |ang: f64| Vec2::new(ang.cos(), ang.sin());
        let s = b0 * dir(phi + q0);
        let (p1, p2, p3) = (hp + q0 + q[0], hp + q0 + q[0] + q[1], hp + q0 + q[0] + q[1] + q[2]);
        [
            Vec2::zeros(),
            s + a[0] * dir(p1),
            s + (a[0] + b[0]) * dir(p1) + a[1] * dir(p2),
            s + (a[0] + b[0]) * dir(p1) + (a[1] + b[1]) * dir(p2) + a[2] * dir(p3),
        ]
    };
    let mut r = Rng::new(73);
    let mut ws = Workspace::new();
    for _ in 0..50 {
        let q0 = r.range(-4.0, 4.0);
        let q = [r.range(-3.0, 3.0), r.range(-3.0, 3.0), r.range(-3.0, 3.0)];
        let rates = [
            r.range(-1.0, 1.0),
            r.range(-2.0, 2.0),
            r.range(-2.0, 2.0),
            r.range(-2.0, 2.0),
        ];
        ws.update(&model, &q, &rates);
        let want = lab(q0, q);
        let base = rotate(q0, ws.position(&model, &model.body_cm(0)));
        for k in 1..4 {
            let got = rotate(q0, ws.position(&model, &model.body_cm(k))) - base;
            assert!((got - want[k]).norm() < 1e-12, "link {k}: {got:?} vs {:?}", want[k]);
        }
        // Kinetic energy: ṙ_k by central differences of the lab's r_k, with
        // the base CM at rest (ṙ0 = 0, so v_cm = Σ m_k ṙ_k / M).
        let h = 1e-6;
        let at = |t: f64| {
            lab(
                q0 + rates[0] * t,
                [q[0] + rates[1] * t, q[1] + rates[2] * t, q[2] + rates[3] * t],
            )
        };
        let (fwd, bwd) = (at(h), at(-h));
        let mut t_lab = 0.0;
        let mut p = Vec2::zeros();
        let mut omega = 0.0;
        for k in 0..4 {
            let v = (fwd[k] - bwd[k]) / (2.0 * h);
            if k > 0 {
                omega += rates[k];
            } else {
                omega = rates[0];
            }
            t_lab += 0.5 * m[k] * v.norm_squared() + 0.5 * inertia[k] * omega * omega;
            p += m[k] * v;
        }
        let v_cm = rotate(-q0, p / model.total_mass());
        let t_model = ws.kinetic_energy(&model, v_cm);
        assert!(
            (t_model - t_lab).abs() < 1e-7 * t_lab.max(1e-3),
            "kinetic energy {t_model} vs the lab's {t_lab}"
        );
    }
}
