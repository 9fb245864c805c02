//! The per-line quantities the rows integrate: the model evaluated at every
//! line of a run (momentum, ∂T/∂q, the thrusters' and the drag's
//! generalized forces, the IMU point's motion, the camera's CM), computed
//! once per build and shared by every row.

use crate::math::{Vec2, perp, rotate};
use crate::model::{BodyPoint, MAX_BODIES, MAX_JOINTS, Model, Workspace};

use super::{RowForm, RunSignals};

/// What the rows read at each line. With `columns` false (the numerical
/// columns' rebuilds need only the measurements), the quantities only a
/// candidate's column or a row's scale reads are left at zero.
pub(super) struct Samples {
    /// Vision attitude, filled across dropouts.
    pub theta: Vec<f64>,
    /// The line has every reading the rows need.
    pub ok: Vec<bool>,
    /// Generalized momentum of the rotational coordinates.
    pub p: Vec<[f64; MAX_BODIES]>,
    /// ∂T/∂q.
    pub kg: Vec<[f64; MAX_BODIES]>,
    /// ∂(∂T/∂q)/∂θ̇ (columns only).
    pub kgs: Vec<[f64; MAX_BODIES]>,
    /// H_m0 (columns only).
    pub h0: Vec<[f64; MAX_BODIES]>,
    /// Σ_k |H_mk u̇_k|: the momentum's parts (a row's scale only).
    pub p_abs: Vec<[f64; MAX_BODIES]>,
    /// Absolute angular velocity of each body (columns only).
    pub omega: Vec<[f64; MAX_BODIES]>,
    /// The thrusters' generalized force on the rotational coordinates.
    pub q_thr: Vec<[f64; MAX_BODIES]>,
    /// The thrusters' force, Table frame.
    pub f_thr: Vec<Vec2>,
    /// Puck drag with c = 1, generalized force (columns only).
    pub q_drag: Vec<[f64; MAX_BODIES]>,
    /// Puck drag with c = 1, force in the Table frame (columns only).
    pub f_drag: Vec<Vec2>,
    /// The IMU point's velocity relative to the CM, Table frame.
    pub rho_dot_imu: Vec<Vec2>,
    /// perp(ρ_IMU), Table frame (columns only).
    pub perp_rho_imu: Vec<Vec2>,
    /// The accelerometer's specific force, Table frame.
    pub spec_force: Vec<Vec2>,
    /// The system CM from the camera's base pose (NaN in dropouts).
    pub cm_vis: Vec<Vec2>,
}

impl Samples {
    /// Evaluate the model at every line of `s`.
    pub fn new(model: &Model, thrusters: &[u32], s: &RunSignals, form: &RowForm, columns: bool) -> Samples {
        let n = s.q.len();
        let nb = n + 1;
        let len = s.t.len();
        let n_thr = thrusters.len().max(1) as f64;
        let pucks: Vec<BodyPoint> = model.pucks().to_vec();
        let imu = model.imu();
        // Attitude for rotating link-0 vectors into the Table frame: vision,
        // filled across dropouts.
        let (theta, _) = crate::integrate::fill_gaps(&s.base[2]);
        let mut out = Samples {
            ok: vec![false; len],
            p: vec![[0.0; MAX_BODIES]; len],
            kg: vec![[0.0; MAX_BODIES]; len],
            kgs: vec![[0.0; MAX_BODIES]; len],
            h0: vec![[0.0; MAX_BODIES]; len],
            p_abs: vec![[0.0; MAX_BODIES]; len],
            omega: vec![[0.0; MAX_BODIES]; len],
            q_thr: vec![[0.0; MAX_BODIES]; len],
            f_thr: vec![Vec2::zeros(); len],
            q_drag: vec![[0.0; MAX_BODIES]; len],
            f_drag: vec![Vec2::zeros(); len],
            rho_dot_imu: vec![Vec2::zeros(); len],
            perp_rho_imu: vec![Vec2::zeros(); len],
            spec_force: vec![Vec2::zeros(); len],
            cm_vis: camera_cm(model, s),
            theta,
        };
        // The CM velocity for the drag's signature (columns only).
        let drift = if columns {
            Some(DriftLine::new(model, thrusters, s, &out.theta, &out.cm_vis))
        } else {
            None
        };
        let mut ws = Workspace::new();
        let mut qq = [0.0; MAX_JOINTS];
        let mut rates = [0.0; MAX_BODIES];
        for i in 0..len {
            rates[0] = s.gyro[i];
            for k in 0..n {
                qq[k] = s.q[k][i];
                rates[k + 1] = s.qd[k][i];
            }
            // A line with an unknown reading (a glitch taken out as NaN,
            // `recording::glitch`) is left out with every window over it.
            let readings =
                s.accel[0][i].is_finite() && s.accel[1][i].is_finite() && s.current.iter().all(|c| c[i].is_finite());
            if !(rates[..nb].iter().all(|v| v.is_finite())
                && qq[..n].iter().all(|v| v.is_finite())
                && out.theta[i].is_finite()
                && readings)
            {
                continue;
            }
            out.ok[i] = true;
            ws.update(model, &qq[..n], &rates[..nb]);
            out.p[i] = ws.generalized_momentum();
            out.kg[i] = ws.kinetic_gradient();
            let th = out.theta[i];
            // Thrusters (known input).
            if s.thrust[i] != 0.0 && !thrusters.is_empty() {
                let mut g = model.zero_force();
                ws.add_thrusters(model, thrusters, s.thrust[i] / n_thr, &mut g);
                for m in 0..nb {
                    out.q_thr[i][m] = g.v[m + 2];
                }
                out.f_thr[i] = rotate(th, Vec2::new(g.v[0], g.v[1]));
            }
            out.rho_dot_imu[i] = rotate(th, ws.velocity(model, &imu));
            out.spec_force[i] = rotate(th, Vec2::new(s.accel[0][i], s.accel[1][i]));
            let Some(drift) = &drift else { continue };
            out.kgs[i] = ws.kinetic_gradient_rate_sensitivity();
            for m in 0..nb {
                out.h0[i][m] = ws.h_rot(m, 0);
                out.p_abs[i][m] = (0..nb).map(|k| (ws.h_rot(m, k) * rates[k]).abs()).sum();
            }
            out.omega[i][..nb].copy_from_slice(ws.omega());
            // Puck drag with c = 1: F_p = −v_p at each puck.
            let mut g = model.zero_force();
            let mut ft = Vec2::zeros();
            let vc = match (&s.v_cm, form.model_cm_velocity) {
                (Some(v), true) => v[i],
                _ => drift.v + drift.v_thrust[i],
            };
            for pk in &pucks {
                let v = vc + rotate(th, ws.velocity(model, pk));
                ft -= v;
                ws.add_point_force(model, pk, rotate(-th, -v), &mut g);
            }
            for m in 0..nb {
                out.q_drag[i][m] = g.v[m + 2];
            }
            out.f_drag[i] = ft;
            out.perp_rho_imu[i] = rotate(th, perp(ws.position(model, &imu)));
        }
        out
    }
}

/// The system CM from the camera's base pose at every line (NaN where the
/// pose is missing).
fn camera_cm(model: &Model, s: &RunSignals) -> Vec<Vec2> {
    let n = s.q.len();
    let origin = model.base_origin();
    let mut ws = Workspace::new();
    let mut qq = [0.0; MAX_JOINTS];
    let mut cm = vec![Vec2::new(f64::NAN, f64::NAN); s.t.len()];
    for (i, c) in cm.iter_mut().enumerate() {
        for k in 0..n {
            qq[k] = s.q[k][i];
        }
        ws.set_configuration(model, &qq[..n]);
        if s.base[0][i].is_finite() && s.base[1][i].is_finite() && s.base[2][i].is_finite() {
            let r = rotate(s.base[2][i], ws.position(model, &origin));
            *c = Vec2::new(s.base[0][i] - r.x, s.base[1][i] - r.y);
        }
    }
    cm
}

/// The CM's free drift as one straight line through the camera's CM, with
/// the thrust's own (known) contribution to the CM's velocity and position
/// taken out first: the CM velocity of the drag's approximate form.
struct DriftLine {
    /// The line's velocity.
    v: Vec2,
    /// The thrust's contribution to the CM velocity per line.
    v_thrust: Vec<Vec2>,
}

impl DriftLine {
    fn new(model: &Model, thrusters: &[u32], s: &RunSignals, theta: &[f64], cm_vis: &[Vec2]) -> DriftLine {
        let n = s.q.len();
        let len = s.t.len();
        let m_total = model.total_mass();
        let n_thr = thrusters.len().max(1) as f64;
        let mut vthr_pre = vec![Vec2::zeros(); len];
        let mut dthr_pre = vec![Vec2::zeros(); len];
        if !thrusters.is_empty() {
            let mut ws = Workspace::new();
            let mut qq = [0.0; MAX_JOINTS];
            let mut f_pre = vec![Vec2::zeros(); len];
            for i in 0..len {
                if s.thrust[i] != 0.0 && theta[i].is_finite() && (0..n).all(|k| s.q[k][i].is_finite()) {
                    for k in 0..n {
                        qq[k] = s.q[k][i];
                    }
                    ws.set_configuration(model, &qq[..n]);
                    let mut g = model.zero_force();
                    ws.add_thrusters(model, thrusters, s.thrust[i] / n_thr, &mut g);
                    f_pre[i] = rotate(theta[i], Vec2::new(g.v[0], g.v[1])) / m_total;
                }
            }
            for i in 0..len.saturating_sub(1) {
                let dt = s.t[i + 1] - s.t[i];
                vthr_pre[i + 1] = vthr_pre[i] + 0.5 * (f_pre[i] + f_pre[i + 1]) * dt;
                dthr_pre[i + 1] = dthr_pre[i] + 0.5 * (vthr_pre[i] + vthr_pre[i + 1]) * dt;
            }
        }
        let pts: Vec<(f64, Vec2)> = (0..len)
            .filter(|&i| cm_vis[i].x.is_finite())
            .map(|i| (s.t[i], cm_vis[i] - dthr_pre[i]))
            .collect();
        let v = if pts.len() > 2 {
            let nn = pts.len() as f64;
            let mt = pts.iter().map(|p| p.0).sum::<f64>() / nn;
            let mv: Vec2 = pts.iter().map(|p| p.1).sum::<Vec2>() / nn;
            let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
            pts.iter().map(|p| (p.1 - mv) * (p.0 - mt)).sum::<Vec2>() / stt.max(1e-12)
        } else {
            Vec2::zeros()
        };
        DriftLine { v, v_thrust: vthr_pre }
    }
}
