//! The batched model against the scalar reference (issue 23): its sine
//! and cosine within one ulp of libm over their range; the same
//! forward dynamics, loads and point accelerations on 10⁶ random states,
//! for 1, 2 and 3 joints, on every instruction set this processor has;
//! NaN and out-of-range angles handled as the scalar path handles them;
//! and inputs of the wrong shape refused.

use crate::support;

use spacearm::math::Vec2;
use spacearm::model::batch::trig;
use spacearm::model::{Assembly, BatchInputs, BatchModel, BatchOutputs, BodyPoint, Isa, Lock, Model, Workspace};
use spacearm::params::Params;
use spacearm::rng::Rng;
use support::repo;

fn model(params: &str, locks: &[Lock]) -> Model {
    let p = Params::load(&repo(params)).unwrap();
    Model::new(
        &p,
        &Assembly {
            locks: locks.to_vec(),
            braces: Vec::new(),
        },
    )
    .unwrap()
}

/// Random states in SoA: q (n), rates (n+1), torque inputs (n), load, acc (n+1).
struct States {
    q: Vec<Vec<f64>>,
    rates: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
    load: Vec<f64>,
    acc: Vec<Vec<f64>>,
}

fn states(n: usize, len: usize, seed: u64) -> States {
    let mut r = Rng::new(seed);
    let mut col = |lo: f64, hi: f64| (0..len).map(|_| r.range(lo, hi)).collect::<Vec<f64>>();
    States {
        q: (0..n).map(|_| col(-4.0, 4.0)).collect(),
        rates: (0..=n)
            .map(|k| if k == 0 { col(-2.0, 2.0) } else { col(-10.0, 10.0) })
            .collect(),
        tau: (0..n).map(|_| col(-1.0, 1.0)).collect(),
        load: col(-3.0, 3.0),
        acc: (0..=n).map(|_| col(-50.0, 50.0)).collect(),
    }
}

fn refs(v: &[Vec<f64>]) -> Vec<&[f64]> {
    v.iter().map(|c| c.as_slice()).collect()
}

/// The largest normwise relative difference, ‖batch − scalar‖∞ / ‖scalar‖∞
/// per sample over (θ̈, q̈, CM, ⁰ρ̈), between the batch and the scalar path
/// with the same torque scale, load and point.
fn worst_difference(
    m: &Model,
    scale: &[f64],
    load: &[(BodyPoint, Vec2)],
    point: &BodyPoint,
    s: &States,
    isa: Isa,
) -> f64 {
    let n = m.n_joints();
    let b = BatchModel::new(m)
        .unwrap()
        .with_torque_scale(scale)
        .with_load(m, load)
        .with_point(m, point);
    let (q, rates, tau, acc) = (refs(&s.q), refs(&s.rates), refs(&s.tau), refs(&s.acc));
    let x = BatchInputs {
        q: &q,
        rates: &rates,
        tau: &tau,
        load: Some(&s.load),
        acc: Some(&acc),
    };
    let mut out = BatchOutputs::default();
    b.forward_isa(isa, &x, &mut out).unwrap();
    let mut ws = Workspace::new();
    let mut worst = 0.0f64;
    for i in 0..s.load.len() {
        let qi: Vec<f64> = (0..n).map(|k| s.q[k][i]).collect();
        let ri: Vec<f64> = (0..=n).map(|k| s.rates[k][i]).collect();
        let ti: Vec<f64> = (0..n).map(|k| scale[k] * s.tau[k][i]).collect();
        let ai: Vec<f64> = (0..=n).map(|k| s.acc[k][i]).collect();
        ws.update(m, &qi, &ri);
        let mut g = m.zero_force();
        for (p, f) in load {
            ws.add_point_force(m, p, f * s.load[i], &mut g);
        }
        let a = ws.forward(m, &ti, &g);
        let rho = ws.acceleration(m, point, &ai);
        let mut reference: Vec<f64> = a.rot().to_vec();
        reference.extend([a.cm.x, a.cm.y, rho.x, rho.y]);
        let mut batch: Vec<f64> = (0..=n).map(|k| out.rot(k)[i]).collect();
        batch.extend([out.cm(0)[i], out.cm(1)[i], out.point(0)[i], out.point(1)[i]]);
        let norm = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = reference
            .iter()
            .zip(&batch)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(diff.is_finite(), "sample {i}: {reference:?} against {batch:?}");
        worst = worst.max(diff / norm);
    }
    worst
}

/// The batch follows the scalar equations of motion (the same H⁺, C⁺,
/// generalized forces and point kinematics) to 10⁻¹³ on 10⁶ random states
/// in all: a 1-joint chain (joint 2 locked) with the thrusters as the load
/// and the IMU, the 2-joint ABV, and SPOT's 3-joint arm (joint zero π/2)
/// with forces on links 2 and 3 and its end point, on every instruction set.
#[test]
fn batch_agrees_with_the_scalar_path_on_a_million_states() {
    let one = model("params/abv.toml", &[Lock { joint: 2, angle: 0.4 }]);
    let two = model("params/abv.toml", &[]);
    let three = model("params/spot/red.toml", &[]);
    let thrusters = |m: &Model| -> Vec<(BodyPoint, Vec2)> {
        [1u32, 3, 4]
            .iter()
            .map(|id| {
                let t = m.thruster(*id).unwrap();
                (t.point, t.direction * 0.5)
            })
            .collect()
    };
    type Case<'a> = (&'a str, &'a Model, Vec<f64>, Vec<(BodyPoint, Vec2)>, BodyPoint, usize);
    let cases: Vec<Case> = vec![
        ("1 joint", &one, vec![6.0], thrusters(&one), one.imu(), 250_000),
        ("2 joints", &two, vec![6.0, 7.0], thrusters(&two), two.imu(), 500_000),
        (
            "3 joints",
            &three,
            vec![1.0, 1.0, 1.0],
            vec![
                (three.point_on_link(2, Vec2::new(0.1, 0.02)), Vec2::new(0.3, -1.0)),
                (three.point_on_link(3, Vec2::new(0.05, 0.0)), Vec2::new(-0.7, 0.2)),
            ],
            three.point_on_link(3, Vec2::new(0.1, 0.0)),
            250_000,
        ),
    ];
    let mut total = 0;
    for (name, m, scale, load, point, len) in cases {
        let s = states(m.n_joints(), len, 23 + m.n_joints() as u64);
        for isa in Isa::available() {
            let w = worst_difference(m, &scale, &load, &point, &s, isa);
            println!("{name}, {isa:?}: worst normwise relative difference {w:.2e}");
            assert!(w < 1e-13, "{name}, {isa:?}: {w:e}");
        }
        total += len;
    }
    assert_eq!(total, 1_000_000);
}

/// A sample with a non-finite input gives NaN where the scalar path does:
/// a NaN rate or angle makes every angular acceleration NaN, but not the
/// CM acceleration of the load, which does not depend on them; a NaN
/// torque makes only the accelerations NaN. Samples with angles past the
/// vectorised range (10⁶ rad) are redone with libm and agree too.
#[test]
fn nan_and_large_angles_follow_the_scalar_path() {
    let m = model("params/abv.toml", &[]);
    let t = *m.thruster(3).unwrap();
    let load = [(t.point, t.direction)];
    let mut s = states(2, 37, 5);
    s.rates[1][3] = f64::NAN;
    s.q[0][4] = f64::NAN;
    s.tau[1][5] = f64::NAN;
    s.q[1][6] = 3.0e6;
    s.q[0][30] = -1.0e7;
    s.q[1][36] = 1.0e6 + 1.0;
    s.q[0][7] = 5.0e5; // past the scalar path's fast range, inside the batch's
    for isa in Isa::available() {
        let b = BatchModel::new(&m)
            .unwrap()
            .with_load(&m, &load)
            .with_point(&m, &m.imu());
        let (q, rates, tau, acc) = (refs(&s.q), refs(&s.rates), refs(&s.tau), refs(&s.acc));
        let x = BatchInputs {
            q: &q,
            rates: &rates,
            tau: &tau,
            load: Some(&s.load),
            acc: Some(&acc),
        };
        let mut out = BatchOutputs::default();
        b.forward_isa(isa, &x, &mut out).unwrap();
        let mut ws = Workspace::new();
        for i in 0..37 {
            ws.update(
                &m,
                &[s.q[0][i], s.q[1][i]],
                &[s.rates[0][i], s.rates[1][i], s.rates[2][i]],
            );
            let mut g = m.zero_force();
            ws.add_point_force(&m, &t.point, t.direction * s.load[i], &mut g);
            let a = ws.forward(&m, &[s.tau[0][i], s.tau[1][i]], &g);
            let rho = ws.acceleration(&m, &m.imu(), &[s.acc[0][i], s.acc[1][i], s.acc[2][i]]);
            let pairs = [
                (a.rot[0], out.rot(0)[i]),
                (a.rot[1], out.rot(1)[i]),
                (a.rot[2], out.rot(2)[i]),
                (a.cm.x, out.cm(0)[i]),
                (a.cm.y, out.cm(1)[i]),
                (rho.x, out.point(0)[i]),
                (rho.y, out.point(1)[i]),
            ];
            for (k, (r, v)) in pairs.iter().enumerate() {
                assert_eq!(r.is_nan(), v.is_nan(), "{isa:?} sample {i} output {k}: {r} against {v}");
                if r.is_finite() {
                    assert!(
                        (r - v).abs() <= 1e-12 * (1.0 + r.abs()),
                        "{isa:?} sample {i} output {k}: {r} against {v}"
                    );
                }
            }
        }
        assert!(out.rot(0)[3].is_nan() && out.rot(2)[4].is_nan() && out.rot(1)[5].is_nan());
        assert!(out.cm(0)[3].is_finite() && out.cm(0)[4].is_finite());
    }
}

/// Wrong shapes are errors naming the input, not panics or silent reads
/// past the end; a chain longer than three joints is refused with the
/// reason.
#[test]
fn wrong_inputs_are_refused() {
    let m = model("params/abv.toml", &[]);
    let b = BatchModel::new(&m).unwrap().with_point(&m, &m.imu());
    let s = states(2, 10, 1);
    let (q, rates, tau, acc) = (refs(&s.q), refs(&s.rates), refs(&s.tau), refs(&s.acc));
    let mut out = BatchOutputs::default();
    let short = &s.tau[1][..9];
    let tau_short = [tau[0], short];
    let cases: Vec<(BatchInputs, &str)> = vec![
        (
            BatchInputs {
                q: &q[..1],
                rates: &rates,
                tau: &tau,
                load: None,
                acc: Some(&acc),
            },
            "batch input `q`: 1 slices for 2 joints",
        ),
        (
            BatchInputs {
                q: &q,
                rates: &rates,
                tau: &tau_short,
                load: None,
                acc: Some(&acc),
            },
            "batch input `tau`: 9 samples, the rates have 10",
        ),
        (
            BatchInputs {
                q: &q,
                rates: &rates,
                tau: &tau,
                load: None,
                acc: None,
            },
            "batch input `acc`: the model has a point",
        ),
    ];
    for (x, expected) in cases {
        let e = b.forward(&x, &mut out).unwrap_err().to_string();
        assert!(e.starts_with(expected), "{e}");
    }
    // A 4-joint chain: barycentric vectors of four equal links.
    let bodies: Vec<spacearm::model::ChainBody> = (0..5)
        .map(|_| spacearm::model::ChainBody {
            mass: 1.0,
            inertia: 0.01,
            cm: Vec2::new(0.1, 0.0),
            next: Vec2::new(0.2, 0.0),
        })
        .collect();
    let bary = spacearm::model::Barycentric::from_bodies(&bodies);
    let long = Model::from_barycentric(bary, &[0.01; 5], &[0.0; 5]);
    let e = BatchModel::new(&long).unwrap_err().to_string();
    assert!(e.contains("at most 3 free joints; this model has 4"), "{e}");
}

/// Distance in ulps between `a` and the reference `b` (in units of b's ulp).
fn ulps(a: f64, b: f64) -> f64 {
    if a == b || (a.is_nan() && b.is_nan()) {
        return 0.0;
    }
    // b's binary exponent from its bits (subnormals: the smallest ulp).
    let exponent = ((b.to_bits() >> 52) & 0x7ff) as i32;
    let ulp = if exponent == 0 {
        f64::from_bits(1)
    } else {
        2f64.powi(exponent - 1023 - 52)
    };
    (a - b).abs() / ulp
}

fn worst(xs: impl Iterator<Item = f64>) -> (f64, f64, f64) {
    let (mut ws, mut wc, mut at) = (0.0f64, 0.0f64, 0.0);
    for x in xs {
        let (s0, c0) = x.sin_cos();
        for (s, c) in [trig::sin_cos::<false>(x), trig::sin_cos::<true>(x)] {
            let (es, ec) = (ulps(s, s0), ulps(c, c0));
            if es.max(ec) > ws.max(wc) {
                at = x;
            }
            ws = ws.max(es);
            wc = wc.max(ec);
        }
    }
    (ws, wc, at)
}

/// Within one ulp of libm, with and without fused multiply-adds, on a
/// dense sweep of [−2π, 2π], random arguments over the whole range, and
/// the hardest arguments: the doubles nearest to kπ/2 (and their
/// neighbours) for every k with |kπ/2| ≤ the limit.
#[test]
fn within_one_ulp_of_libm_over_the_range() {
    let dense = (-2_000_000..=2_000_000).map(|i| i as f64 * (std::f64::consts::TAU / 2e6));
    let (s, c, at) = worst(dense);
    assert!(s <= 1.0 && c <= 1.0, "dense: {s} {c} ulp at {at:e}");
    let mut rng = Rng::new(7);
    let random = (0..2_000_000).map(|_| {
        let scale = 10f64.powf(rng.range(-8.0, 6.0));
        rng.range(-1.0, 1.0) * scale
    });
    let (s, c, at) = worst(random);
    assert!(s <= 1.0 && c <= 1.0, "random: {s} {c} ulp at {at:e}");
    let kmax = (trig::TRIG_LIMIT / std::f64::consts::FRAC_PI_2) as i64;
    let hard = (-kmax..=kmax).flat_map(|k| {
        let x = k as f64 * std::f64::consts::FRAC_PI_2;
        [
            x,
            f64::from_bits(x.to_bits().wrapping_add(1)),
            f64::from_bits(x.to_bits().wrapping_sub(1)),
        ]
    });
    let (s, c, at) = worst(hard);
    assert!(s <= 1.0 && c <= 1.0, "near kπ/2: {s} {c} ulp at {at:e}");
}

/// Special values: sin 0 = 0, cos 0 = 1 exactly; NaN and ±∞ give NaN
/// as libm does. (The sign of a zero sine is not kept.)
#[test]
fn special_values() {
    for fma in [false, true] {
        let f = |x| {
            if fma {
                trig::sin_cos::<true>(x)
            } else {
                trig::sin_cos::<false>(x)
            }
        };
        for z in [0.0, -0.0] {
            assert_eq!(f(z), (0.0, 1.0));
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = f(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
    }
}
