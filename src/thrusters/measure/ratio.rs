//! The delivered/commanded ratio fitted over windows: sums, per-block
//! intercepts, the comparison of alternatives, the spread.

use crate::rng::Rng;
use serde::Serialize;

/// One comparison (acceleration, or velocity change) of one run, or pooled.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RatioFit {
    /// Unit of the compared values (`m/s²` or `m/s`).
    pub unit: String,
    /// Delivered / commanded: the slope of observed on commanded, x and y
    /// pooled, at the delay below.
    pub ratio: f64,
    /// Its standard error (block bootstrap within a run; jackknife over
    /// runs when pooled).
    pub ratio_sigma: f64,
    /// The delay of observed behind commanded the ratio is taken at (s).
    pub delay_s: f64,
    /// Its standard error (s); NaN where the delay was not searched.
    pub delay_sigma_s: f64,
    /// The ratio at zero delay.
    pub ratio_at_zero_delay: f64,
    /// RMS of observed − (ratio × commanded + intercepts).
    pub residual_rms: f64,
    /// RMS of the observed values about their block means.
    pub observed_rms: f64,
    /// RMS of the commanded values about their block means.
    pub commanded_rms: f64,
    /// Share of the observed variance (about the block means) the command explains.
    pub explained: f64,
    /// RMS of the per-block intercepts: the steady part the command does not explain.
    pub intercept_rms: f64,
    /// Values compared (x and y counted apart).
    pub values: usize,
    /// Blocks (or runs, when pooled) they fall in.
    pub units: usize,
}

/// Sums of one block and axis at one delay.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Sums {
    pub(super) n: f64,
    pub(super) o: f64,
    pub(super) c: f64,
    pub(super) oo: f64,
    pub(super) oc: f64,
    pub(super) cc: f64,
}

impl Sums {
    pub(super) fn add(&mut self, o: f64, c: f64) {
        self.n += 1.0;
        self.o += o;
        self.c += c;
        self.oo += o * o;
        self.oc += o * c;
        self.cc += c * c;
    }

    /// Centred on the block's means.
    pub(super) fn centred(&self) -> Centred {
        if self.n < 2.0 {
            return Centred::default();
        }
        Centred {
            n: self.n,
            sxy: self.oc - self.o * self.c / self.n,
            sxx: self.cc - self.c * self.c / self.n,
            syy: self.oo - self.o * self.o / self.n,
        }
    }
}

/// Centred cross-products, to be summed over blocks, axes and runs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Centred {
    pub(super) n: f64,
    pub(super) sxy: f64,
    pub(super) sxx: f64,
    pub(super) syy: f64,
}

impl std::ops::AddAssign for Centred {
    fn add_assign(&mut self, o: Centred) {
        self.n += o.n;
        self.sxy += o.sxy;
        self.sxx += o.sxx;
        self.syy += o.syy;
    }
}

impl Centred {
    pub(super) fn slope(&self) -> f64 {
        if self.sxx > 0.0 { self.sxy / self.sxx } else { f64::NAN }
    }

    pub(super) fn rss(&self) -> f64 {
        if self.sxx > 0.0 {
            (self.syy - self.sxy * self.sxy / self.sxx).max(0.0)
        } else {
            self.syy
        }
    }
}

/// A comparison's sums: `raw[unit][delay][axis]`, a unit being a block of
/// one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Comparison {
    pub(super) raw: Vec<Vec<[Sums; 2]>>,
}

impl Comparison {
    /// Centred sums per unit and delay (the two axes centred apart, then added).
    pub(super) fn centred(&self) -> Vec<Vec<Centred>> {
        self.raw
            .iter()
            .map(|b| {
                b.iter()
                    .map(|ax| {
                        let mut c = ax[0].centred();
                        c += ax[1].centred();
                        c
                    })
                    .collect()
            })
            .collect()
    }

    /// RMS of the per-unit, per-axis intercepts at delay `d` and slope `k`.
    pub(super) fn intercept_rms(&self, d: usize, k: f64) -> f64 {
        let (mut s, mut n) = (0.0, 0.0);
        for b in &self.raw {
            for ax in &b[d] {
                if ax.n >= 2.0 {
                    let i = (ax.o - k * ax.c) / ax.n;
                    s += i * i;
                    n += 1.0;
                }
            }
        }
        if n > 0.0 { (s / n).sqrt() } else { f64::NAN }
    }
}

/// The best delay of summed units (least residual), or the `fixed` one.
pub(super) fn best(
    units: &[Vec<Centred>],
    pick: impl Iterator<Item = usize>,
    n_delays: usize,
    fixed: Option<usize>,
) -> (usize, Vec<Centred>) {
    let mut tot = vec![Centred::default(); n_delays];
    for u in pick {
        for (t, c) in tot.iter_mut().zip(&units[u]) {
            *t += *c;
        }
    }
    let d = fixed.unwrap_or_else(|| {
        (0..n_delays)
            .filter(|&d| tot[d].sxx > 0.0)
            .min_by(|&a, &b| tot[a].rss().total_cmp(&tot[b].rss()))
            .unwrap_or(0)
    });
    (d, tot)
}

pub(super) fn std_dev(v: &[f64]) -> f64 {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// How σ is found from the units.
#[derive(Debug, Clone, Copy)]
pub(super) enum Spread {
    /// Bootstrap of the units (blocks), `n` resamplings.
    Bootstrap(usize, u64),
    /// Jackknife over the units (runs).
    Jackknife,
}

/// Below this RMS about the block means (m/s², or m/s for the velocity
/// change) the command does not vary: rounding, not a signal to fit.
pub(super) const MIN_COMMANDED_RMS: f64 = 1e-7;

/// Fit a comparison: ratio, delay, their σ and the residual statistics.
pub(super) fn fit(
    cmp: &Comparison,
    units: &[Vec<Centred>],
    delays: &[f64],
    fixed: Option<usize>,
    spread: Spread,
    unit: &str,
) -> Option<(RatioFit, usize)> {
    let nu = units.len();
    let nd = delays.len();
    if nu == 0 || nd == 0 {
        return None;
    }
    let (d, tot) = best(units, 0..nu, nd, fixed);
    let c = tot[d];
    if c.sxx.is_nan() || c.sxx <= c.n * MIN_COMMANDED_RMS * MIN_COMMANDED_RMS || c.n < 3.0 {
        return None;
    }
    let k = c.slope();
    let (ks, ds): (Vec<f64>, Vec<f64>) = match spread {
        Spread::Bootstrap(n, seed) => {
            let mut rng = Rng::new(seed);
            (0..n)
                .map(|_| {
                    let pick: Vec<usize> = (0..nu)
                        .map(|_| ((rng.uniform() * nu as f64) as usize).min(nu - 1))
                        .collect();
                    let (bd, bt) = best(units, pick.into_iter(), nd, fixed);
                    (bt[bd].slope(), delays[bd])
                })
                .unzip()
        }
        Spread::Jackknife => (0..nu)
            .map(|leave| {
                let (bd, bt) = best(units, (0..nu).filter(|&u| u != leave), nd, fixed);
                (bt[bd].slope(), delays[bd])
            })
            .unzip(),
    };
    let scale = match spread {
        Spread::Bootstrap(..) => 1.0,
        Spread::Jackknife => (nu as f64 - 1.0) / (nu as f64).sqrt().max(1.0),
    };
    // The jackknife's σ is √((n−1)/n Σ(θ₋ᵢ − θ̄)²) = (n−1)/√n × sd(θ₋ᵢ).
    let sigma = |v: &[f64]| {
        if nu < 2 { f64::NAN } else { scale * std_dev(v) }
    };
    let zero = best(units, 0..nu, nd, Some(0)).1[0];
    Some((
        RatioFit {
            unit: unit.into(),
            ratio: k,
            ratio_sigma: sigma(&ks),
            delay_s: delays[d],
            delay_sigma_s: if fixed.is_some() { f64::NAN } else { sigma(&ds) },
            ratio_at_zero_delay: zero.slope(),
            residual_rms: (c.rss() / c.n).sqrt(),
            observed_rms: (c.syy / c.n).sqrt(),
            commanded_rms: (c.sxx / c.n).sqrt(),
            explained: if c.syy > 0.0 { 1.0 - c.rss() / c.syy } else { f64::NAN },
            intercept_rms: cmp.intercept_rms(d, k),
            values: c.n as usize,
            units: nu,
        },
        d,
    ))
}
