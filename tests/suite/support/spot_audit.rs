//! An independent audit of SPOT logs, for the simulator's "done when": its
//! own reader of the lab's 81 fields, its own kinematics of the RED chain
//! from the lab's constants (Run_Initializer.m, the derivation's r1..r3),
//! and none of spacearm's momentum, thrust or recording modules.
//!
//! * [`thrust_ratio`]: delivered/commanded thrust from the system CM's
//!   motion: in windows of still arm, the CM from PhaseSpace's pose and the
//!   servo angles is fitted as a line per window plus k times the logged
//!   command integrated twice (F/M), the command's delay found by search.
//! * [`rotation_ratio`]: recorded/predicted base rotation in the
//!   free-floating stretch: θ from PhaseSpace against the rotation that
//!   conservation of angular momentum about the system CM predicts along the
//!   servos' recorded path, with the constant momentum and the camera's lag
//!   fitted.
#![allow(dead_code)]

use std::f64::consts::FRAC_PI_2;
use std::path::Path;

/// The lab's RED and arm (Run_Initializer.m model_param 1, 2, 7–20).
#[derive(Debug, Clone)]
pub struct Lab {
    /// Base mass and inertia.
    pub m0: f64,
    pub i0: f64,
    pub m: [f64; 3],
    pub i: [f64; 3],
    pub a: [f64; 3],
    pub b: [f64; 3],
    pub b0: f64,
    pub phi: f64,
}

impl Lab {
    pub fn nominal() -> Lab {
        Lab {
            m0: 11.211,
            i0: 0.20215,
            m: [0.345, 0.335, 0.111],
            i: [0.003704, 0.003506, 0.000106],
            a: [0.196822, 0.198152, 0.062097],
            b: [0.107678, 0.106348, 0.025153],
            b0: 0.25,
            phi: 73.2749_f64.to_radians(),
        }
    }

    pub fn total(&self) -> f64 {
        self.m0 + self.m.iter().sum::<f64>()
    }

    /// Link CMs relative to the base CM (Table frame), the derivation's
    /// r_k − r_0, and the links' absolute angles.
    pub fn links(&self, th: f64, q: [f64; 3]) -> ([[f64; 2]; 4], [f64; 4]) {
        let u = |x: f64| [x.cos(), x.sin()];
        let s = u(self.phi + th);
        let mut joint = [self.b0 * s[0], self.b0 * s[1]];
        let mut r = [[0.0; 2]; 4];
        let mut ang = [th; 4];
        let mut alpha = FRAC_PI_2 + th;
        for k in 0..3 {
            alpha += q[k];
            ang[k + 1] = alpha;
            let d = u(alpha);
            r[k + 1] = [joint[0] + self.a[k] * d[0], joint[1] + self.a[k] * d[1]];
            joint = [
                joint[0] + (self.a[k] + self.b[k]) * d[0],
                joint[1] + (self.a[k] + self.b[k]) * d[1],
            ];
        }
        (r, ang)
    }

    /// The system CM relative to the base CM.
    pub fn cm_offset(&self, th: f64, q: [f64; 3]) -> [f64; 2] {
        let (r, _) = self.links(th, q);
        let mut c = [0.0; 2];
        for k in 0..3 {
            c[0] += self.m[k] * r[k + 1][0];
            c[1] += self.m[k] * r[k + 1][1];
        }
        [c[0] / self.total(), c[1] / self.total()]
    }

    /// ∂L/∂u̇ for u = (θ, q1, q2, q3): the angular momentum about the system
    /// CM per unit rate, from the link positions (central differences).
    pub fn momentum_coefficients(&self, th: f64, q: [f64; 3]) -> [f64; 4] {
        let h = 1e-6;
        let mass = [self.m0, self.m[0], self.m[1], self.m[2]];
        let inertia = [self.i0, self.i[0], self.i[1], self.i[2]];
        let (r, _) = self.links(th, q);
        let c = self.cm_offset(th, q);
        let mut out = [0.0; 4];
        for i in 0..4 {
            let shift = |s: f64| {
                let mut qq = q;
                let mut t = th;
                if i == 0 {
                    t += s;
                } else {
                    qq[i - 1] += s;
                }
                (self.links(t, qq).0, self.cm_offset(t, qq))
            };
            let ((rp, cp), (rm, cm)) = (shift(h), shift(-h));
            let mut l = 0.0;
            for k in 0..4 {
                // ω_k = θ̇ + q̇1 + … + q̇k: ∂ω_k/∂u̇_i = 1 when i ≤ k.
                if i <= k {
                    l += inertia[k];
                }
                let rel = [r[k][0] - c[0], r[k][1] - c[1]];
                let vel = [
                    (rp[k][0] - cp[0] - rm[k][0] + cm[0]) / (2.0 * h),
                    (rp[k][1] - cp[1] - rm[k][1] + cm[1]) / (2.0 * h),
                ];
                l += mass[k] * (rel[0] * vel[1] - rel[1] * vel[0]);
            }
            out[i] = l;
        }
        out
    }
}

/// A log as the audit reads it: every line with a stamp.
pub struct Log {
    /// Line times: the stamps, with the lines between two distinct stamps
    /// spread evenly between them.
    pub t: Vec<f64>,
    /// True where the line brings a new stamp (a fresh pose).
    pub fresh: Vec<bool>,
    /// Fields of each line.
    pub f: Vec<Vec<f64>>,
}

impl Log {
    pub fn read(path: &Path) -> Log {
        let text = std::fs::read_to_string(path).unwrap();
        let all: Vec<Vec<f64>> = text
            .lines()
            .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
            .collect();
        let f: Vec<Vec<f64>> = all.into_iter().skip_while(|r| r[0] == 0.0).collect();
        let n = f.len();
        let fresh: Vec<bool> = (0..n).map(|k| k == 0 || f[k][0] != f[k - 1][0]).collect();
        let starts: Vec<usize> = (0..n).filter(|&k| fresh[k]).collect();
        let mut t = vec![0.0; n];
        for (g, &a) in starts.iter().enumerate() {
            let b = starts.get(g + 1).copied().unwrap_or(n);
            let ta = f[a][0];
            let tb = if b < n { f[b][0] } else { ta + 0.0625 };
            for k in a..b {
                t[k] = ta + (k - a) as f64 * (tb - ta) / (b - a) as f64;
            }
        }
        Log { t, fresh, f }
    }

    fn q(&self, k: usize) -> [f64; 3] {
        [self.f[k][64], self.f[k][65], self.f[k][66]]
    }
}

/// Solve the normal equations of a small least-squares problem.
fn lstsq(rows: &[Vec<f64>], rhs: &[f64]) -> Vec<f64> {
    let p = rows[0].len();
    let mut a = vec![vec![0.0; p + 1]; p];
    for (r, y) in rows.iter().zip(rhs) {
        for i in 0..p {
            for j in 0..p {
                a[i][j] += r[i] * r[j];
            }
            a[i][p] += r[i] * y;
        }
    }
    for i in 0..p {
        let piv = (i..p).max_by(|&x, &y| a[x][i].abs().total_cmp(&a[y][i].abs())).unwrap();
        a.swap(i, piv);
        for r in 0..p {
            if r != i {
                let fct = a[r][i] / a[i][i];
                for c in i..=p {
                    a[r][c] -= fct * a[i][c];
                }
            }
        }
    }
    (0..p).map(|i| a[i][p] / a[i][i]).collect()
}

/// Delivered/commanded thrust of one log (see the module's doc), and the
/// delay found. `window` s per window; windows where a joint moves by more
/// than 0.005 rad are left out.
pub fn thrust_ratio(path: &Path, lab: &Lab, window: f64) -> (f64, f64) {
    let log = Log::read(path);
    let n = log.t.len();
    let first = (0..n)
        .find(|&k| log.f[k][1] != 0.0 || log.f[k][2] != 0.0)
        .expect("a controlled phase");
    let mut best = (f64::INFINITY, f64::NAN, f64::NAN);
    // The lab fires its valves by PWM at 5 Hz: each 0.2-s period delivers
    // the command of the period's start. Its phase against the lines (one
    // of four) and the delay behind the command are found by search.
    for (phase, step) in (0..4).flat_map(|p| (0..=32).map(move |s| (p, s))) {
        let delay = step as f64 * 0.025;
        let phase = phase as f64 * 0.05;
        // D(t): that command, shifted by the delay, integrated twice, over M.
        let m = lab.total();
        let t0 = log.t[first];
        let cmd_at = |t: f64, axis: usize| -> f64 {
            let tt = t - delay;
            if tt < t0 + phase {
                return 0.0;
            }
            let start = t0 + phase + ((tt - t0 - phase) / 0.2).floor() * 0.2;
            match log.t.partition_point(|&x| x <= start) {
                0 => 0.0,
                i => log.f[i - 1][1 + axis],
            }
        };
        let t_end = log.t[n - 1];
        let dt = 0.005;
        let steps = ((t_end - t0) / dt) as usize + 1;
        let mut dd = [vec![0.0; steps + 1], vec![0.0; steps + 1]];
        for axis in 0..2 {
            let (mut v, mut x) = (0.0, 0.0);
            for s in 0..steps {
                let a = cmd_at(t0 + (s as f64 + 0.5) * dt, axis) / m;
                x += v * dt + 0.5 * a * dt * dt;
                v += a * dt;
                dd[axis][s + 1] = x;
            }
        }
        let d_at = |t: f64, axis: usize| -> f64 {
            let u = ((t - t0) / dt).clamp(0.0, steps as f64);
            let i = (u.floor() as usize).min(steps - 1);
            let w = u - i as f64;
            dd[axis][i] * (1.0 - w) + dd[axis][i + 1] * w
        };
        // Windows of still arm, each with its own line in time per axis.
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        let n_windows = ((t_end - t0 - 1.0) / window).floor() as usize;
        let mut kept: Vec<(usize, usize)> = Vec::new();
        for w in 0..n_windows {
            let (a, b) = (t0 + 1.0 + w as f64 * window, t0 + 1.0 + (w + 1) as f64 * window);
            let ks: Vec<usize> = (first..n)
                .filter(|&k| log.fresh[k] && log.t[k] >= a && log.t[k] < b)
                .collect();
            if ks.len() < 20 {
                continue;
            }
            let q0 = log.q(ks[0]);
            let still = ks.iter().all(|&k| (0..3).all(|j| (log.q(k)[j] - q0[j]).abs() < 0.005));
            if !still {
                continue;
            }
            kept.push((ks[0], ks[ks.len() - 1]));
        }
        if kept.is_empty() {
            continue;
        }
        let p = 1 + 4 * kept.len();
        for (wi, &(ka, kb)) in kept.iter().enumerate() {
            let tm = 0.5 * (log.t[ka] + log.t[kb]);
            for k in ka..=kb {
                if !log.fresh[k] {
                    continue;
                }
                let c = lab.cm_offset(log.f[k][6], log.q(k));
                let cm = [log.f[k][4] + c[0], log.f[k][5] + c[1]];
                for axis in 0..2 {
                    let mut r = vec![0.0; p];
                    r[0] = d_at(log.t[k], axis);
                    r[1 + 4 * wi + 2 * axis] = 1.0;
                    r[2 + 4 * wi + 2 * axis] = log.t[k] - tm;
                    rows.push(r);
                    rhs.push(cm[axis]);
                }
            }
        }
        let beta = lstsq(&rows, &rhs);
        let sse: f64 = rows
            .iter()
            .zip(&rhs)
            .map(|(r, y)| (y - r.iter().zip(&beta).map(|(a, b)| a * b).sum::<f64>()).powi(2))
            .sum();
        if sse < best.0 {
            best = (sse, beta[0], delay);
        }
    }
    (best.1, best.2)
}

/// Recorded/predicted base rotation over the free-floating stretch of one
/// log, with `lab` the model the prediction uses; and the predicted
/// rotation's size (rad). With `along`, the rotation `along` predicts on the
/// same recorded path over `lab`'s (the ratio a true vehicle `along` implies).
///
/// The stretch runs from the power-on (the line whose servos still read 0
/// before they report) to the first commanded thrust. The servos report one
/// line after they start, so the path is taken to start from rest at the
/// power-on with constant acceleration: q0 = q_a − (q_b − q_a)/3 from the
/// first two readings. The camera's attitude is fitted over the stretch and
/// the 3 s of the base at rest before it: θ = c + ρ P(τ − lag) + L Q(τ −
/// lag), P(t) = −∫ Σ_j (A_qj/A_θ) dq_j and Q(t) = ∫ dt/A_θ from the power-on
/// (both 0 before it), with the constant momentum L fitted and the lag on a
/// grid.
pub fn rotation_ratio(path: &Path, lab: &Lab, along: Option<&Lab>) -> Rotation {
    let log = Log::read(path);
    let n = log.t.len();
    let first = (0..n).find(|&k| log.q(k) != [0.0; 3]).expect("the arm powers on");
    let on = first - 1;
    let ctrl = (on..n)
        .find(|&k| log.f[k][1] != 0.0 || log.f[k][2] != 0.0)
        .expect("a controlled phase");
    let (qa, qb) = (log.q(first), log.q(first + 1));
    let q_rest = [0, 1, 2].map(|j| qa[j] - (qb[j] - qa[j]) / 3.0);
    let q_at = |k: usize| if k <= on { q_rest } else { log.q(k) };
    let path_integrals = |model: &Lab| -> (Vec<f64>, Vec<f64>) {
        let mut p = vec![0.0; ctrl - on];
        let mut qq = vec![0.0; ctrl - on];
        for k in on + 1..ctrl {
            let (qa, qb) = (q_at(k - 1), q_at(k));
            let mid = [0.5 * (qa[0] + qb[0]), 0.5 * (qa[1] + qb[1]), 0.5 * (qa[2] + qb[2])];
            let c = model.momentum_coefficients(log.f[k][6], mid);
            let dq: f64 = (0..3).map(|j| c[j + 1] * (qb[j] - qa[j])).sum();
            p[k - on] = p[k - on - 1] - dq / c[0];
            qq[k - on] = qq[k - on - 1] + (log.t[k] - log.t[k - 1]) / c[0];
        }
        (p, qq)
    };
    let (p, qint) = path_integrals(lab);
    let interp = |v: &[f64], t: f64| -> f64 {
        if t <= log.t[on] {
            return 0.0;
        }
        let i = log.t[on..ctrl].partition_point(|&x| x <= t);
        if i >= v.len() {
            return v[v.len() - 1];
        }
        let (ta, tb) = (log.t[on + i - 1], log.t[on + i]);
        v[i - 1] + (v[i] - v[i - 1]) * (t - ta) / (tb - ta)
    };
    let mut best = (f64::INFINITY, f64::NAN, f64::NAN);
    for step in 0..=24 {
        let lag = step as f64 * 0.025;
        let mut rows = Vec::new();
        let mut rhs = Vec::new();
        for k in 0..n {
            let tc = log.t[k] - lag;
            if !log.fresh[k] || tc < log.t[on] - 3.0 || tc > log.t[ctrl - 1] {
                continue;
            }
            rows.push(vec![interp(&p, tc), interp(&qint, tc), 1.0]);
            rhs.push(log.f[k][6]);
        }
        let beta = lstsq(&rows, &rhs);
        let sse: f64 = rows
            .iter()
            .zip(&rhs)
            .map(|(r, y)| (y - r.iter().zip(&beta).map(|(a, b)| a * b).sum::<f64>()).powi(2))
            .sum();
        if sse < best.0 {
            best = (sse, beta[0], lag);
        }
    }
    let size = p[p.len() - 1];
    let implied = along.map_or(f64::NAN, |t| {
        let (pt, _) = path_integrals(t);
        pt[pt.len() - 1] / size
    });
    Rotation {
        ratio: best.1,
        predicted: size,
        implied,
        lag: best.2,
    }
}

/// The rotation audit of one log.
#[derive(Debug, Clone, Copy)]
pub struct Rotation {
    /// Recorded/predicted rotation.
    pub ratio: f64,
    /// The predicted rotation over the stretch (rad).
    pub predicted: f64,
    /// The ratio the true vehicle implies (NaN without one).
    pub implied: f64,
    /// The camera's lag behind the servos that fits best (s).
    pub lag: f64,
}
