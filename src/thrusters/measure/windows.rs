//! The command integrated twice, the windows of fresh PhaseSpace poses and
//! the local quadratics fitted to both sides at each delay.

use super::*;
use crate::recording::BaseWrench;

/// The commanded acceleration F/M held over each line, integrated exactly.
pub(super) struct CommandPath {
    pub(super) t: Vec<f64>,
    pub(super) a: [Vec<f64>; 2],
    pub(super) v: [Vec<f64>; 2],
    pub(super) x: [Vec<f64>; 2],
}

impl CommandPath {
    pub(super) fn new(t: &[f64], w: &BaseWrench, mass: f64) -> CommandPath {
        let n = t.len();
        let f = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| if x.is_finite() { x / mass } else { 0.0 }).collect() };
        let a = [f(&w.fx), f(&w.fy)];
        let mut v = [vec![0.0; n], vec![0.0; n]];
        let mut x = [vec![0.0; n], vec![0.0; n]];
        for ax in 0..2 {
            for i in 0..n.saturating_sub(1) {
                let dt = t[i + 1] - t[i];
                x[ax][i + 1] = x[ax][i] + v[ax][i] * dt + 0.5 * a[ax][i] * dt * dt;
                v[ax][i + 1] = v[ax][i] + a[ax][i] * dt;
            }
        }
        CommandPath { t: t.to_vec(), a, v, x }
    }

    /// The commanded position at time `tau`.
    pub(super) fn at(&self, ax: usize, tau: f64) -> f64 {
        let k = self.t.partition_point(|&t| t <= tau);
        if k == 0 {
            return self.x[ax][0] + self.v[ax][0] * (tau - self.t[0]);
        }
        let k = k - 1;
        let h = tau - self.t[k];
        self.x[ax][k] + self.v[ax][k] * h + 0.5 * self.a[ax][k] * h * h
    }
}

/// One local quadratic fit: the poses it uses (indices into the fresh
/// list) and the weights that give the value, the velocity and the
/// acceleration at its centre.
pub(super) struct Window {
    pub(super) centre: usize,
    pub(super) idx: Vec<usize>,
    pub(super) w0: Vec<f64>,
    pub(super) wv: Vec<f64>,
    pub(super) wa: Vec<f64>,
}

/// The local quadratic fit centred at `tc` over the poses `idx` (times `t`).
pub(super) fn window_weights(t: &[f64], idx: &[usize], tc: f64, width: f64) -> Option<[Vec<f64>; 3]> {
    let mut nm = nalgebra::Matrix3::<f64>::zeros();
    let rows: Vec<nalgebra::Vector3<f64>> = idx
        .iter()
        .map(|&i| {
            let u = (t[i] - tc) / width;
            nalgebra::Vector3::new(1.0, u, 0.5 * u * u)
        })
        .collect();
    for r in &rows {
        nm += r * r.transpose();
    }
    let inv = nm.try_inverse()?;
    let mut out = [
        Vec::with_capacity(idx.len()),
        Vec::with_capacity(idx.len()),
        Vec::with_capacity(idx.len()),
    ];
    for r in &rows {
        let c = inv * r;
        out[0].push(c[0]);
        out[1].push(c[1] / width);
        out[2].push(c[2] / (width * width));
    }
    Some(out)
}

/// The windows centred on each usable fresh pose: the window lies inside
/// the phase `[t0, t1]`, holds at least `min_poses` poses and 3 each side.
pub(super) fn windows(t: &[f64], keep: &[bool], t0: f64, t1: f64, width: f64, min_poses: usize) -> Vec<Window> {
    let half = width / 2.0;
    let n = t.len();
    let mut out = Vec::new();
    let (mut lo, mut hi) = (0usize, 0usize);
    for c in 0..n {
        if !keep[c] || t[c] - half < t0 - 1e-9 || t[c] + half > t1 + 1e-9 {
            continue;
        }
        while lo < n && t[lo] < t[c] - half - 1e-9 {
            lo += 1;
        }
        hi = hi.max(lo);
        while hi < n && t[hi] <= t[c] + half + 1e-9 {
            hi += 1;
        }
        let idx: Vec<usize> = (lo..hi).filter(|&i| keep[i]).collect();
        let before = idx.iter().filter(|&&i| t[i] < t[c]).count();
        let after = idx.iter().filter(|&&i| t[i] > t[c]).count();
        if idx.len() < min_poses || before < 3 || after < 3 {
            continue;
        }
        if let Some([w0, wv, wa]) = window_weights(t, &idx, t[c], width) {
            out.push(Window {
                centre: c,
                idx,
                w0,
                wv,
                wa,
            });
        }
    }
    out
}

pub(super) fn dot(w: &[f64], idx: &[usize], x: &[f64]) -> f64 {
    w.iter().zip(idx).map(|(w, &i)| w * x[i]).sum()
}

pub(super) use crate::stats::robust::{mad_sigma as robust_sigma, nearest_rank_quantile_in_place as percentile};

/// The position floor of the robust σ (m): SPOT's logs give positions to
/// 10 µm, and a still vehicle has a MAD of 0.
pub(super) const POSITION_FLOOR: f64 = 1e-5;

/// A run prepared for the fits: the fresh poses of the phase, their system
/// CM, and the commanded positions at their stamps for every delay.
pub(super) struct Prepared {
    /// Fresh stamps (s, the recording's time).
    pub(super) t: Vec<f64>,
    /// System CM at them.
    pub(super) cm: [Vec<f64>; 2],
    /// Not a glitch.
    pub(super) keep: Vec<bool>,
    /// Phase bounds (s).
    pub(super) t0: f64,
    pub(super) t1: f64,
    /// Commanded position at each delay, `x[delay][axis][pose]`.
    pub(super) cmd: Vec<[Vec<f64>; 2]>,
}

/// The fitted windows of one window width: per window, the observed and
/// the commanded (per delay) acceleration and velocity, and the pairs of
/// windows the velocity change is taken over.
pub(super) struct Fitted {
    /// Window centres' times (s, the recording's time).
    pub(super) t: Vec<f64>,
    /// The block of each window (usable blocks only, renumbered from 0).
    pub(super) block: Vec<usize>,
    /// Observed acceleration, `obs[axis][window]`.
    pub(super) obs: [Vec<f64>; 2],
    /// Commanded acceleration through the same fit, `cmd[delay][axis][window]`.
    pub(super) cmd: Vec<[Vec<f64>; 2]>,
    /// Observed velocity, `v_obs[axis][window]`.
    pub(super) v_obs: [Vec<f64>; 2],
    /// Commanded velocity, `v_cmd[delay][axis][window]` (up to a constant).
    pub(super) v_cmd: Vec<[Vec<f64>; 2]>,
    /// Pairs (j, k) of windows `velocity_span` apart, in j's block.
    pub(super) pairs: Vec<(usize, usize)>,
    /// Usable blocks.
    pub(super) blocks: usize,
}

impl Fitted {
    /// The acceleration and velocity-change sums over the windows `use_w`.
    pub(super) fn sums(&self, use_w: &[bool]) -> (Comparison, Comparison) {
        let nd = self.cmd.len();
        let mut acc = Comparison {
            raw: vec![vec![[Sums::default(); 2]; nd]; self.blocks],
        };
        let mut vel = acc.clone();
        for (i, &b) in self.block.iter().enumerate() {
            if !use_w[i] {
                continue;
            }
            for ax in 0..2 {
                for d in 0..nd {
                    acc.raw[b][d][ax].add(self.obs[ax][i], self.cmd[d][ax][i]);
                }
            }
        }
        for &(j, k) in &self.pairs {
            if !(use_w[j] && use_w[k]) {
                continue;
            }
            let b = self.block[j];
            for ax in 0..2 {
                let o = self.v_obs[ax][k] - self.v_obs[ax][j];
                for d in 0..nd {
                    vel.raw[b][d][ax].add(o, self.v_cmd[d][ax][k] - self.v_cmd[d][ax][j]);
                }
            }
        }
        (acc, vel)
    }

    /// Windows whose residual from the fit (`k` × commanded at delay `d`
    /// plus the block intercepts of `cmp`) is within `sigmas` robust σ.
    pub(super) fn trim(&self, cmp: &Comparison, d: usize, k: f64, sigmas: f64) -> Vec<bool> {
        let n = self.t.len();
        let res: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                [0, 1].map(|ax| {
                    let s = &cmp.raw[self.block[i]][d][ax];
                    let b = if s.n > 0.0 { (s.o - k * s.c) / s.n } else { 0.0 };
                    self.obs[ax][i] - k * self.cmd[d][ax][i] - b
                })
            })
            .collect();
        let sig: [f64; 2] = [0, 1].map(|ax| {
            let mut v: Vec<f64> = res.iter().map(|r| r[ax]).collect();
            robust_sigma(&mut v)
        });
        res.iter()
            .map(|r| (0..2).all(|ax| r[ax].abs().partial_cmp(&(sigmas * sig[ax])) != Some(std::cmp::Ordering::Greater)))
            .collect()
    }
}

pub(super) fn fit_windows(p: &Prepared, width: f64, opt: &ThrustOptions, n_delays: usize) -> Fitted {
    // The windows start `max_delay` into the phase, so that at every delay
    // tried the same windows see commands of the phase only: the delay
    // search compares like with like, and the switch-on step of the
    // thrusters cannot pass for a varying command.
    let start = p.t0 + opt.max_delay;
    let ws = windows(&p.t, &p.keep, start, p.t1, width, opt.min_window_poses);
    // Blocks from the first possible centre; only blocks with enough windows.
    let origin = start + width / 2.0;
    let raw_block: Vec<usize> = ws
        .iter()
        .map(|w| ((p.t[w.centre] - origin) / opt.block).floor().max(0.0) as usize)
        .collect();
    let nb = raw_block.iter().max().map_or(0, |b| b + 1);
    let mut count = vec![0usize; nb];
    for &b in &raw_block {
        count[b] += 1;
    }
    let mut renumber = vec![None; nb];
    let mut blocks = 0;
    for (b, &c) in count.iter().enumerate() {
        if c >= opt.min_windows_per_block {
            renumber[b] = Some(blocks);
            blocks += 1;
        }
    }
    let mut f = Fitted {
        t: Vec::new(),
        block: Vec::new(),
        obs: [Vec::new(), Vec::new()],
        cmd: vec![[Vec::new(), Vec::new()]; n_delays],
        v_obs: [Vec::new(), Vec::new()],
        v_cmd: vec![[Vec::new(), Vec::new()]; n_delays],
        pairs: Vec::new(),
        blocks,
    };
    for (k, w) in ws.iter().enumerate() {
        let Some(b) = renumber[raw_block[k]] else { continue };
        f.t.push(p.t[w.centre]);
        f.block.push(b);
        for ax in 0..2 {
            f.obs[ax].push(dot(&w.wa, &w.idx, &p.cm[ax]));
            f.v_obs[ax].push(dot(&w.wv, &w.idx, &p.cm[ax]));
            for d in 0..n_delays {
                // Relative to the window's centre value: the large integral
                // of the command cancels, and no fitted velocity or
                // acceleration changes (their weights sum to 0).
                let x = &p.cmd[d][ax];
                let x_ref = x[w.centre];
                let (mut a, mut v) = (0.0, 0.0);
                for ((wa, wv), &i) in w.wa.iter().zip(&w.wv).zip(&w.idx) {
                    a += wa * (x[i] - x_ref);
                    v += wv * (x[i] - x_ref);
                }
                f.cmd[d][ax].push(a);
                f.v_cmd[d][ax].push(v);
            }
        }
    }
    // Velocity change over the span: pairs of windows D apart (within 0.3
    // of the position system's step).
    let tol = 0.3 * median_step(&p.t).unwrap_or(0.0625);
    for j in 0..f.t.len() {
        let target = f.t[j] + opt.velocity_span;
        let k = f.t.partition_point(|&t| t < target);
        let cand = [k.wrapping_sub(1), k]
            .into_iter()
            .filter(|&i| i < f.t.len())
            .min_by(|&a, &b| (f.t[a] - target).abs().total_cmp(&(f.t[b] - target).abs()));
        if let Some(k) = cand
            && (f.t[k] - target).abs() <= tol
        {
            f.pairs.push((j, k));
        }
    }
    f
}
