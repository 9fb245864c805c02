//! The exact propagation of the base along a recorded joint path: angular
//! momentum about the system CM and the CM's velocity, integrated line by
//! line with the external forces of an [`ExternalModel`].

use super::{BasePath, ExternalModel, R, Span, held_joints, origin_offsets};
use crate::math::{Vec2, rotate};
use crate::model::{MAX_BODIES, MAX_JOINTS, Model, Workspace};
use crate::stats::linfit::{difference_noise, lstsq};

/// The base's response along a path: rotation and CM position per line.
#[derive(Debug, Clone)]
pub(crate) struct Response {
    pub(crate) theta: Vec<f64>,
    pub(crate) cm: Vec<Vec2>,
    pub(crate) v: Vec<Vec2>,
}

/// A span's responses: the path and known forces from rest, and the
/// responses to a unit initial angular momentum and to a unit initial CM
/// velocity along x and y (the joints' velocities left out of those).
pub(crate) struct Responses {
    pub(crate) forced: Response,
    pub(crate) l: Response,
    pub(crate) vx: Response,
    pub(crate) vy: Response,
}

impl Responses {
    /// The four responses along the joint path `q` at times `t`.
    pub(crate) fn of(
        model: &Model,
        ext: &ExternalModel,
        t: &[f64],
        q: &[Vec<f64>],
        thrust: &[f64],
        theta_ref: &[f64],
    ) -> Responses {
        let zero = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
        let unit = |l: f64, v: Vec2| propagate(model, ext, t, q, thrust, theta_ref, (0.0, l, Vec2::zeros(), v), false);
        Responses {
            forced: propagate(model, ext, t, q, thrust, theta_ref, zero, true),
            l: unit(1.0, Vec2::zeros()),
            vx: unit(0.0, Vec2::new(1.0, 0.0)),
            vy: unit(0.0, Vec2::new(0.0, 1.0)),
        }
    }
}

/// Propagate the base along the span's joint path from the initial state
/// (θ, L, r_cm, v_cm), with the external model's forces. `path` false
/// leaves the joints' velocities out. The system is linear in the initial
/// state, the joint velocities and the forcing (tilt, thrust), so
/// responses to each add up; [`ExternalModel::homogeneous`] has no forcing.
#[allow(clippy::too_many_arguments)]
pub(crate) fn propagate(
    model: &Model,
    ext: &ExternalModel,
    t: &[f64],
    q: &[Vec<f64>],
    thrust: &[f64],
    theta_ref: &[f64],
    init: (f64, f64, Vec2, Vec2),
    path: bool,
) -> Response {
    let n = q.len();
    let len = t.len();
    let mut ws = Workspace::new();
    let m_total = model.total_mass();
    let (mut th, mut l, mut r, mut v) = init;
    let mut out = Response {
        theta: Vec::with_capacity(len),
        cm: Vec::with_capacity(len),
        v: Vec::with_capacity(len),
    };
    out.theta.push(th);
    out.cm.push(r);
    out.v.push(v);
    let mut qm = [0.0; MAX_JOINTS];
    let mut rates = [0.0; MAX_BODIES];
    let n_thr = ext.thrusters.len().max(1) as f64;
    for i in 1..len {
        let dt = t[i] - t[i - 1];
        for k in 0..n {
            qm[k] = 0.5 * (q[k][i] + q[k][i - 1]);
        }
        ws.set_configuration(model, &qm[..n]);
        let a_th = ws.h_rot(0, 0);
        // Path term: −Σ H_θk dq_k, exact in the increments.
        let mut dpath = 0.0;
        for k in 0..n {
            let dq = q[k][i] - q[k][i - 1];
            if path {
                dpath -= ws.h_rot(0, k + 1) * dq;
            }
            rates[k + 1] = if path && dt > 0.0 { dq / dt } else { 0.0 };
        }
        // External forces on the base, from the state at the start of the
        // step; link-0 vectors turn into the Table frame with the recorded
        // attitude, so that the response stays linear in the initial state.
        let mut f_ext = m_total * ext.tilt;
        let mut n_ext = 0.0;
        let thr_rot = theta_ref[i - 1];
        if thrust[i - 1] != 0.0 && !ext.thrusters.is_empty() && ext.thrust_scale != 0.0 {
            let mut g = model.zero_force();
            ws.add_thrusters(model, &ext.thrusters, ext.thrust_scale * thrust[i - 1] / n_thr, &mut g);
            f_ext += rotate(thr_rot, Vec2::new(g.v[0], g.v[1]));
            n_ext += g.v[2];
        }
        if ext.drag != 0.0 && dt > 0.0 {
            rates[0] = (l + dpath / dt) / a_th;
            ws.set_rates(model, &rates[..=n]);
            let mut g = model.zero_force();
            for pk in model.pucks() {
                let vp = v + rotate(thr_rot, ws.velocity(model, pk));
                ws.add_point_force(model, pk, rotate(-thr_rot, -ext.drag * vp), &mut g);
            }
            f_ext += rotate(thr_rot, Vec2::new(g.v[0], g.v[1]));
            n_ext += g.v[2];
        }
        if ext.base_friction != (0.0, 0.0) && dt > 0.0 {
            // The CM's own velocity and the base's rate at the start of the
            // step: linear in the state, as the propagation must be.
            f_ext -= ext.base_friction.0 * v;
            n_ext -= ext.base_friction.1 * (l + dpath / dt) / a_th;
        }
        let dth = (l * dt + dpath) / a_th;
        th += dth;
        l += n_ext * dt;
        let v_new = v + f_ext / m_total * dt;
        r += 0.5 * (v + v_new) * dt;
        v = v_new;
        out.theta.push(th);
        out.cm.push(r);
        out.v.push(v);
    }
    out
}

/// The system CM's velocity (Table frame) at every line of a run, as the
/// model with the external forces `ext` implies it: the base propagated
/// along the recorded joints, with the run's initial attitude, angular
/// momentum, CM position and velocity fitted to every camera reading.
/// This is the state the drag's regressors need: with drag the CM's
/// velocity changes during the swing, so no single drift velocity per run
/// is right. `None` when the camera saw too little.
pub fn cm_velocity(model: &Model, ext: &ExternalModel, p: &BasePath) -> Option<Vec<Vec2>> {
    cm_velocity_with(model, ext, p, &|_, _| None)
}

/// The response a caller adds to the forced propagation before the run's
/// initial state is fitted: (θ, CM, CM velocity) per line, from the held
/// joints and the attitude reference (`None`: nothing added).
pub type Added<'a> = &'a dyn Fn(&[Vec<f64>], &[f64]) -> Option<(Vec<f64>, Vec<Vec2>, Vec<Vec2>)>;

/// [`cm_velocity`] with `added` put into the forced propagation (a
/// forcing outside `ext`, such as a characterised force of the diagnosis).
pub fn cm_velocity_with(model: &Model, ext: &ExternalModel, p: &BasePath, added: Added) -> Option<Vec<Vec2>> {
    let len = p.t.len();
    let span = Span {
        start: 0,
        end: len,
        motion_start: 0,
        motion_end: len,
    };
    let q = held_joints(p, &span);
    if q.iter().any(|v| v.iter().any(|x| !x.is_finite())) {
        return None;
    }
    let theta_ref = crate::integrate::fill_gaps(&p.pose[2]).0;
    if theta_ref.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let t = &p.t;
    let zero = (0.0, 0.0, Vec2::zeros(), Vec2::zeros());
    let mut forced = propagate(model, ext, t, &q, &p.thrust, &theta_ref, zero, true);
    if let Some((th, r, v)) = added(&q, &theta_ref) {
        for i in 0..len {
            forced.theta[i] += th[i];
            forced.cm[i] += r[i];
            forced.v[i] += v[i];
        }
    }
    let hom = ext.homogeneous();
    let unit = |l: f64, v: Vec2| {
        propagate(
            model,
            &hom,
            t,
            &q,
            &p.thrust,
            &theta_ref,
            (0.0, l, Vec2::zeros(), v),
            false,
        )
    };
    let (rl, rx, ry) = (
        unit(1.0, Vec2::zeros()),
        unit(0.0, Vec2::new(1.0, 0.0)),
        unit(0.0, Vec2::new(0.0, 1.0)),
    );
    let offs = origin_offsets(model, &q);
    // Unknowns θ0, L0, r0x, r0y, v0x, v0y; the ratios are the model's (1).
    let nt = difference_noise(&p.pose[2]).max(1e-7);
    let np = (0.5 * (difference_noise(&p.pose[0]) + difference_noise(&p.pose[1]))).max(1e-7);
    let (mut xs, mut ys, mut brk) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..len {
        if !p.pose[2][i].is_finite() {
            continue;
        }
        xs.push(vec![
            1.0 / nt,
            rl.theta[i] / nt,
            0.0,
            0.0,
            rx.theta[i] / nt,
            ry.theta[i] / nt,
        ]);
        ys.push((p.pose[2][i] - forced.theta[i]) / nt);
        brk.push(xs.len() == 1);
        for c in 0..2 {
            if !p.pose[c][i].is_finite() {
                continue;
            }
            let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
            let mut x = vec![0.0; 6];
            x[1] = comp(rl.cm[i]) / np;
            x[2 + c] = 1.0 / np;
            x[4] = comp(rx.cm[i]) / np;
            x[5] = comp(ry.cm[i]) / np;
            xs.push(x);
            ys.push((p.pose[c][i] - comp(forced.cm[i]) - comp(R(p.pose[2][i], offs[i]))) / np);
            brk.push(true);
        }
    }
    let fit = lstsq(&xs, &ys, &brk)?;
    let b = &fit.beta;
    Some(
        (0..len)
            .map(|i| forced.v[i] + b[1] * rl.v[i] + b[4] * rx.v[i] + b[5] * ry.v[i])
            .collect(),
    )
}
