//! Scores, ranking, paired comparisons, grid optima and Monte Carlo
//! sensitivities (the definitions are in the [module docs](super)).
//!
//! * **Grid optimum**: the grid point with the lowest score; when it is
//!   interior, a parabola through it and its two neighbours (one axis), or a
//!   quadratic surface fitted by least squares to its 3 × 3 neighbourhood
//!   (two axes), gives the interpolated optimum. An optimum on the edge of
//!   the grid is reported as such: the grid should be widened.
//! * **Monte Carlo sensitivity**: each score (the total, and each channel's
//!   mean ratio) is regressed on the standardized draws zₚ = (xₚ − x̄ₚ)/sₚ
//!   with a quadratic in each parameter and no interactions,
//!   S ≈ b₀ + Σₚ (b₁ₚ zₚ + b₂ₚ zₚ²). The sensitivity to parameter p is the
//!   pair of score changes when p moves one standard deviation below and
//!   above its mean, Δ₋ = b₂ₚ − b₁ₚ and Δ₊ = b₂ₚ + b₁ₚ: the bars of the
//!   tornado chart. The quadratic term matters: near its optimum a
//!   parameter has no slope but a large curvature, and a linear
//!   sensitivity would call it unimportant. Where b₂ₚ > 0 the fit's minimum,
//!   x̄ₚ − sₚ b₁ₚ/(2 b₂ₚ), is the parameter value the recordings prefer.

use super::data::SweepData;
use super::variants::VariantSet;
use super::{SweepResults, VariantResult};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The channel ids of both levels, in order of first appearance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channels {
    /// Acceleration level (`cm_x`, `cm_y`, `theta_dd`, `q1_dd`, …).
    pub accel: Vec<String>,
    /// Position level (`base_x`, `base_y`, `theta`, `q1`, …).
    pub position: Vec<String>,
    /// Whether each position channel enters the score (not the joint angles
    /// a fitted torque law was fitted to).
    pub position_scored: Vec<bool>,
}

/// The score of one variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantScore {
    /// Variant index.
    pub index: usize,
    /// S_v: mean over runs of the run scores (lower is better; nominal = 1).
    pub score: f64,
    /// Acceleration level alone, mean_r A_vr (NaN when it did not run).
    pub accel: f64,
    /// Position level alone, mean_r P_vr (NaN when it did not run).
    pub position: f64,
    /// S_vr per run (NaN for a run that no level could score).
    pub per_run: Vec<f64>,
    /// Per acceleration channel, the mean ratio over the runs that have it.
    pub accel_channels: Vec<f64>,
    /// Per acceleration channel, the mean correlation over the runs.
    pub correlation: Vec<f64>,
    /// Per position channel, the mean ratio over the runs that have it.
    pub position_channels: Vec<f64>,
    /// Rank, 1 = best.
    pub rank: usize,
    /// Every run reused the nominal's results: the variant does not change
    /// the model of any run in these folders.
    pub same_as_nominal: bool,
    /// Problems met while evaluating it.
    pub failures: usize,
}

/// Every variant's score and the ranking.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scores {
    /// Channel ids.
    pub channels: Channels,
    /// Per variant, in variant order.
    pub variants: Vec<VariantScore>,
    /// Variant indices, best first.
    pub ranking: Vec<usize>,
    /// The position weight w used (0 or 1 when only one level ran).
    pub weight: f64,
}

/// The ratio e_v / e_0: `None` when the nominal's error is unusable, +∞
/// when the variant's is.
fn ratio(e: f64, e0: f64) -> Option<f64> {
    if !(e0.is_finite() && e0 > 0.0) {
        return None;
    }
    Some(if e.is_finite() { e / e0 } else { f64::INFINITY })
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x;
        n += 1;
    }
    if n == 0 { f64::NAN } else { s / n as f64 }
}

/// Score every variant and rank them.
pub fn score(set: &VariantSet, data: &SweepData, res: &SweepResults) -> Scores {
    let mut channels = Channels {
        accel: Vec::new(),
        position: Vec::new(),
        position_scored: Vec::new(),
    };
    let mut accel_ids: Vec<Vec<usize>> = Vec::new();
    let mut pos_ids: Vec<Vec<usize>> = Vec::new();
    for (r, run) in data.runs.iter().enumerate() {
        let mut ids = Vec::new();
        if res.layout.accel[r].1 > 0 {
            for c in run.accel.channel_ids() {
                ids.push(intern(&mut channels.accel, c));
            }
        }
        accel_ids.push(ids);
        let mut ids = Vec::new();
        if let (Some(p), true) = (&run.position, res.layout.position[r].1 > 0) {
            for (c, &sc) in p.channels.iter().zip(&p.scored) {
                let k = intern(&mut channels.position, c.clone());
                if channels.position_scored.len() <= k {
                    channels.position_scored.push(sc);
                }
                ids.push(k);
            }
        }
        pos_ids.push(ids);
    }
    let both = res.options.accel && res.options.position;
    let w = if both {
        res.options.position_weight
    } else if res.options.position {
        1.0
    } else {
        0.0
    };
    let nominal = &res.variants[set.nominal];
    let mut variants: Vec<VariantScore> = res
        .variants
        .iter()
        .enumerate()
        .map(|(i, v)| score_one(i, v, nominal, data, res, &channels, &accel_ids, &pos_ids, w))
        .collect();
    let mut ranking: Vec<usize> = (0..variants.len()).collect();
    ranking.sort_by(|&a, &b| {
        let (x, y) = (variants[a].score, variants[b].score);
        let key = |s: f64| if s.is_nan() { f64::INFINITY } else { s };
        key(x).total_cmp(&key(y)).then(a.cmp(&b))
    });
    for (k, &i) in ranking.iter().enumerate() {
        variants[i].rank = k + 1;
    }
    Scores {
        channels,
        variants,
        ranking,
        weight: w,
    }
}

fn intern(list: &mut Vec<String>, id: String) -> usize {
    match list.iter().position(|c| *c == id) {
        Some(i) => i,
        None => {
            list.push(id);
            list.len() - 1
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn score_one(
    index: usize,
    v: &VariantResult,
    nominal: &VariantResult,
    data: &SweepData,
    res: &SweepResults,
    channels: &Channels,
    accel_ids: &[Vec<usize>],
    pos_ids: &[Vec<usize>],
    w: f64,
) -> VariantScore {
    let mut per_run = Vec::with_capacity(data.runs.len());
    let (mut a_runs, mut p_runs) = (Vec::new(), Vec::new());
    let mut ach: Vec<Vec<f64>> = vec![Vec::new(); channels.accel.len()];
    let mut corr: Vec<Vec<f64>> = vec![Vec::new(); channels.accel.len()];
    let mut pch: Vec<Vec<f64>> = vec![Vec::new(); channels.position.len()];
    for r in 0..data.runs.len() {
        let (o, n) = res.layout.accel[r];
        let mut a = Vec::new();
        for k in 0..n {
            if let Some(x) = ratio(v.accel[o + k].rms_difference, nominal.accel[o + k].rms_difference) {
                a.push(x);
                ach[accel_ids[r][k]].push(x);
            }
            let c = v.accel[o + k].correlation;
            if c.is_finite() {
                corr[accel_ids[r][k]].push(c);
            }
        }
        let (o, n) = res.layout.position[r];
        let mut p = Vec::new();
        for k in 0..n {
            if let Some(x) = ratio(v.position[o + k], nominal.position[o + k]) {
                if channels.position_scored[pos_ids[r][k]] {
                    p.push(x);
                }
                pch[pos_ids[r][k]].push(x);
            }
        }
        let a = mean(a.into_iter());
        let p = mean(p.into_iter());
        if !a.is_nan() {
            a_runs.push(a);
        }
        if !p.is_nan() {
            p_runs.push(p);
        }
        per_run.push(match (a.is_nan(), p.is_nan()) {
            (false, false) => (1.0 - w) * a + w * p,
            (false, true) => a,
            (true, false) => p,
            (true, true) => f64::NAN,
        });
    }
    let score = if v.failures.is_empty() {
        mean(per_run.iter().copied().filter(|x| !x.is_nan()))
    } else {
        f64::INFINITY
    };
    VariantScore {
        index,
        score,
        accel: mean(a_runs.into_iter()),
        position: mean(p_runs.into_iter()),
        per_run,
        accel_channels: ach.into_iter().map(|v| mean(v.into_iter())).collect(),
        correlation: corr.into_iter().map(|v| mean(v.into_iter())).collect(),
        position_channels: pch.into_iter().map(|v| mean(v.into_iter())).collect(),
        rank: 0,
        same_as_nominal: v.evaluated == 0 && v.failures.is_empty(),
        failures: v.failures.len(),
    }
}

/// The paired comparison of variant `a` with variant `b` over the runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Variant a.
    pub a: usize,
    /// Variant b.
    pub b: usize,
    /// mean_r (S_ar − S_br): negative when a is better.
    pub diff: f64,
    /// Its standard error over the runs.
    pub se: f64,
    /// Runs on which a scores lower than b.
    pub better: usize,
    /// Runs on which a scores higher than b.
    pub worse: usize,
    /// Runs compared.
    pub runs: usize,
}

/// Compare two variants run by run.
pub fn compare(scores: &Scores, a: usize, b: usize) -> Comparison {
    let d: Vec<f64> = scores.variants[a]
        .per_run
        .iter()
        .zip(&scores.variants[b].per_run)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| x - y)
        .collect();
    let n = d.len();
    let m = mean(d.iter().copied());
    let se = if n > 1 {
        (d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64 / n as f64).sqrt()
    } else {
        f64::NAN
    };
    Comparison {
        a,
        b,
        diff: m,
        se,
        better: d.iter().filter(|x| **x < 0.0).count(),
        worse: d.iter().filter(|x| **x > 0.0).count(),
        runs: n,
    }
}

/// The optimum of a sampled curve or surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Optimum {
    /// Parameter value(s) at the optimum (interpolated when `interpolated`).
    pub at: Vec<f64>,
    /// The score there (interpolated).
    pub score: f64,
    /// The best grid point (values).
    pub grid_point: Vec<f64>,
    /// The score at the best grid point.
    pub grid_score: f64,
    /// Interpolated between grid points.
    pub interpolated: bool,
    /// The best grid point is on the edge of the grid.
    pub at_edge: bool,
}

/// The vertex of the parabola through three points, if it is a minimum.
pub fn parabola_vertex(x: [f64; 3], y: [f64; 3]) -> Option<(f64, f64)> {
    let d = (x[0] - x[1]) * (x[0] - x[2]) * (x[1] - x[2]);
    if d == 0.0 || !y.iter().all(|v| v.is_finite()) {
        return None;
    }
    let a = (x[2] * (y[1] - y[0]) + x[1] * (y[0] - y[2]) + x[0] * (y[2] - y[1])) / d;
    let b = (x[2] * x[2] * (y[0] - y[1]) + x[1] * x[1] * (y[2] - y[0]) + x[0] * x[0] * (y[1] - y[2])) / d;
    if a <= 0.0 {
        return None;
    }
    let c = y[0] - a * x[0] * x[0] - b * x[0];
    let xv = (-b / (2.0 * a)).clamp(x[0].min(x[2]), x[0].max(x[2]));
    Some((xv, a * xv * xv + b * xv + c))
}

/// The optimum of y(x) sampled at `x` (any order).
pub fn optimum_1d(x: &[f64], y: &[f64]) -> Option<Optimum> {
    let mut idx: Vec<usize> = (0..x.len()).filter(|&i| !y[i].is_nan()).collect();
    if idx.is_empty() {
        return None;
    }
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let best = (0..idx.len())
        .min_by(|&a, &b| y[idx[a]].total_cmp(&y[idx[b]]).then(a.cmp(&b)))
        .unwrap_or(0);
    let (gx, gy) = (x[idx[best]], y[idx[best]]);
    let at_edge = best == 0 || best + 1 == idx.len();
    let mut out = Optimum {
        at: vec![gx],
        score: gy,
        grid_point: vec![gx],
        grid_score: gy,
        interpolated: false,
        at_edge,
    };
    if !at_edge {
        let (a, b, c) = (idx[best - 1], idx[best], idx[best + 1]);
        if let Some((xv, yv)) = parabola_vertex([x[a], x[b], x[c]], [y[a], y[b], y[c]]) {
            out.at = vec![xv];
            out.score = yv.min(gy);
            out.interpolated = true;
        }
    }
    Some(out)
}

/// The optimum of z(x, y) on a grid: `z[i * ny + j]` at (`x[i]`, `y[j]`).
pub fn optimum_2d(x: &[f64], y: &[f64], z: &[f64]) -> Option<Optimum> {
    let (nx, ny) = (x.len(), y.len());
    let mut ix: Vec<usize> = (0..nx).collect();
    ix.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut iy: Vec<usize> = (0..ny).collect();
    iy.sort_by(|&a, &b| y[a].total_cmp(&y[b]));
    let at = |a: usize, b: usize| z[ix[a] * ny + iy[b]];
    let mut best: Option<(usize, usize)> = None;
    for a in 0..nx {
        for b in 0..ny {
            let v = at(a, b);
            if v.is_nan() {
                continue;
            }
            if best.is_none_or(|(p, q)| v < at(p, q)) {
                best = Some((a, b));
            }
        }
    }
    let (a, b) = best?;
    let (gx, gy, gz) = (x[ix[a]], y[iy[b]], at(a, b));
    let at_edge = a == 0 || b == 0 || a + 1 == nx || b + 1 == ny;
    let mut out = Optimum {
        at: vec![gx, gy],
        score: gz,
        grid_point: vec![gx, gy],
        grid_score: gz,
        interpolated: false,
        at_edge,
    };
    if at_edge {
        return Some(out);
    }
    // Quadratic surface on the 3×3 neighbourhood, in local coordinates
    // scaled to the neighbour spacing.
    let (sx, sy) = (0.5 * (x[ix[a + 1]] - x[ix[a - 1]]), 0.5 * (y[iy[b + 1]] - y[iy[b - 1]]));
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    for da in 0..3 {
        for db in 0..3 {
            let v = at(a + da - 1, b + db - 1);
            if !v.is_finite() {
                return Some(out);
            }
            let u = (x[ix[a + da - 1]] - gx) / sx;
            let w = (y[iy[b + db - 1]] - gy) / sy;
            rows.extend_from_slice(&[1.0, u, w, u * u, u * w, w * w]);
            rhs.push(v);
        }
    }
    let m = DMatrix::from_row_slice(9, 6, &rows);
    let Some(c) = (m.transpose() * &m)
        .cholesky()
        .map(|ch| ch.solve(&(m.transpose() * DVector::from_vec(rhs))))
    else {
        return Some(out);
    };
    let (h11, h12, h22) = (2.0 * c[3], c[4], 2.0 * c[5]);
    let det = h11 * h22 - h12 * h12;
    if h11 <= 0.0 || det <= 0.0 {
        return Some(out);
    }
    let u = (-c[1] * h22 + c[2] * h12) / det;
    let w = (-c[2] * h11 + c[1] * h12) / det;
    if u.abs() > 1.0 || w.abs() > 1.0 {
        return Some(out);
    }
    let zv = c[0] + c[1] * u + c[2] * w + c[3] * u * u + c[4] * u * w + c[5] * w * w;
    out.at = vec![gx + u * sx, gy + w * sy];
    out.score = zv.min(gz);
    out.interpolated = true;
    Some(out)
}

/// The optimum of one channel over a grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelOptimum {
    /// `accel` or `position`.
    pub level: String,
    /// Channel id.
    pub channel: String,
    /// Its optimum.
    pub optimum: Option<Optimum>,
    /// Lowest and highest mean ratio over the grid: how much this channel's
    /// fit depends on the swept parameter(s).
    pub min: f64,
    /// Highest.
    pub max: f64,
}

/// The analysis of one grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridAnalysis {
    /// Index into the variant set's grids.
    pub grid: usize,
    /// Optimum of the total score.
    pub optimum: Option<Optimum>,
    /// The best grid point's variant.
    pub best: usize,
    /// Per channel.
    pub channels: Vec<ChannelOptimum>,
}

fn grid_optimum(set: &VariantSet, g: usize, y: &[f64]) -> Option<Optimum> {
    let gs = &set.grids[g];
    if gs.keys.len() == 1 {
        optimum_1d(&gs.values[0], y)
    } else {
        optimum_2d(&gs.values[0], &gs.values[1], y)
    }
}

/// Optima of every grid, for the total and for each channel.
pub fn grids(set: &VariantSet, scores: &Scores) -> Vec<GridAnalysis> {
    (0..set.grids.len())
        .map(|g| {
            let idx = &set.grids[g].variants;
            let total: Vec<f64> = idx.iter().map(|&i| finite_or_nan(scores.variants[i].score)).collect();
            let best = idx
                .iter()
                .copied()
                .min_by(|&a, &b| scores.variants[a].rank.cmp(&scores.variants[b].rank))
                .unwrap_or(set.nominal);
            let mut channels = Vec::new();
            for (level, ids) in [
                ("accel", &scores.channels.accel),
                ("position", &scores.channels.position),
            ] {
                for (c, id) in ids.iter().enumerate() {
                    let y: Vec<f64> = idx
                        .iter()
                        .map(|&i| {
                            let v = &scores.variants[i];
                            finite_or_nan(if level == "accel" {
                                v.accel_channels[c]
                            } else {
                                v.position_channels[c]
                            })
                        })
                        .collect();
                    let fin: Vec<f64> = y.iter().copied().filter(|v| v.is_finite()).collect();
                    channels.push(ChannelOptimum {
                        level: level.into(),
                        channel: id.clone(),
                        optimum: grid_optimum(set, g, &y),
                        min: fin.iter().copied().fold(f64::INFINITY, f64::min),
                        max: fin.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    });
                }
            }
            GridAnalysis {
                grid: g,
                optimum: grid_optimum(set, g, &total),
                best,
                channels,
            }
        })
        .collect()
}

fn finite_or_nan(x: f64) -> f64 {
    if x.is_finite() { x } else { f64::NAN }
}

/// Score changes when a parameter moves one standard deviation below and
/// above its mean (from the quadratic fit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Effect {
    /// Δ₋ = b₂ − b₁.
    pub minus: f64,
    /// Δ₊ = b₂ + b₁.
    pub plus: f64,
    /// The fit's minimum in parameter units, when the fit curves up and the
    /// minimum lies within three standard deviations of the mean.
    pub optimum: Option<f64>,
}

impl Effect {
    /// The larger |Δ|.
    pub fn size(&self) -> f64 {
        self.minus.abs().max(self.plus.abs())
    }
}

/// The sensitivity of every score to one Monte Carlo parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McSensitivity {
    /// The key.
    pub key: String,
    /// Its nominal value.
    pub nominal: f64,
    /// Mean of the draws used.
    pub mean: f64,
    /// Standard deviation of the draws used.
    pub sd: f64,
    /// On the total score.
    pub total: Effect,
    /// On each acceleration channel's mean ratio.
    pub accel: Vec<Effect>,
    /// On each position channel's mean ratio.
    pub position: Vec<Effect>,
}

/// The analysis of the Monte Carlo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McAnalysis {
    /// Draws with a finite score (used in the regressions).
    pub used: usize,
    /// Per parameter, in file order.
    pub params: Vec<McSensitivity>,
    /// R² of the total score's fit.
    pub r2: f64,
    /// The best draw.
    pub best: usize,
    /// Why the sensitivities are missing, if they are.
    pub note: Option<String>,
}

/// Least squares of y on [1, z, z²] per parameter: returns (b, R²).
fn quad_fit(z: &[Vec<f64>], y: &[f64]) -> Option<(Vec<f64>, f64)> {
    let p = z.len();
    let k = 1 + 2 * p;
    let n = y.len();
    if n <= k + 2 {
        return None;
    }
    let mut ata = DMatrix::<f64>::zeros(k, k);
    let mut aty = DVector::<f64>::zeros(k);
    let mut row = vec![0.0; k];
    for i in 0..n {
        row[0] = 1.0;
        for j in 0..p {
            row[1 + j] = z[j][i];
            row[1 + p + j] = z[j][i] * z[j][i];
        }
        for a in 0..k {
            aty[a] += row[a] * y[i];
            for b in 0..k {
                ata[(a, b)] += row[a] * row[b];
            }
        }
    }
    let b = ata.clone().cholesky()?.solve(&aty);
    let my = y.iter().sum::<f64>() / n as f64;
    let (mut ss, mut st) = (0.0, 0.0);
    for i in 0..n {
        let mut f = b[0];
        for j in 0..p {
            f += b[1 + j] * z[j][i] + b[1 + p + j] * z[j][i] * z[j][i];
        }
        ss += (y[i] - f) * (y[i] - f);
        st += (y[i] - my) * (y[i] - my);
    }
    Some((
        b.iter().copied().collect(),
        if st > 0.0 { 1.0 - ss / st } else { f64::NAN },
    ))
}

/// Sensitivities of the Monte Carlo, if the file has one.
pub fn monte_carlo(set: &VariantSet, scores: &Scores) -> Option<McAnalysis> {
    let mc = set.monte_carlo.as_ref()?;
    let used: Vec<usize> = mc
        .variants
        .iter()
        .copied()
        .filter(|&i| scores.variants[i].score.is_finite())
        .collect();
    let best = mc
        .variants
        .iter()
        .copied()
        .min_by(|&a, &b| scores.variants[a].rank.cmp(&scores.variants[b].rank))
        .unwrap_or(set.nominal);
    let p = mc.params.len();
    let n = used.len();
    let mut means = vec![0.0; p];
    let mut sds = vec![0.0; p];
    for j in 0..p {
        let xs: Vec<f64> = used.iter().map(|&i| set.variants[i].coords[j]).collect();
        means[j] = mean(xs.iter().copied());
        sds[j] = if n > 1 {
            (xs.iter().map(|x| (x - means[j]).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            f64::NAN
        };
    }
    let empty = |note: String| McAnalysis {
        used: n,
        params: Vec::new(),
        r2: f64::NAN,
        best,
        note: Some(note),
    };
    if n <= 2 * p + 3 {
        return Some(empty(format!(
            "{n} usable draws: the sensitivities need more than {} (2 per parameter + 3)",
            2 * p + 3
        )));
    }
    if sds.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Some(empty("a parameter did not vary across the draws".into()));
    }
    let z: Vec<Vec<f64>> = (0..p)
        .map(|j| {
            used.iter()
                .map(|&i| (set.variants[i].coords[j] - means[j]) / sds[j])
                .collect()
        })
        .collect();
    let effects = |y: Vec<f64>| -> Option<(Vec<Effect>, f64)> {
        let (b, r2) = quad_fit(&z, &y)?;
        let e = (0..p)
            .map(|j| {
                let (b1, b2) = (b[1 + j], b[1 + p + j]);
                let optimum = if b2 > 0.0 {
                    let zs = -b1 / (2.0 * b2);
                    (zs.abs() <= 3.0).then(|| means[j] + zs * sds[j])
                } else {
                    None
                };
                Effect {
                    minus: b2 - b1,
                    plus: b2 + b1,
                    optimum,
                }
            })
            .collect();
        Some((e, r2))
    };
    let y_total: Vec<f64> = used.iter().map(|&i| scores.variants[i].score).collect();
    let Some((total, r2)) = effects(y_total) else {
        return Some(empty("the regression of the score on the draws is singular".into()));
    };
    let nan = Effect {
        minus: f64::NAN,
        plus: f64::NAN,
        optimum: None,
    };
    let per_channel = |get: &dyn Fn(usize) -> f64| -> Vec<Effect> {
        let y: Vec<f64> = used.iter().map(|&i| get(i)).collect();
        if y.iter().all(|v| v.is_finite()) {
            effects(y).map(|e| e.0).unwrap_or_else(|| vec![nan; p])
        } else {
            vec![nan; p]
        }
    };
    let accel: Vec<Vec<Effect>> = (0..scores.channels.accel.len())
        .map(|c| per_channel(&|i| scores.variants[i].accel_channels[c]))
        .collect();
    let position: Vec<Vec<Effect>> = (0..scores.channels.position.len())
        .map(|c| per_channel(&|i| scores.variants[i].position_channels[c]))
        .collect();
    let params = (0..p)
        .map(|j| McSensitivity {
            key: mc.params[j].key.clone(),
            nominal: mc.params[j].nominal,
            mean: means[j],
            sd: sds[j],
            total: total[j],
            accel: accel.iter().map(|e| e[j]).collect(),
            position: position.iter().map(|e| e[j]).collect(),
        })
        .collect();
    Some(McAnalysis {
        used: n,
        params,
        r2,
        best,
        note: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_finds_the_vertex() {
        let f = |x: f64| 2.0 * (x - 0.31).powi(2) + 0.5;
        let (xv, yv) = parabola_vertex([0.25, 0.3, 0.35], [f(0.25), f(0.3), f(0.35)]).unwrap();
        assert!((xv - 0.31).abs() < 1e-12 && (yv - 0.5).abs() < 1e-12);
        assert!(parabola_vertex([0.0, 1.0, 2.0], [0.0, 1.0, 0.0]).is_none());
    }

    #[test]
    fn optimum_1d_interpolates_and_flags_edges() {
        let x: Vec<f64> = (0..11).map(|i| 0.2 + 0.02 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|x| (x - 0.301).powi(2)).collect();
        let o = optimum_1d(&x, &y).unwrap();
        assert!(o.interpolated && !o.at_edge && (o.at[0] - 0.301).abs() < 1e-9, "{o:?}");
        let y: Vec<f64> = x.to_vec();
        assert!(optimum_1d(&x, &y).unwrap().at_edge);
    }

    #[test]
    fn optimum_2d_fits_a_tilted_bowl() {
        let x: Vec<f64> = (0..7).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = (0..5).map(|i| 10.0 + i as f64).collect();
        let f = |a: f64, b: f64| (a - 0.33).powi(2) * 4.0 + 0.1 * (a - 0.33) * (b - 12.2) + 0.05 * (b - 12.2).powi(2);
        let z: Vec<f64> = x.iter().flat_map(|&a| y.iter().map(move |&b| f(a, b))).collect();
        let o = optimum_2d(&x, &y, &z).unwrap();
        assert!(o.interpolated, "{o:?}");
        assert!((o.at[0] - 0.33).abs() < 1e-9 && (o.at[1] - 12.2).abs() < 1e-9, "{o:?}");
    }
}
