//! The chapter-4 analysis split in two (issue 7, parameter sweeps): what
//! depends on the recording alone, done once per run ([`PreparedRun::new`]),
//! and what depends on the vehicle parameters, done once per parameter
//! variant ([`PreparedRun::fits`], [`PreparedRun::channels`]).
//!
//! Recording only (once): the realigned time, the five-point differences
//! q̇, q̈ (from the unfiltered q̇) and θ̈ (from the gyro rate), the mask at the
//! command line, and the observed angular channels θ̈, q̈ with their filter.
//!
//! Parameters (per variant), at every sample: H⁺ and C⁺ at the measured
//! (q, θ̇, q̇), τ = k_τ·i, the thrusters through J⁺ᵀ, the calculated
//! ü = H⁺⁻¹([0; τ] + J_S⁺ᵀ[f; n] − C⁺), and the observed system-CM
//! acceleration ⁰ẍ_cm = a_IMU − ⁰ρ̈_IMU (the IMU point's acceleration about
//! the system CM depends on the barycentric vectors); then the filter on the
//! observed CM channels and on every calculated channel.
//!
//! The arithmetic is the same, in the same order, as [`super::analyze_run`],
//! so that a prepared run evaluated with the run's own model gives the same
//! numbers (tests/suite/sweep.rs checks it).

use super::{AnalysisError, AnalysisOptions, Channel, FilterStage};
use crate::math::Vec2;
use crate::model::{MAX_BODIES, MAX_JOINTS, Model, Workspace};
use crate::recording::Recording;
use serde::Serialize;
use std::path::PathBuf;

/// The comparison of one channel of one run over the samples where both the
/// observed and the calculated value exist: the part of
/// [`super::stats::ChannelStats`] a sweep needs, with the same formulas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fit {
    /// Samples compared.
    pub samples: usize,
    /// RMS of observed − calculated.
    pub rms_difference: f64,
    /// Pearson correlation of observed and calculated (NaN if either is constant).
    pub correlation: f64,
    /// Least-squares slope of observed against calculated (NaN if calculated is constant).
    pub slope: f64,
}

impl Fit {
    /// A fit that could not be computed.
    pub const NAN: Fit = Fit {
        samples: 0,
        rms_difference: f64::NAN,
        correlation: f64::NAN,
        slope: f64::NAN,
    };
}

/// RMS difference, correlation and slope of `observed` against `calculated`,
/// exactly as [`super::stats::channel_stats`] computes them.
pub fn fit(observed: &[f64], calculated: &[f64]) -> Fit {
    let (mut n, mut sd, mut mo, mut mc) = (0usize, 0.0, 0.0, 0.0);
    for (&o, &c) in observed.iter().zip(calculated) {
        if !(o.is_finite() && c.is_finite()) {
            continue;
        }
        n += 1;
        sd += (o - c) * (o - c);
        mo += o;
        mc += c;
    }
    let nf = n.max(1) as f64;
    let (mo, mc) = (mo / nf, mc / nf);
    let (mut cov, mut vo, mut vc) = (0.0, 0.0, 0.0);
    for (&o, &c) in observed.iter().zip(calculated) {
        if o.is_finite() && c.is_finite() {
            cov += (o - mo) * (c - mc);
            vo += (o - mo) * (o - mo);
            vc += (c - mc) * (c - mc);
        }
    }
    Fit {
        samples: n,
        rms_difference: (sd / nf).sqrt(),
        correlation: if vo > 1e-24 * nf && vc > 1e-24 * nf {
            cov / (vo * vc).sqrt()
        } else {
            f64::NAN
        },
        slope: if vc > 1e-20 * nf { cov / vc } else { f64::NAN },
    }
}

/// One run with its parameter-independent analysis done.
#[derive(Debug, Clone)]
pub struct PreparedRun {
    /// Run name (the recording's [`Recording::name`]).
    pub name: String,
    /// Source file.
    pub source: PathBuf,
    /// Time from line 101 (s).
    pub t: Vec<f64>,
    /// 1-based indices of the free joints.
    pub free_joints: Vec<usize>,
    /// Thrusters fired when field 8 is non-zero.
    pub thrusters: Vec<u32>,
    /// The analysis options.
    pub options: AnalysisOptions,
    /// Free-joint angles `q[k][i]` (rad).
    q: Vec<Vec<f64>>,
    /// Joint rates used in the model (rad/s): differenced, filtered when the
    /// filter is on the derivatives.
    qd: Vec<Vec<f64>>,
    /// q̈ used for ⁰ρ̈ (rad/s²).
    qdd: Vec<Vec<f64>>,
    /// θ̈ used for ⁰ρ̈ (rad/s²).
    thdd: Vec<f64>,
    /// Gyro rate θ̇ (rad/s).
    gyro: Vec<f64>,
    /// Motor currents of the free joints (A).
    current: Vec<Vec<f64>>,
    /// Thrust (N).
    thrust: Vec<f64>,
    /// Accelerometer specific force, link 0 axes (m/s²).
    accel: [Vec<f64>; 2],
    /// Observed θ̈, q̈ channels as compared (filtered as the options say).
    observed_rot: Vec<Vec<f64>>,
}

/// The recorded columns the parameter-dependent part reads, borrowed from a
/// [`PreparedRun`] (for the batched sweep, [`crate::sweep`]).
#[derive(Debug, Clone, Copy)]
pub struct PreparedColumns<'a> {
    /// Free-joint angles, one column per joint (rad).
    pub q: &'a [Vec<f64>],
    /// Joint rates used in the model (rad/s).
    pub qd: &'a [Vec<f64>],
    /// q̈ used for ⁰ρ̈ (rad/s²).
    pub qdd: &'a [Vec<f64>],
    /// θ̈ used for ⁰ρ̈ (rad/s²).
    pub thdd: &'a [f64],
    /// Gyro rate θ̇ (rad/s).
    pub gyro: &'a [f64],
    /// Motor currents of the free joints (A).
    pub current: &'a [Vec<f64>],
    /// Thrust (N).
    pub thrust: &'a [f64],
    /// Accelerometer specific force, link 0 axes (m/s²).
    pub accel: [&'a [f64]; 2],
    /// Observed θ̈, q̈ channels as compared (filtered as the options say).
    pub observed_rot: &'a [Vec<f64>],
}

/// Per-thread scratch buffers of [`PreparedRun::fits`], so that a sweep
/// allocates only inside the filter.
#[derive(Debug, Default)]
pub struct Scratch {
    obs: [Vec<f64>; 2],
    calc: Vec<Vec<f64>>,
}

impl PreparedRun {
    /// Do the parameter-independent work of the analysis of `rec`. `model`
    /// is any model of the run's assembly with `locks` (it fixes the free
    /// joints and is checked against the recording as [`super::analyze_run`]
    /// does).
    pub fn new(
        model: &Model,
        locks: &[(usize, f64)],
        thrusters: &[u32],
        rec: &Recording,
        opt: &AnalysisOptions,
    ) -> Result<PreparedRun, AnalysisError> {
        let free: Vec<usize> = model.free_joints().to_vec();
        super::check_run(model, locks.len(), thrusters, rec)?;
        let len = rec.len();
        let st = crate::signal::Stencil::new(&rec.t, opt.differencing);
        let super::Derivatives { qd, qdd, thdd, .. } = super::derivatives(rec, &st, &free, opt);
        // The observed angular channels exist where the model can be
        // evaluated (all rates finite); they do not depend on the parameters.
        let n = free.len();
        let mut observed_rot = vec![vec![f64::NAN; len]; n + 1];
        for i in 0..len {
            let rates_ok = rec.gyro_rate[i].is_finite() && qd.iter().all(|v| v[i].is_finite());
            if rates_ok {
                observed_rot[0][i] = thdd[i];
                for k in 0..n {
                    observed_rot[1 + k][i] = qdd[k][i];
                }
            }
        }
        if opt.stage != FilterStage::Derivatives {
            for v in observed_rot.iter_mut() {
                *v = opt.filter.apply(v);
            }
        }
        Ok(PreparedRun {
            name: rec.name.clone(),
            source: rec.source.clone(),
            t: rec.realigned_time(),
            free_joints: free.clone(),
            thrusters: thrusters.to_vec(),
            options: *opt,
            q: free.iter().map(|&j| rec.q[j - 1].clone()).collect(),
            qd,
            qdd,
            thdd,
            gyro: rec.gyro_rate.clone(),
            current: free.iter().map(|&j| rec.current[j - 1].clone()).collect(),
            thrust: rec.thrust.clone(),
            accel: [rec.accel_x.clone(), rec.accel_y.clone()],
            observed_rot,
        })
    }

    /// Channel ids in order: `cm_x`, `cm_y`, `theta_dd`, then `q{j}_dd` per free joint.
    pub fn channel_ids(&self) -> Vec<String> {
        let mut v = vec!["cm_x".to_string(), "cm_y".into(), "theta_dd".into()];
        v.extend(self.free_joints.iter().map(|j| format!("q{j}_dd")));
        v
    }

    /// Number of compared channels, n + 3.
    pub fn n_channels(&self) -> usize {
        self.free_joints.len() + 3
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True for a run without samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The recorded columns the parameter-dependent part reads.
    pub fn columns(&self) -> PreparedColumns<'_> {
        PreparedColumns {
            q: &self.q,
            qd: &self.qd,
            qdd: &self.qdd,
            thdd: &self.thdd,
            gyro: &self.gyro,
            current: &self.current,
            thrust: &self.thrust,
            accel: [&self.accel[0], &self.accel[1]],
            observed_rot: &self.observed_rot,
        }
    }

    /// Whether `model` fits this run (its free joints, the thrusters the run fires).
    pub fn check(&self, model: &Model) -> Result<(), AnalysisError> {
        if model.free_joints() != self.free_joints.as_slice() {
            return Err(AnalysisError::JointCount {
                path: self.source.display().to_string(),
                expected: model.free_joints().len(),
                found: self.free_joints.len(),
            });
        }
        for id in &self.thrusters {
            if model.thruster(*id).is_none() {
                return Err(AnalysisError::NoSuchThruster { id: *id });
            }
        }
        Ok(())
    }

    /// The parameter-dependent part at every sample, into `s.obs` (observed
    /// CM x, y) and `s.calc` (every calculated channel), filtered.
    fn compute(&self, model: &Model, s: &mut Scratch) {
        let n = self.free_joints.len();
        let len = self.len();
        let opt = &self.options;
        for v in s.obs.iter_mut() {
            v.clear();
            v.resize(len, f64::NAN);
        }
        s.calc.resize_with(n + 3, Vec::new);
        for v in s.calc.iter_mut() {
            v.clear();
            v.resize(len, f64::NAN);
        }
        let mut ws = Workspace::new();
        let mut q = [0.0; MAX_JOINTS];
        let mut rates = [0.0; MAX_BODIES];
        let mut acc = [0.0; MAX_BODIES];
        let mut tau = [0.0; MAX_JOINTS];
        let kt: Vec<f64> = model.drives().iter().map(|d| d.torque_constant).collect();
        let per_thruster = 1.0 / self.thrusters.len().max(1) as f64;
        let point = if opt.lever_arm { model.imu() } else { model.body_cm(0) };
        for i in 0..len {
            for k in 0..n {
                q[k] = self.q[k][i];
                rates[k + 1] = self.qd[k][i];
                acc[k + 1] = self.qdd[k][i];
                tau[k] = kt[k] * self.current[k][i];
            }
            rates[0] = self.gyro[i];
            acc[0] = self.thdd[i];
            if !rates[..=n].iter().all(|v| v.is_finite()) {
                continue;
            }
            ws.update(model, &q[..n], &rates[..=n]);
            let mut g = model.zero_force();
            if !self.thrusters.is_empty() {
                ws.add_thrusters(model, &self.thrusters, self.thrust[i] * per_thruster, &mut g);
            }
            let a = ws.forward(model, &tau[..n], &g);
            s.calc[0][i] = a.cm.x;
            s.calc[1][i] = a.cm.y;
            for (c, v) in s.calc[2..n + 3].iter_mut().zip(a.rot()) {
                c[i] = *v;
            }
            if acc[..=n].iter().all(|v| v.is_finite()) {
                let rho = ws.acceleration(model, &point, &acc[..=n]);
                let cm = Vec2::new(self.accel[0][i], self.accel[1][i]) - rho;
                s.obs[0][i] = cm.x;
                s.obs[1][i] = cm.y;
            }
        }
        if opt.stage != FilterStage::Derivatives {
            for v in s.obs.iter_mut().chain(s.calc.iter_mut()) {
                *v = opt.filter.apply(v);
            }
        }
    }

    /// RMS difference, correlation and slope of every channel (in the order
    /// of [`channel_ids`](Self::channel_ids)) under `model`, which must be a
    /// model of this run's assembly (any parameters).
    pub fn fits(&self, model: &Model, s: &mut Scratch) -> Result<Vec<Fit>, AnalysisError> {
        self.check(model)?;
        self.compute(model, s);
        let mut out = Vec::with_capacity(self.n_channels());
        out.push(fit(&s.obs[0], &s.calc[0]));
        out.push(fit(&s.obs[1], &s.calc[1]));
        for (k, o) in self.observed_rot.iter().enumerate() {
            out.push(fit(o, &s.calc[2 + k]));
        }
        Ok(out)
    }

    /// The compared channels under `model`, as [`super::analyze_run`] gives them.
    pub fn channels(&self, model: &Model) -> Result<Vec<Channel>, AnalysisError> {
        self.check(model)?;
        let mut s = Scratch::default();
        self.compute(model, &mut s);
        let [ox, oy] = std::mem::take(&mut s.obs);
        let mut calc = std::mem::take(&mut s.calc).into_iter();
        let mut out = vec![
            Channel {
                id: "cm_x".into(),
                label: "system CM acceleration, x (link 0 frame)".into(),
                unit: "m/s²".into(),
                observed: ox,
                calculated: calc.next().unwrap_or_default(),
            },
            Channel {
                id: "cm_y".into(),
                label: "system CM acceleration, y (link 0 frame)".into(),
                unit: "m/s²".into(),
                observed: oy,
                calculated: calc.next().unwrap_or_default(),
            },
            Channel {
                id: "theta_dd".into(),
                label: "base angular acceleration θ̈".into(),
                unit: "rad/s²".into(),
                observed: self.observed_rot[0].clone(),
                calculated: calc.next().unwrap_or_default(),
            },
        ];
        for (k, &j) in self.free_joints.iter().enumerate() {
            out.push(Channel {
                id: format!("q{j}_dd"),
                label: format!("joint {j} angular acceleration q̈{j}"),
                unit: "rad/s²".into(),
                observed: self.observed_rot[1 + k].clone(),
                calculated: calc.next().unwrap_or_default(),
            });
        }
        Ok(out)
    }
}

/// The unit of a chapter-4 channel id.
pub fn channel_unit(id: &str) -> &'static str {
    if id.starts_with("cm_") { "m/s²" } else { "rad/s²" }
}
