//! A characterised force in the exact propagation of the base.
//!
//! The exact refit of the external effects ([`crate::diagnose::select::external`]) propagates
//! the base along each run's recorded joints ([`crate::momentum`]): it is
//! linear in the run's initial state and in any forcing that does not
//! depend on the propagated state. The library's forces on the base
//! ([`crate::diagnose::rows::library`]) are such forcings when they are evaluated on the
//! recorded pose: a force constant in the Table frame or in link 0, a
//! torque constant or turning with the attitude, and a spring's −k r₀ with
//! r₀ the camera's base position. So a force outside the vocabulary,
//! characterised, can stand beside drag and tilt in the exact refit, each
//! of its columns one more global unknown, and a vocabulary effect is
//! vetoed or kept against that richer alternative.

use crate::diagnose::rows::library::{self, Term};
use crate::math::{Vec2, rotate};
use crate::model::{MAX_BODIES, MAX_JOINTS, Model, Workspace};
use crate::momentum::{BasePath, ExternalModel, Span, held_joints};

/// A known forcing of the base, per line: a force (Table frame) and its
/// torque about the system CM.
#[derive(Debug, Clone, PartialEq)]
pub struct Forcing {
    /// Force, Table frame (N).
    pub force: Vec<Vec2>,
    /// Torque about the system CM (N m).
    pub torque: Vec<f64>,
}

/// Whether a library term pushes or turns the base (a joint torque and the
/// accelerometer's scale do not: the propagation along the recorded
/// joints never sees them).
pub fn on_base(t: Term) -> bool {
    matches!(
        t,
        Term::TableForce | Term::BodyForce | Term::Spring | Term::BaseTorque | Term::TurningTorque | Term::SpringLever
    )
}

/// The recorded joints of a path with the lines before the first reading
/// held at it, and its camera pose with the dropouts filled.
fn path_inputs(p: &BasePath) -> (Vec<Vec<f64>>, [Vec<f64>; 3]) {
    let span = Span {
        start: 0,
        end: p.t.len(),
        motion_start: 0,
        motion_end: p.t.len(),
    };
    let q = held_joints(p, &span);
    let pose = [
        crate::integrate::fill_gaps(&p.pose[0]).0,
        crate::integrate::fill_gaps(&p.pose[1]).0,
        crate::integrate::fill_gaps(&p.pose[2]).0,
    ];
    (q, pose)
}

/// The forcings of the base terms among `terms`, one per column, in the
/// order of the terms' columns, on one run's path.
pub fn base_forcings(model: &Model, p: &BasePath, terms: &[Term]) -> Vec<Forcing> {
    let (q, pose) = path_inputs(p);
    let base: Vec<Term> = terms.iter().copied().filter(|t| on_base(*t)).collect();
    library::line_terms(model, &q, &pose[2], &pose[0], &pose[1], &base)
        .into_iter()
        .map(|l| Forcing {
            force: l.force,
            torque: l.torque,
        })
        .collect()
}

/// The base's response to a forcing: attitude, CM position and CM velocity
/// per line, propagated along the recorded joints `q` from a zero initial
/// state with puck drag `drag` acting on the response's own motion, the
/// link-0 vectors turned into the Table frame with the recorded attitude
/// `theta_ref`. The same step as the audit's propagation (the forces from
/// the state at the start of each step), so the responses add up with its
/// own.
pub fn response(
    model: &Model,
    drag: f64,
    t: &[f64],
    q: &[Vec<f64>],
    theta_ref: &[f64],
    f: &Forcing,
) -> (Vec<f64>, Vec<Vec2>, Vec<Vec2>) {
    let n = q.len();
    let len = t.len();
    let mut ws = Workspace::new();
    let m_total = model.total_mass();
    let (mut th, mut l, mut r, mut v) = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
    let (mut out_th, mut out_r, mut out_v) = (vec![th], vec![r], vec![v]);
    let mut qm = [0.0; MAX_JOINTS];
    let mut rates = [0.0; MAX_BODIES];
    for i in 1..len {
        let dt = t[i] - t[i - 1];
        for k in 0..n {
            qm[k] = 0.5 * (q[k][i] + q[k][i - 1]);
        }
        ws.set_configuration(model, &qm[..n]);
        let a_th = ws.h_rot(0, 0);
        let rot = theta_ref[i - 1];
        let mut f_ext = f.force[i - 1];
        let mut n_ext = f.torque[i - 1];
        if drag != 0.0 && dt > 0.0 {
            rates[0] = l / a_th;
            ws.set_rates(model, &rates[..=n]);
            let mut g = model.zero_force();
            for pk in model.pucks() {
                let vp = v + rotate(rot, ws.velocity(model, pk));
                ws.add_point_force(model, pk, rotate(-rot, -drag * vp), &mut g);
            }
            f_ext += rotate(rot, Vec2::new(g.v[0], g.v[1]));
            n_ext += g.v[2];
        }
        th += l * dt / a_th;
        l += n_ext * dt;
        let v_new = v + f_ext / m_total * dt;
        r += 0.5 * (v + v_new) * dt;
        v = v_new;
        out_th.push(th);
        out_r.push(r);
        out_v.push(v);
    }
    (out_th, out_r, out_v)
}

/// The system CM's velocity (Table frame) per line as the model with the
/// external forces `ext` and the forcing Σ coef_j forcings_j implies it:
/// [`crate::momentum::cm_velocity`] with the forcing's response added to
/// the propagation before the run's initial state is fitted to the camera
/// (base friction left out). `None` when the camera saw too little.
pub fn cm_velocity(
    model: &Model,
    ext: &ExternalModel,
    p: &BasePath,
    forcings: &[Forcing],
    coef: &[f64],
) -> Option<Vec<Vec2>> {
    let len = p.t.len();
    crate::momentum::cm_velocity_with(model, ext, p, &|q, theta_ref| {
        if forcings.is_empty() {
            return None;
        }
        let mut sum = Forcing {
            force: vec![Vec2::zeros(); len],
            torque: vec![0.0; len],
        };
        for (f, c) in forcings.iter().zip(coef) {
            for i in 0..len {
                sum.force[i] += *c * f.force[i];
                sum.torque[i] += *c * f.torque[i];
            }
        }
        Some(response(model, ext.drag, &p.t, q, theta_ref, &sum))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Assembly;
    use crate::momentum::{ExternalModel, R, origin_offsets, propagate};

    /// A maneuver of the nominal vehicle: both joints swinging, the base
    /// turning, irregular time steps.
    fn maneuver() -> (Model, Vec<f64>, Vec<Vec<f64>>, Vec<f64>) {
        let p = crate::params::Params::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/params/abv.toml"
        )))
        .expect("params");
        let model = Model::new(&p, &Assembly::default()).expect("model");
        let t: Vec<f64> = (0..400)
            .map(|i| 0.01 * i as f64 + 0.002 * ((i * 7) % 5) as f64)
            .collect();
        let q = vec![
            t.iter().map(|&x| 1.2 * (0.8 * x).sin()).collect(),
            t.iter().map(|&x| -0.9 * (1.1 * x).cos()).collect(),
        ];
        let theta: Vec<f64> = t.iter().map(|&x| 0.3 + 0.4 * (0.5 * x).sin()).collect();
        (model, t, q, theta)
    }

    /// Two implementations of the same propagation agree: a uniform
    /// in-plane gravity g is a force M g at the system CM with no torque
    /// about it, so the forcing's response equals the audit's propagation
    /// with that tilt (zero initial state, joints' velocities left out),
    /// with and without drag on the response's own motion.
    #[test]
    fn a_forcing_of_m_g_at_the_cm_is_the_tilt() {
        let (model, t, q, theta) = maneuver();
        let g = Vec2::new(0.013, -0.021);
        let m = model.total_mass();
        let f = Forcing {
            force: vec![m * g; t.len()],
            torque: vec![0.0; t.len()],
        };
        for drag in [0.0, 1.5] {
            let ext = ExternalModel {
                drag,
                tilt: g,
                thrust_scale: 0.0,
                ..Default::default()
            };
            let thrust = vec![0.0; t.len()];
            let zero = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
            let a = propagate(&model, &ext, &t, &q, &thrust, &theta, zero, false);
            let (th, r, v) = response(&model, drag, &t, &q, &theta, &f);
            for i in 0..t.len() {
                assert!(
                    (a.theta[i] - th[i]).abs() < 1e-12,
                    "θ at line {i}: {} vs {}",
                    a.theta[i],
                    th[i]
                );
                assert!((a.cm[i] - r[i]).norm() < 1e-12, "r at line {i}");
                assert!((a.v[i] - v[i]).norm() < 1e-12, "v at line {i}");
            }
            // The response is not trivially zero.
            assert!(r.last().unwrap().norm() > 1e-3);
        }
    }

    /// With no forcing, the CM velocity is the audit's own
    /// ([`crate::momentum::cm_velocity`]), line for line.
    #[test]
    fn with_no_forcing_the_cm_velocity_is_the_audits() {
        let (model, t, q, theta) = maneuver();
        let n = t.len();
        // A camera that sees the propagated motion of a drifting base.
        let ext = ExternalModel {
            drag: 0.8,
            tilt: Vec2::new(0.004, -0.002),
            ..Default::default()
        };
        let zero = (0.2, 0.01, Vec2::new(0.9, 0.6), Vec2::new(0.002, -0.001));
        let truth = propagate(&model, &ext, &t, &q, &vec![0.0; n], &theta, zero, true);
        let offs = origin_offsets(&model, &q);
        let p = BasePath {
            name: "run".into(),
            t: t.clone(),
            q: q.clone(),
            pose: [
                (0..n).map(|i| truth.cm[i].x + R(truth.theta[i], offs[i]).x).collect(),
                (0..n).map(|i| truth.cm[i].y + R(truth.theta[i], offs[i]).y).collect(),
                truth.theta.clone(),
            ],
            thrust: vec![0.0; n],
            free: vec![true; n],
        };
        let a = crate::momentum::cm_velocity(&model, &ext, &p).expect("velocity");
        let b = cm_velocity(&model, &ext, &p, &[], &[]).expect("velocity");
        assert_eq!(a, b);
    }

    /// Linearity in the forcing: the response to a sum of forcings is the
    /// sum of the responses (the drag couples the response only to itself).
    #[test]
    fn responses_add_up() {
        let (model, t, q, theta) = maneuver();
        let n = t.len();
        let a = Forcing {
            force: (0..n)
                .map(|i| Vec2::new(0.02 * (i as f64 * 0.01).cos(), 0.01))
                .collect(),
            torque: vec![0.003; n],
        };
        let b = Forcing {
            force: vec![Vec2::new(-0.01, 0.03); n],
            torque: (0..n).map(|i| -0.002 * (i as f64 * 0.02).sin()).collect(),
        };
        let sum = Forcing {
            force: a.force.iter().zip(&b.force).map(|(x, y)| x + y).collect(),
            torque: a.torque.iter().zip(&b.torque).map(|(x, y)| x + y).collect(),
        };
        let (ra, rb, rs) = (
            response(&model, 2.0, &t, &q, &theta, &a),
            response(&model, 2.0, &t, &q, &theta, &b),
            response(&model, 2.0, &t, &q, &theta, &sum),
        );
        for i in 0..n {
            assert!((ra.0[i] + rb.0[i] - rs.0[i]).abs() < 1e-12);
            assert!((ra.1[i] + rb.1[i] - rs.1[i]).norm() < 1e-12);
        }
    }
}
