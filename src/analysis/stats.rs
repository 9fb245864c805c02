//! Per-channel comparison statistics of observed against calculated.

use super::{Channel, RunAnalysis};
use serde::Serialize;

/// Statistics of one channel of one run, over the samples where both the
/// observed and the calculated value exist.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ChannelStats {
    /// Run name.
    pub run: String,
    /// Channel id.
    pub channel: String,
    /// Unit.
    pub unit: String,
    /// Samples compared.
    pub samples: usize,
    /// RMS of the observed values.
    pub rms_observed: f64,
    /// RMS of the calculated values.
    pub rms_calculated: f64,
    /// RMS of observed − calculated.
    pub rms_difference: f64,
    /// RMS of observed − calculated before the maneuver (t < −0.05 s): the noise level.
    pub rms_difference_quiet: f64,
    /// Mean of observed − calculated.
    pub mean_difference: f64,
    /// Pearson correlation of observed and calculated (NaN if either is constant).
    pub correlation: f64,
    /// Least-squares slope of observed against calculated (NaN if calculated is constant).
    pub slope: f64,
    /// Largest |observed|, signed, and its time (s).
    pub peak_observed: f64,
    /// Time of the observed peak (s).
    pub peak_observed_t: f64,
    /// Largest |calculated|, signed.
    pub peak_calculated: f64,
    /// Time of the calculated peak (s).
    pub peak_calculated_t: f64,
}

/// Compare one channel.
pub fn channel_stats(run: &str, t: &[f64], ch: &Channel) -> ChannelStats {
    let (mut n, mut so, mut sc, mut sd, mut md) = (0usize, 0.0, 0.0, 0.0, 0.0);
    let (mut mo, mut mc) = (0.0, 0.0);
    let (mut nq, mut sq) = (0usize, 0.0);
    let mut po = (0.0f64, f64::NAN);
    let mut pc = (0.0f64, f64::NAN);
    for i in 0..t.len() {
        let (o, c) = (ch.observed[i], ch.calculated[i]);
        if !(o.is_finite() && c.is_finite()) {
            continue;
        }
        n += 1;
        so += o * o;
        sc += c * c;
        sd += (o - c) * (o - c);
        md += o - c;
        mo += o;
        mc += c;
        if t[i] < -0.05 {
            nq += 1;
            sq += (o - c) * (o - c);
        }
        if o.abs() > po.0.abs() || po.1.is_nan() {
            po = (o, t[i]);
        }
        if c.abs() > pc.0.abs() || pc.1.is_nan() {
            pc = (c, t[i]);
        }
    }
    // With no sample compared there is no statistic: NaN, never a made-up 0.
    let nf = if n == 0 { f64::NAN } else { n as f64 };
    let (mo, mc) = (mo / nf, mc / nf);
    let (mut cov, mut vo, mut vc) = (0.0, 0.0, 0.0);
    for i in 0..t.len() {
        let (o, c) = (ch.observed[i], ch.calculated[i]);
        if o.is_finite() && c.is_finite() {
            cov += (o - mo) * (c - mc);
            vo += (o - mo) * (o - mo);
            vc += (c - mc) * (c - mc);
        }
    }
    ChannelStats {
        run: run.to_string(),
        channel: ch.id.clone(),
        unit: ch.unit.clone(),
        samples: n,
        rms_observed: (so / nf).sqrt(),
        rms_calculated: (sc / nf).sqrt(),
        rms_difference: (sd / nf).sqrt(),
        rms_difference_quiet: if nq > 0 { (sq / nq as f64).sqrt() } else { f64::NAN },
        mean_difference: md / nf,
        correlation: if vo > 1e-24 * nf && vc > 1e-24 * nf {
            cov / (vo * vc).sqrt()
        } else {
            f64::NAN
        },
        slope: if vc > 1e-20 * nf { cov / vc } else { f64::NAN },
        peak_observed: po.0,
        peak_observed_t: po.1,
        peak_calculated: pc.0,
        peak_calculated_t: pc.1,
    }
}

/// Statistics of every channel of a run.
pub fn run_stats(a: &RunAnalysis) -> Vec<ChannelStats> {
    a.channels.iter().map(|c| channel_stats(&a.name, &a.t, c)).collect()
}
