//! The two tests of a channel (see the [module documentation](super)):
//! the chord test of a record bounded by a rate or an acceleration, and
//! the level test of a record bounded in magnitude.

use super::MAX_SPIKE_LINES;

/// How a channel's chord test bounds a line between usable neighbours
/// `a` and `b`, the line `i`.
#[derive(Debug, Clone)]
pub(super) enum Physics {
    /// A rate bound r (units/s): the channel moves at most r times the
    /// longest stamp step within [`MAX_SPIKE_LINES`] lines of `a` … `b`
    /// (a sample may belong to any time near its stamp: an encoder that
    /// lags its stamp over a logger stall, samples2's `encoder_delay`).
    Rate(f64),
    /// An acceleration bound A (units/s²), ½ A (i−a)(b−i), plus, for the
    /// system CM, the largest one-line change of the joints' part of it
    /// within [`MAX_SPIKE_LINES`] lines (the joints and the pose need not be
    /// sampled at the same instant).
    Acceleration(f64, Vec<f64>),
}

impl Physics {
    pub(super) fn bound(&self, t: &[f64], a: usize, i: usize, b: usize) -> f64 {
        let lo = a.saturating_sub(MAX_SPIKE_LINES);
        let hi = (b + MAX_SPIKE_LINES).min(t.len() - 1);
        match self {
            Physics::Rate(r) => {
                let longest = (lo..hi).map(|k| t[k + 1] - t[k]).fold(0.0, f64::max);
                r * longest.max(t[i] - t[a]).max(t[b] - t[i])
            }
            Physics::Acceleration(acc, extra) => {
                let joints = extra
                    .get(lo..=hi)
                    .map_or(0.0, |e| e.iter().copied().fold(0.0, f64::max));
                0.5 * acc * (t[i] - t[a]) * (t[b] - t[i]) + joints
            }
        }
    }
}

/// The outcome of a channel's check: the spikes (index ranges), or the
/// first stretch that cannot be repaired.
pub(super) enum Found {
    Spikes(Vec<Spike>),
    Jump(Jump),
}

/// A spike: samples `start..end`, its size and the bound it broke.
#[derive(Debug, Clone, Copy)]
pub(super) struct Spike {
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) size: f64,
    pub(super) bound: f64,
}

/// A stretch that cannot be repaired: the sample after the step, the
/// sample before it, the step and its bound.
#[derive(Debug, Clone, Copy)]
pub(super) struct Jump {
    pub(super) at: usize,
    pub(super) from: usize,
    pub(super) step: f64,
    pub(super) bound: f64,
}

/// 1.4826 × the median of |x|: a standard deviation robust to outliers.
pub(super) fn robust_sigma(mut x: Vec<f64>) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    crate::stats::robust::MAD_TO_SIGMA * crate::stats::robust::upper_median_in_place(&mut x)
}

/// Twice the smallest non-zero step between consecutive finite readings
/// (a quantised channel's resolution), or 0.
pub(super) fn resolution_floor(v: &[f64]) -> f64 {
    // A step counts above 1e-12 of the reading (rounding, not resolution).
    let (s, steps) = crate::stats::robust::smallest_step(v, true, |d, x| d > 1e-12 * x.abs().max(1e-9));
    // A record that hardly changes (a locked joint) shows no resolution:
    // its few steps may be the glitch itself.
    match s {
        Some(s) if steps >= MIN_RESOLUTION_STEPS => 2.0 * s,
        _ => 0.0,
    }
}

/// Steps between readings needed to take the smallest for a resolution.
const MIN_RESOLUTION_STEPS: usize = 10;

/// The chord test of one channel (see the module documentation).
///
/// The glitch lines are found first against the median of the
/// [`MAX_SPIKE_LINES`] + 1 usable lines on either side (which a glitch of
/// up to [`MAX_SPIKE_LINES`] lines cannot move, while on a smooth record it
/// is the chord of the neighbours); each stretch of them must then leave
/// the chord of its outer neighbours by more than the physics allows (a
/// spike), and the record after it must continue the record before it
/// (it returns), or it is a jump.
pub(super) fn chord_check(t: &[f64], v: &[f64], physics: &Physics, sigmas: f64) -> Found {
    let n = v.len();
    let finite: Vec<usize> = (0..n).filter(|&i| v[i].is_finite()).collect();
    let chord = |a: usize, k: usize, b: usize| v[a] + (v[b] - v[a]) * (t[k] - t[a]) / (t[b] - t[a]);
    // Noise: the excursions of lines whose neighbours are the next lines.
    let e: Vec<f64> = finite
        .windows(3)
        .filter(|w| w[2] - w[0] == 2)
        .map(|w| (v[w[1]] - chord(w[0], w[1], w[2])).abs())
        .collect();
    let margin = sigmas * robust_sigma(e) + resolution_floor(v);
    if !margin.is_finite() || finite.len() < 2 * MAX_SPIKE_LINES + 3 {
        return Found::Spikes(Vec::new());
    }
    // Candidates: far from the median of their usable neighbours.
    let h = MAX_SPIKE_LINES + 1;
    let mut candidate = vec![false; n];
    let mut window: Vec<f64> = Vec::with_capacity(2 * h);
    for (p, &i) in finite.iter().enumerate() {
        if p == 0 || p + 1 == finite.len() {
            continue;
        }
        window.clear();
        window.extend(finite[p.saturating_sub(h)..p].iter().map(|&k| v[k]));
        window.extend(finite[p + 1..(p + 1 + h).min(finite.len())].iter().map(|&k| v[k]));
        window.sort_unstable_by(f64::total_cmp);
        let m = window.len();
        let med = if m % 2 == 1 {
            window[m / 2]
        } else {
            0.5 * (window[m / 2 - 1] + window[m / 2])
        };
        let bound = physics.bound(t, finite[p - 1], i, finite[p + 1]) + margin;
        candidate[i] = (v[i] - med).abs() > bound;
    }
    // Stretches of candidates (unreadable lines inside them join them).
    let mut spikes = Vec::new();
    let mut p = 0;
    while p < finite.len() {
        if !candidate[finite[p]] {
            p += 1;
            continue;
        }
        let q0 = p;
        while p < finite.len() && candidate[finite[p]] {
            p += 1;
        }
        let lines: Vec<usize> = finite[q0..p].to_vec();
        let (Some(&a), Some(&b)) = (q0.checked_sub(1).map(|k| &finite[k]), finite.get(p)) else {
            continue; // at an end of the record: nothing to compare with
        };
        if lines.len() > MAX_SPIKE_LINES {
            return Found::Jump(largest_step(t, v, a, b + 1, physics, margin));
        }
        // It leaves the chord of its outer neighbours beyond the physics
        // (else the median only saw a fast, possible motion).
        let (mut size, mut bound) = (0.0, 0.0);
        for &k in &lines {
            let d = (v[k] - chord(a, k, b)).abs();
            if d > size {
                size = d;
                bound = physics.bound(t, a, k, b) + margin;
            }
        }
        if size <= bound {
            continue;
        }
        // And it returns: the record after continues the record before.
        let before = q0.checked_sub(2).map(|k| finite[k]);
        if !returns(t, v, before, a, b, physics, margin) {
            return Found::Jump(largest_step(t, v, a, b + 1, physics, margin));
        }
        spikes.push(Spike {
            start: lines[0],
            end: lines[lines.len() - 1] + 1,
            size,
            bound,
        });
    }
    Found::Spikes(spikes)
}

/// Whether the record at `b` continues the record up to `a` (the sample
/// before it: `before`) across a glitch between them: within a rate bound
/// of `v[a]`, or, for an acceleration bound, of the line through `before`
/// and `a` extrapolated to `b`.
fn returns(t: &[f64], v: &[f64], before: Option<usize>, a: usize, b: usize, physics: &Physics, margin: f64) -> bool {
    let span = t[b] - t[a];
    match physics {
        Physics::Rate(_) => {
            (v[b] - v[a]).abs() <= physics.bound(t, a, a, b).max(physics.bound(t, a, b, b)) + 2.0 * margin
        }
        Physics::Acceleration(acc, extra) => {
            let Some(c) = before else { return true };
            let slope = (v[a] - v[c]) / (t[a] - t[c]);
            let lo = c.saturating_sub(MAX_SPIKE_LINES);
            let hi = (b + MAX_SPIKE_LINES).min(t.len() - 1);
            let joints = extra
                .get(lo..=hi)
                .map_or(0.0, |e| e.iter().copied().fold(0.0, f64::max));
            let bound = 0.5 * acc * (t[b] - t[c]).powi(2) + 2.0 * joints + margin * (2.0 + span / (t[a] - t[c]));
            (v[b] - v[a] - slope * span).abs() <= bound
        }
    }
}

/// The largest step between consecutive finite samples of `lo..hi`, with
/// the bound a step of that length allows.
fn largest_step(t: &[f64], v: &[f64], lo: usize, hi: usize, physics: &Physics, margin: f64) -> Jump {
    let idx: Vec<usize> = (lo..hi.min(v.len())).filter(|&k| v[k].is_finite()).collect();
    let mut best = Jump {
        at: lo.min(v.len() - 1),
        from: lo,
        step: 0.0,
        bound: margin,
    };
    for w in idx.windows(2) {
        let d = (v[w[1]] - v[w[0]]).abs();
        if d > best.step {
            best = Jump {
                at: w[1],
                from: w[0],
                step: d,
                bound: physics
                    .bound(t, w[0], w[0], w[1])
                    .max(physics.bound(t, w[0], w[1], w[1]))
                    + margin,
            };
        }
    }
    best
}

/// The level test of one channel: stretches beyond `level` (plus the
/// noise margin), spikes when at most [`MAX_SPIKE_LINES`] long.
pub(super) fn level_check(v: &[f64], level: f64, sigmas: f64) -> Found {
    let n = v.len();
    let e: Vec<f64> = (1..n.saturating_sub(1))
        .filter(|&i| v[i - 1].is_finite() && v[i].is_finite() && v[i + 1].is_finite())
        .map(|i| (v[i] - 0.5 * (v[i - 1] + v[i + 1])).abs())
        .collect();
    let bound = level + sigmas * robust_sigma(e) / 1.5f64.sqrt() + resolution_floor(v);
    if !bound.is_finite() {
        return Found::Spikes(Vec::new());
    }
    let mut spikes = Vec::new();
    let mut i = 0;
    while i < n {
        if v[i].is_nan() || v[i].abs() <= bound {
            i += 1;
            continue;
        }
        let start = i;
        let mut size: f64 = 0.0;
        while i < n && v[i].abs() > bound {
            size = size.max(v[i].abs());
            i += 1;
        }
        if i - start > MAX_SPIKE_LINES || start == 0 || i == n {
            return Found::Jump(Jump {
                at: start,
                from: start.saturating_sub(1),
                step: size,
                bound,
            });
        }
        spikes.push(Spike {
            start,
            end: i,
            size,
            bound,
        });
    }
    Found::Spikes(spikes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamps(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| i as f64 * 0.01 + 0.0003 * ((i * 7919) % 13) as f64)
            .collect()
    }

    #[test]
    fn a_one_line_spike_is_found_and_a_smooth_motion_is_not() {
        let t = stamps(400);
        let mut v: Vec<f64> = t.iter().map(|t| (3.0 * t).sin()).collect();
        match chord_check(&t, &v, &Physics::Rate(10.0), 10.0) {
            Found::Spikes(s) => assert!(s.is_empty(), "{s:?}"),
            Found::Jump(j) => panic!("{j:?}"),
        }
        v[200] += 50.0;
        match chord_check(&t, &v, &Physics::Rate(10.0), 10.0) {
            Found::Spikes(s) => {
                assert_eq!(s.len(), 1);
                assert_eq!((s[0].start, s[0].end), (200, 201));
                assert!((s[0].size - 50.0).abs() < 0.01, "{s:?}");
            }
            Found::Jump(j) => panic!("{j:?}"),
        }
        // Two lines that return: one spike of two lines.
        v[201] += 50.0;
        let Found::Spikes(s) = chord_check(&t, &v, &Physics::Rate(10.0), 10.0) else {
            panic!()
        };
        assert_eq!((s[0].start, s[0].end), (200, 202));
    }

    #[test]
    fn a_jump_that_stays_cannot_be_repaired() {
        let t = stamps(400);
        let v: Vec<f64> = (0..400).map(|i| if i < 200 { 0.0 } else { 5.0 }).collect();
        match chord_check(&t, &v, &Physics::Rate(10.0), 10.0) {
            Found::Jump(j) => {
                assert_eq!((j.from, j.at), (199, 200));
                assert!((j.step - 5.0).abs() < 1e-12);
            }
            Found::Spikes(s) => panic!("{s:?}"),
        }
    }

    #[test]
    fn a_level_spike_is_found_and_a_long_excess_fails() {
        let mut v = vec![0.5; 100];
        v[50] = 30.0;
        let Found::Spikes(s) = level_check(&v, 0.9, 10.0) else {
            panic!()
        };
        assert_eq!((s[0].start, s[0].end), (50, 51));
        for x in &mut v[50..60] {
            *x = 30.0;
        }
        assert!(matches!(level_check(&v, 0.9, 10.0), Found::Jump(_)));
    }
}
