//! The sensors' noise, and what it makes of each row.
//!
//! A physics check is only absolute if it knows how large its residual
//! would be with the model right. That size comes from the sensors: each
//! channel's scatter is measured on the quiet lines before the maneuver
//! (about a local straight line, so that a slow drift does not count and
//! quantised readings do), the encoders' quantisation from their
//! resolution, and the rows are then rebuilt with a fresh draw of that
//! noise added to every channel: the change of each row is a draw of its
//! noise, whatever the row's algebra. The checks compare the fitted
//! residual with this, so an effect that acts all the time (a tether, a
//! tilt, a thrust error) fails its check even though it is present before
//! the maneuver as much as during it.

use crate::diagnose::rows::RunSignals;
use crate::rng::Rng;
use crate::stats::linfit::local_line_noise;
use serde::Serialize;

/// The noise of each channel of a run (SI).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorNoise {
    /// Camera base position x, y (m) and attitude (rad).
    pub vision: [f64; 3],
    /// Gyro (rad/s).
    pub gyro: f64,
    /// Accelerometer x, y (m/s²).
    pub accel: [f64; 2],
    /// Per free joint: the encoder's resolution (rad).
    pub encoder_lsb: Vec<f64>,
    /// Per free joint: the encoder reading's error (rad), quantisation
    /// included: at least the resolution's uniform error, more when the
    /// readings scatter about a local fit during the motion.
    pub encoder: Vec<f64>,
    /// Per free joint: the current reading's scatter (A).
    pub current: Vec<f64>,
}

/// The smallest non-zero step between readings.
/// A step counts above 1e-12 (in the reading's unit); 0 when there is none.
pub fn resolution(v: &[f64]) -> f64 {
    crate::stats::robust::smallest_step(v, false, |d, _| d.is_finite() && d > 1e-12)
        .0
        .unwrap_or(0.0)
}

/// Lines per local line fit.
const LOCAL: usize = 10;

impl SensorNoise {
    /// Measure the noise on lines `quiet` of a run's signals.
    pub fn measure(s: &RunSignals, quiet: std::ops::Range<usize>) -> SensorNoise {
        let q = quiet.start.min(s.t.len())..quiet.end.min(s.t.len());
        let scatter = |v: &[f64]| {
            let x = local_line_noise(&v[q.clone()], LOCAL);
            if x.is_finite() { x } else { 0.0 }
        };
        SensorNoise {
            vision: [scatter(&s.base[0]), scatter(&s.base[1]), scatter(&s.base[2])],
            gyro: scatter(&s.gyro),
            accel: [scatter(&s.accel[0]), scatter(&s.accel[1])],
            encoder_lsb: s.q.iter().map(|v| resolution(v)).collect(),
            encoder: s
                .q
                .iter()
                .map(|v| (resolution(v) / 12f64.sqrt()).max(local_quadratic_noise(v)))
                .collect(),
            current: s.current.iter().map(|v| scatter(v)).collect(),
        }
    }

    /// The signals with a fresh draw of this noise added (the encoders get
    /// a uniform error of one resolution step, as quantisation does).
    pub fn perturb(&self, s: &RunSignals, rng: &mut Rng) -> RunSignals {
        let mut o = s.clone();
        let add = |v: &mut Vec<f64>, sd: f64, rng: &mut Rng| {
            if sd > 0.0 {
                for x in v.iter_mut().filter(|x| x.is_finite()) {
                    *x += sd * rng.normal();
                }
            }
        };
        for c in 0..3 {
            add(&mut o.base[c], self.vision[c], rng);
        }
        add(&mut o.gyro, self.gyro, rng);
        for c in 0..2 {
            add(&mut o.accel[c], self.accel[c], rng);
        }
        for (k, v) in o.current.iter_mut().enumerate() {
            add(v, self.current[k], rng);
        }
        for (k, v) in o.q.iter_mut().enumerate() {
            let lsb = self.encoder_lsb[k];
            let sd = self.encoder[k];
            if sd > lsb / 12f64.sqrt() * QUANTISATION_MARGIN {
                add(v, sd, rng);
            } else if lsb > 0.0 {
                for x in v.iter_mut().filter(|x| x.is_finite()) {
                    *x += lsb * (rng.uniform() - 0.5);
                }
            }
        }
        // The rates follow the perturbed angles.
        let st = crate::signal::Stencil::new(&o.t, crate::signal::Differencing::Exact);
        o.qd = o.q.iter().map(|v| st.apply(v)).collect();
        o
    }
}

/// An encoder's noise counts as Gaussian only when it exceeds its
/// quantisation's uniform σ (lsb/√12) by this factor (5 %, a margin for
/// the noise estimate's own scatter, not a measured value); otherwise the
/// resampling redraws the quantisation.
pub const QUANTISATION_MARGIN: f64 = 1.05;

/// The scatter of a series about a local quadratic through each seven
/// consecutive readings, at the middle one: median absolute residual, as
/// a Gaussian σ (÷ 0.6745), corrected for the fit's leverage there (1/3).
/// The median ignores the few lines where the motion itself is not
/// quadratic over 60 ms (a drive switching).
pub fn local_quadratic_noise(v: &[f64]) -> f64 {
    // Residual at the middle of a least-squares quadratic through 7 equally
    // spaced points: a fixed linear combination of them.
    const W: [f64; 7] = [2.0, -3.0, -6.0, 14.0, -6.0, -3.0, 2.0];
    let norm = 21.0;
    let mut r: Vec<f64> = v
        .windows(7)
        .filter(|w| w.iter().all(|x| x.is_finite()))
        .map(|w| (w.iter().zip(W).map(|(x, c)| x * c).sum::<f64>() / norm).abs())
        .collect();
    if r.len() < 10 {
        return 0.0;
    }
    let med = crate::stats::robust::upper_median_in_place(&mut r);
    med / crate::stats::robust::NORMAL_Q3 / (1.0f64 - 1.0 / 3.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoder_noise_is_read_through_smooth_motion() {
        // A quadratic motion is fitted exactly: no noise.
        let v: Vec<f64> = (0..200)
            .map(|i| 0.5 * (i as f64 * 0.01).powi(2) + 0.3 * i as f64 * 0.01)
            .collect();
        assert!(local_quadratic_noise(&v) < 1e-12);
        // White noise on it is measured.
        let mut g = Rng::new(4);
        let w: Vec<f64> = v.iter().map(|x| x + 1e-3 * g.normal()).collect();
        let n = local_quadratic_noise(&w);
        assert!((n / 1e-3 - 1.0).abs() < 0.15, "{n}");
    }
}
