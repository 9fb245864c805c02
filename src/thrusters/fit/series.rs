//! One run's controlled phase as the model needs it: the lab's allocation
//! of each line's command to the eight valves (done once), the system CM at
//! the fresh PhaseSpace stamps, and, for a valve decay m and a delay d, the
//! design of the multiple-shooting fit ([`design`]): every parameter's
//! doubly integrated acceleration at the stamps, with each segment's own
//! initial position and velocity projected out.

use super::super::allocation::{Layout, MAX_THRUSTERS};
use super::super::measure::{controlled_phase, system_cm};
use super::super::pwm::{Period, Valves};
use crate::math::{Vec2, rotate, unwrap_angles};
use crate::model::{MAX_JOINTS, Model};
use crate::recording::Recording;

/// Slope parameters per day: (gx, gy, gxx, gxy, gyx, gyy) of `table_slope`,
/// the linear part about the day's reference point.
pub const N_SLOPE: usize = 6;
/// Most local parameters of one run: its thrusters and its day's slope.
pub const NP: usize = MAX_THRUSTERS + N_SLOPE;
/// Shortest controlled phase the model is fitted to (s): six segments.
pub const MIN_PHASE_S: f64 = 30.0;
/// Largest delay tried (s): the samples start that far into the phase so
/// that every delay is judged on the same samples.
pub const MAX_DELAY_S: f64 = 0.6;
/// Smallest delay tried (s): the lab logs a command one line after it
/// computes it, so the pose may lead the logged command by a line.
pub const MIN_DELAY_S: f64 = -0.1;

/// One run's phase, ready for designs.
#[derive(Debug, Clone)]
pub struct RunSeries {
    /// Run name.
    pub name: String,
    /// The day its table slope belongs to.
    pub day: String,
    /// Total mass (kg).
    pub mass: f64,
    /// Line times of the phase, and the time of the line after its last
    /// (the last command is held until then).
    pub t_line: Vec<f64>,
    /// Attitude on each line (rad, unwrapped): the mixer's rotation.
    pub theta: Vec<f64>,
    /// The allocation's duty cycles on each line.
    pub duty: Vec<[f64; MAX_THRUSTERS]>,
    /// Lines whose command the thrusters cannot meet (saturated).
    pub saturated: usize,
    /// The camera's lag behind the encoders used for the system CM (s).
    pub camera_lag: f64,
    /// Poses left out as position-system glitches.
    pub glitches: usize,
    /// Fresh stamps used (s).
    pub s: Vec<f64>,
    /// System CM at those stamps, Table frame (m).
    pub cm: [Vec<f64>; 2],
    /// The attitude channel at the same stamps ([`super::attitude`]).
    pub att: Vec<AttSample>,
    /// The vehicle file's base inertia (kg m²), in every `h00` of `att`.
    pub i0: f64,
    /// Joints of the model.
    pub nq: usize,
}

/// The base's rotation at one fresh stamp, as the attitude channel needs it.
#[derive(Debug, Clone, Copy)]
pub struct AttSample {
    /// PhaseSpace's attitude (rad, unwrapped).
    pub theta: f64,
    /// H⁺ of the base's rotation with itself at the lagged joints (kg m²).
    pub h00: f64,
    /// H⁺ of the base's rotation with each joint (kg m²).
    pub h0q: [f64; MAX_JOINTS],
    /// The lagged joint angles (rad).
    pub q: [f64; MAX_JOINTS],
    /// Each thruster's torque about the system CM per newton of its force
    /// (m): its moment arm about the base CG plus the base CG's offset from
    /// the system CM crossed with its direction.
    pub arm: [f64; MAX_THRUSTERS],
}

/// The day of a run, for the table slope it shares: the date of a SPOT
/// session folder (`ExperimentData_RED_2023_3_26_11_7` → `2023_3_26`)
/// found in its path, else the folder that holds it.
pub fn day_of(source: &std::path::Path) -> String {
    for c in source.components().rev() {
        let s = c.as_os_str().to_string_lossy();
        if let Some(rest) = s.strip_prefix("ExperimentData_") {
            let parts: Vec<&str> = rest.split('_').collect();
            if parts.len() >= 4 && parts[1..4].iter().all(|p| p.parse::<u32>().is_ok()) {
                return parts[1..4].join("_");
            }
        }
    }
    source
        .parent()
        .and_then(|p| p.file_name())
        .map_or_else(|| "the folder".into(), |n| n.to_string_lossy().to_string())
}

/// The run's controlled phase for the model, or why it cannot be used.
/// `camera_lag`: how long the pose trails the encoders (s); the joint
/// angles are taken that long before each stamp for the system CM.
pub fn prepare(
    model: &Model,
    rec: &Recording,
    layout: &Layout,
    max_zero_gap: f64,
    camera_lag: f64,
) -> Result<RunSeries, String> {
    let w = rec.wrench.as_ref().ok_or("the log records no base wrench")?;
    let (first, last) = controlled_phase(w, &rec.t, max_zero_gap).ok_or("no line commands a thruster force")?;
    let cm0 = system_cm(model, rec);
    let theta = unwrap_angles(&rec.theta);
    let first = (first..=last)
        .find(|&i| cm0[0][i].is_finite())
        .ok_or("no fresh pose with known joint angles in the controlled phase")?;
    let duration = rec.t[last] - rec.t[first];
    if duration.is_nan() || duration < MIN_PHASE_S {
        return Err(format!(
            "the controlled phase lasts {duration:.1} s; the thrust model needs {MIN_PHASE_S} s (six segments of its multiple shooting)"
        ));
    }
    let end = (last + 1).min(rec.len() - 1);
    let mut t_line: Vec<f64> = rec.t[first..=end].to_vec();
    if end == last {
        t_line.push(rec.t[last] + 0.05);
    }
    for k in 1..t_line.len() {
        if t_line[k].is_nan() || t_line[k] < t_line[k - 1] {
            t_line[k] = t_line[k - 1];
        }
    }
    let mut duty = Vec::with_capacity(last - first + 1);
    let mut saturated = 0;
    for i in first..=last {
        let f = |v: f64| if v.is_finite() { v } else { 0.0 };
        let th = if theta[i].is_finite() { theta[i] } else { 0.0 };
        let fb = rotate(-th, Vec2::new(f(w.fx[i]), f(w.fy[i])));
        let a = layout.allocate([fb.x, fb.y, f(w.tz[i])]);
        saturated += a.saturated as usize;
        duty.push(a.duty);
    }
    let t0 = rec.t[first] + MAX_DELAY_S;
    let lines: Vec<usize> = {
        let mut last_s = f64::NEG_INFINITY;
        (first..=last)
            .filter(|&i| {
                let ok = rec.t[i] >= t0 && cm0[0][i].is_finite() && cm0[1][i].is_finite() && rec.t[i] > last_s;
                if ok {
                    last_s = rec.t[i];
                }
                ok
            })
            .collect()
    };
    if lines.len() < 100 {
        return Err(format!("only {} fresh poses in the controlled phase", lines.len()));
    }
    let s_all: Vec<f64> = lines.iter().map(|&i| rec.t[i]).collect();
    let (cm, att_all) = lagged_states(model, rec, layout, &lines, camera_lag);
    let keep = glitch_free(&s_all, &cm);
    let glitches = keep.iter().filter(|k| !**k).count();
    let pick = |v: &[f64]| -> Vec<f64> { v.iter().zip(&keep).filter(|(_, k)| **k).map(|(x, _)| *x).collect() };
    let s = pick(&s_all);
    let xy = [pick(&cm[0]), pick(&cm[1])];
    let att: Vec<AttSample> = att_all
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(a, _)| *a)
        .collect();
    Ok(RunSeries {
        name: rec.name.clone(),
        day: day_of(&rec.source),
        mass: model.total_mass(),
        t_line,
        theta: (first..=last)
            .map(|i| if theta[i].is_finite() { theta[i] } else { 0.0 })
            .collect(),
        duty,
        saturated,
        camera_lag,
        glitches,
        s,
        cm: xy,
        att,
        i0: model.inertia(0),
        nq: model.free_joints().len(),
    })
}

/// The camera lag assumed before a run's own delay is known (s): the
/// middle of SPOT's 0.25-0.40 s (issue 19).
pub const FIRST_CAMERA_LAG: f64 = 0.3;

/// The system CM at the stamps of `lines`, with the joint angles (held
/// where NaN) interpolated `lag` s before each stamp, and the attitude
/// channel's quantities at the same joints.
fn lagged_states(
    model: &Model,
    rec: &Recording,
    layout: &Layout,
    lines: &[usize],
    lag: f64,
) -> ([Vec<f64>; 2], Vec<AttSample>) {
    let free = model.free_joints().to_vec();
    let q = super::super::measure::held_joints_of(rec, &free);
    let theta = unwrap_angles(&rec.theta);
    let origin = model.base_origin();
    let base_cm = model.body_cm(0);
    let mut ws = crate::model::Workspace::new();
    let mut qq = [0.0; MAX_JOINTS];
    let mut out = [Vec::with_capacity(lines.len()), Vec::with_capacity(lines.len())];
    let mut att = Vec::with_capacity(lines.len());
    let mut k = 0usize;
    for &i in lines {
        let tq = rec.t[i] - lag;
        while k + 1 < rec.len() && rec.t[k + 1] <= tq {
            k += 1;
        }
        let k1 = (k + 1).min(rec.len() - 1);
        let w = if rec.t[k1] > rec.t[k] {
            ((tq - rec.t[k]) / (rec.t[k1] - rec.t[k])).clamp(0.0, 1.0)
        } else {
            0.0
        };
        for (j, v) in q.iter().enumerate() {
            let (a, b) = (v[k], v[k1]);
            qq[j] = if a.is_finite() && b.is_finite() {
                a + w * (b - a)
            } else {
                v[i]
            };
        }
        ws.set_configuration(model, &qq[..free.len()]);
        let rho = rotate(theta[i], ws.position(model, &origin));
        out[0].push(rec.base_x[i] - rho.x);
        out[1].push(rec.base_y[i] - rho.y);
        let cg = ws.position(model, &base_cm);
        let mut a = AttSample {
            theta: theta[i],
            h00: ws.h_rot(0, 0),
            h0q: [0.0; MAX_JOINTS],
            q: qq,
            arm: [0.0; MAX_THRUSTERS],
        };
        for j in 0..free.len() {
            a.h0q[j] = ws.h_rot(0, j + 1);
        }
        for t in 0..layout.len() {
            a.arm[t] = layout.arm[t] + crate::math::cross(cg, layout.direction[t]);
        }
        att.push(a);
    }
    (out, att)
}

/// Poses more than [`GLITCH_SIGMAS`] robust σ from the quadratic through
/// their ±0.5 s neighbours (themselves left out): position-system
/// glitches, left out (false).
pub fn glitch_free(s: &[f64], cm: &[Vec<f64>; 2]) -> Vec<bool> {
    let n = s.len();
    let mut res = vec![[f64::NAN; 2]; n];
    let mut lo = 0usize;
    for j in 0..n {
        while s[lo] < s[j] - 0.5 {
            lo += 1;
        }
        let mut hi = j;
        while hi < n && s[hi] <= s[j] + 0.5 {
            hi += 1;
        }
        let idx: Vec<usize> = (lo..hi).filter(|&k| k != j).collect();
        if idx.len() < 6 {
            continue;
        }
        let t: Vec<f64> = idx.iter().map(|&k| s[k]).collect();
        let mut m = [[0.0; 3]; 3];
        let mut b = [[0.0; 3]; 2];
        for (r, &k) in idx.iter().enumerate() {
            let tau = t[r] - s[j];
            let p = [1.0, tau, tau * tau];
            for a in 0..3 {
                for c in 0..3 {
                    m[a][c] += p[a] * p[c];
                }
                for ax in 0..2 {
                    b[ax][a] += p[a] * cm[ax][k];
                }
            }
        }
        if let Some(inv) = crate::stats::normal::invert3(&m) {
            for ax in 0..2 {
                let fit0: f64 = (0..3).map(|c| inv[0][c] * b[ax][c]).sum();
                res[j][ax] = cm[ax][j] - fit0;
            }
        }
    }
    let sig: [f64; 2] = [0, 1].map(|ax| {
        let mut a: Vec<f64> = res.iter().map(|r| r[ax].abs()).filter(|x| x.is_finite()).collect();
        if a.is_empty() {
            return f64::INFINITY;
        }
        (crate::stats::robust::MAD_TO_SIGMA * crate::stats::robust::upper_median_in_place(&mut a)).max(1e-5)
    });
    res.iter()
        .map(|r| (0..2).all(|ax| r[ax].is_nan() || r[ax].abs() <= GLITCH_SIGMAS * sig[ax]))
        .collect()
}

/// How far from its neighbours' quadratic a pose may lie (robust σ).
pub const GLITCH_SIGMAS: f64 = 6.0;

/// Normal equations of a least-squares problem in the local parameters.
#[derive(Debug, Clone, Copy)]
pub struct Normal {
    /// XᵀX.
    pub n: [[f64; NP]; NP],
    /// Xᵀy.
    pub b: [f64; NP],
    /// yᵀy.
    pub c: f64,
    /// Rows.
    pub rows: usize,
}

impl Normal {
    /// Empty.
    pub fn zero() -> Normal {
        Normal {
            n: [[0.0; NP]; NP],
            b: [0.0; NP],
            c: 0.0,
            rows: 0,
        }
    }

    /// Add another's sums.
    pub fn add(&mut self, o: &Normal) {
        for i in 0..NP {
            for j in 0..NP {
                self.n[i][j] += o.n[i][j];
            }
            self.b[i] += o.b[i];
        }
        self.c += o.c;
        self.rows += o.rows;
    }

    /// ‖y − Xθ‖² (local parameters θ).
    pub fn sse(&self, th: &[f64; NP]) -> f64 {
        let mut s = self.c;
        for i in 0..NP {
            s -= 2.0 * th[i] * self.b[i];
            for j in 0..NP {
                s += th[i] * self.n[i][j] * th[j];
            }
        }
        s.max(0.0)
    }
}

/// One window's curvatures (1 s quadratics): twice the quadratic
/// coefficient of the observed CM and of each parameter's column, per axis.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    /// Observed acceleration (m/s²), x and y.
    pub obs: [f64; 2],
    /// Each local parameter's acceleration at unit value, x and y.
    pub col: [[f64; NP]; 2],
}

/// A run's design at one (m, d): normal equations per segment and the 1 s
/// windows' accelerations.
#[derive(Debug, Clone)]
pub struct Design {
    /// Per segment.
    pub segments: Vec<Normal>,
    /// Their sum.
    pub total: Normal,
    /// Curvature windows, centred every 0.5 s.
    pub windows: Vec<Window>,
}

/// Each thruster's mean force over each line's PWM period at unit scale
/// (N), with valve decay (m, n0).
pub fn line_forces(run: &RunSeries, layout: &Layout, decay: Option<(f64, f64)>) -> Vec<[f64; MAX_THRUSTERS]> {
    let mut v = Valves::nominal(0.2);
    v.decay = decay;
    let n = layout.len();
    run.duty
        .iter()
        .map(|d| {
            let p = Period::new(d, n, &v);
            let mut f = [0.0; MAX_THRUSTERS];
            p.pieces(layout, &v, |t0, t1, fk| {
                for i in 0..n {
                    f[i] += fk[i] * (t1 - t0);
                }
            });
            f.iter_mut().for_each(|x| *x /= v.period);
            f
        })
        .collect()
}

/// Per-thruster delivered acceleration of the system CM at unit scale on
/// each line (Table frame, m/s²), with valve decay (m, n0).
fn line_accelerations(run: &RunSeries, layout: &Layout, decay: Option<(f64, f64)>) -> Vec<[[f64; 2]; MAX_THRUSTERS]> {
    let n = layout.len();
    line_forces(run, layout, decay)
        .iter()
        .zip(&run.theta)
        .map(|(f, &th)| {
            let mut out = [[0.0; 2]; MAX_THRUSTERS];
            for i in 0..n {
                let a = rotate(th, layout.direction[i] * (f[i] / run.mass));
                out[i] = [a.x, a.y];
            }
            out
        })
        .collect()
}

/// The design of `run` with valve decay `decay`, delay `d` (s), segments
/// of `seg` s, slope positions measured from `reference`.
pub fn design(
    run: &RunSeries,
    layout: &Layout,
    decay: Option<(f64, f64)>,
    d: f64,
    seg: f64,
    reference: [f64; 2],
) -> Design {
    let nt = layout.len();
    let acc = line_accelerations(run, layout, decay);
    let ns = run.s.len();
    // cols[ax][j][p]: parameter p's doubly integrated acceleration along ax.
    let mut cols = vec![[[0.0; NP]; 2]; ns];
    // Thrusters: piecewise constant over lines, exact double integral.
    let (mut k, mut vel, mut pos) = (0usize, [[0.0; 2]; MAX_THRUSTERS], [[0.0; 2]; MAX_THRUSTERS]);
    let tl = &run.t_line;
    for (j, &sj) in run.s.iter().enumerate() {
        let q = (sj - d).max(tl[0]);
        while k + 1 < acc.len() && tl[k + 1] <= q {
            let dt = tl[k + 1] - tl[k];
            for i in 0..nt {
                for ax in 0..2 {
                    pos[i][ax] += vel[i][ax] * dt + 0.5 * acc[k][i][ax] * dt * dt;
                    vel[i][ax] += acc[k][i][ax] * dt;
                }
            }
            k += 1;
        }
        let tau = q - tl[k];
        for i in 0..nt {
            for ax in 0..2 {
                cols[j][ax][i] = pos[i][ax] + vel[i][ax] * tau + 0.5 * acc[k][i][ax] * tau * tau;
            }
        }
    }
    // Slope: acceleration linear in time between stamps, exact double integral.
    let basis = |j: usize| [1.0, run.cm[0][j] - reference[0], run.cm[1][j] - reference[1]];
    let slot = [[nt, nt + 2, nt + 3], [nt + 1, nt + 4, nt + 5]];
    let (mut v, mut p) = ([0.0; 3], [0.0; 3]);
    for j in 1..ns {
        let h = run.s[j] - run.s[j - 1];
        let (a0, a1) = (basis(j - 1), basis(j));
        for b in 0..3 {
            p[b] += v[b] * h + h * h * (2.0 * a0[b] + a1[b]) / 6.0;
            v[b] += h * (a0[b] + a1[b]) / 2.0;
        }
        for ax in 0..2 {
            for b in 0..3 {
                cols[j][ax][slot[ax][b]] = p[b];
            }
        }
    }
    let windows = curvature_windows(run, &cols);
    let segments = segment_normals(run, &cols, seg);
    let mut total = Normal::zero();
    segments.iter().for_each(|s| total.add(s));
    Design {
        segments,
        total,
        windows,
    }
}

/// Segment boundaries over the stamps `s`: `seg` s each, a short last one
/// merged into the one before, segments of fewer than 8 stamps dropped.
pub fn segment_bounds(s: &[f64], seg: f64) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    let mut a = 0;
    for j in 1..=s.len() {
        if j == s.len() || s[j] - s[a] >= seg {
            out.push((a, j));
            a = j;
        }
    }
    if out.len() > 1 {
        let (a, b) = out[out.len() - 1];
        if s[b - 1] - s[a] < seg / 2.0 {
            out.pop();
            out.last_mut().unwrap().1 = b;
        }
    }
    out.retain(|(a, b)| b - a >= 8);
    out
}

/// Each segment's normal equations with its initial position and velocity
/// (a line in time per axis) projected out.
fn segment_normals(run: &RunSeries, cols: &[[[f64; NP]; 2]], seg: f64) -> Vec<Normal> {
    let mut out = Vec::new();
    for (a, b) in segment_bounds(&run.s, seg) {
        let m = (b - a) as f64;
        let st = run.s[a..b].iter().sum::<f64>() / m;
        let tau: Vec<f64> = run.s[a..b].iter().map(|s| s - st).collect();
        let tt: f64 = tau.iter().map(|t| t * t).sum();
        let mut nrm = Normal::zero();
        for ax in 0..2 {
            let mut x = vec![[0.0; NP + 1]; b - a];
            for (r, j) in (a..b).enumerate() {
                x[r][..NP].copy_from_slice(&cols[j][ax]);
                x[r][NP] = run.cm[ax][j];
            }
            for c in 0..=NP {
                let mean = x.iter().map(|r| r[c]).sum::<f64>() / m;
                let slope = x.iter().zip(&tau).map(|(r, t)| (r[c] - mean) * t).sum::<f64>() / tt;
                for (r, t) in x.iter_mut().zip(&tau) {
                    r[c] -= mean + slope * t;
                }
            }
            for r in &x {
                for i in 0..NP {
                    if r[i] == 0.0 {
                        continue;
                    }
                    for j in 0..NP {
                        nrm.n[i][j] += r[i] * r[j];
                    }
                    nrm.b[i] += r[i] * r[NP];
                }
                nrm.c += r[NP] * r[NP];
            }
            nrm.rows += b - a;
        }
        out.push(nrm);
    }
    out
}

/// Curvatures of 1 s quadratics centred every 0.5 s.
fn curvature_windows(run: &RunSeries, cols: &[[[f64; NP]; 2]]) -> Vec<Window> {
    let s = &run.s;
    let mut out = Vec::new();
    let (mut lo, mut hi) = (0usize, 0usize);
    let mut c = s[0] + 0.5;
    while c + 0.5 <= s[s.len() - 1] {
        while s[lo] < c - 0.5 {
            lo += 1;
        }
        while hi < s.len() && s[hi] <= c + 0.5 {
            hi += 1;
        }
        if hi - lo >= 8
            && let Some(w) = quad_weights(&s[lo..hi], c)
        {
            let mut win = Window {
                obs: [0.0; 2],
                col: [[0.0; NP]; 2],
            };
            for (r, j) in (lo..hi).enumerate() {
                for ax in 0..2 {
                    win.obs[ax] += w[r] * run.cm[ax][j];
                    for p in 0..NP {
                        win.col[ax][p] += w[r] * cols[j][ax][p];
                    }
                }
            }
            out.push(win);
        }
        c += 0.5;
    }
    out
}

/// Weights w with Σ w_j v_j = twice the quadratic coefficient of the
/// least-squares quadratic through (s_j, v_j), τ = s − c.
fn quad_weights(s: &[f64], c: f64) -> Option<Vec<f64>> {
    let mut m = [[0.0; 3]; 3];
    for &x in s {
        let t = x - c;
        let p = [1.0, t, t * t];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += p[i] * p[j];
            }
        }
    }
    let inv = crate::stats::normal::invert3(&m)?;
    Some(
        s.iter()
            .map(|&x| {
                let t = x - c;
                2.0 * (inv[2][0] + inv[2][1] * t + inv[2][2] * t * t)
            })
            .collect(),
    )
}
