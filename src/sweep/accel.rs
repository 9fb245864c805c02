//! The acceleration level of a sweep through the batched model
//! ([`crate::model::batch`]): per variant and run, the same channels and
//! fits as [`PreparedRun::fits`], with the model evaluated over all of a
//! run's samples at once instead of sample by sample.
//!
//! Per sample it computes what [`PreparedRun::fits`] computes: τ = k_τ·i,
//! the thrusters' generalized force, ü = H⁺⁻¹([0; τ] + J⁺ᵀ[f; n] − C⁺), and
//! the observed CM acceleration a_IMU − ⁰ρ̈_IMU; a channel is blank where the
//! rates (calculated channels) or also the measured accelerations (observed
//! CM) are not finite, as there. The centred filter is the same sums
//! scaled by 1/w rather than divided by w (the causal one is the same
//! function); the statistics are [`crate::analysis::prepared::fit`]'s formulas with the
//! sums taken in eight interleaved partial sums, so that they vectorise
//! ([`fit_lanes`]). The numbers differ from the scalar path's in the last
//! bits only (tests/suite/sweep.rs: every fit and score within 10⁻¹² relative).
//!
//! Everything after the model (the masks, the filter, the sums) is plain
//! loops compiled three times, like the model's kernel: for baseline
//! x86-64, AVX2 and AVX-512, chosen at run time. None of it uses fused
//! multiply-adds, so the three give the same bits.

use crate::analysis::prepared::{Fit, PreparedRun};
use crate::analysis::{AnalysisError, FilterStage};
use crate::model::{BatchInputs, BatchModel, BatchOutputs, Isa, MAX_BATCH_JOINTS, Model};
use crate::signal::filter::FilterKind;

/// Reusable buffers of [`fits`] (one per thread): nothing is allocated once
/// they are long enough.
#[derive(Debug, Default)]
pub struct AccelScratch {
    out: BatchOutputs,
    rates_ok: Vec<bool>,
    acc_ok: Vec<bool>,
    obs: [Vec<f64>; 2],
    calc: Vec<Vec<f64>>,
    filtered: Vec<f64>,
}

/// The batched form of `model` for the runs of one assembly, as
/// [`PreparedRun::fits`] uses it: torque constants as the torque scale, the
/// run's thrusters sharing the recorded thrust, and the IMU (or, without the
/// lever arm, the base CM) as the point. `None` when the chain is longer
/// than the batch handles: such runs stay on the scalar path.
pub fn batch_model(model: &Model, run: &PreparedRun) -> Option<BatchModel> {
    if model.n_joints() > MAX_BATCH_JOINTS {
        return None;
    }
    let kt: Vec<f64> = model.drives().iter().map(|d| d.torque_constant).collect();
    let mut b = BatchModel::new(model).ok()?.with_torque_scale(&kt);
    if !run.thrusters.is_empty() {
        b = b.with_thrusters(model, &run.thrusters, 1.0 / run.thrusters.len() as f64);
    }
    let point = if run.options.lever_arm {
        model.imu()
    } else {
        model.body_cm(0)
    };
    Some(b.with_point(model, &point))
}

/// RMS difference, correlation and slope of every channel of `run` (in the
/// order of [`PreparedRun::channel_ids`]) under `model`, whose batched form
/// is `batch` (from [`batch_model`]).
pub fn fits(
    run: &PreparedRun,
    model: &Model,
    batch: &BatchModel,
    s: &mut AccelScratch,
) -> Result<Vec<Fit>, AnalysisError> {
    run.check(model)?;
    let c = run.columns();
    let n = run.free_joints.len();
    let empty: &[f64] = &[];
    let mut q = [empty; MAX_BATCH_JOINTS];
    let mut tau = [empty; MAX_BATCH_JOINTS];
    let mut rates = [empty; MAX_BATCH_JOINTS + 1];
    let mut acc = [empty; MAX_BATCH_JOINTS + 1];
    rates[0] = c.gyro;
    acc[0] = c.thdd;
    for k in 0..n {
        q[k] = &c.q[k];
        tau[k] = &c.current[k];
        rates[k + 1] = &c.qd[k];
        acc[k + 1] = &c.qdd[k];
    }
    let x = BatchInputs {
        q: &q[..n],
        rates: &rates[..=n],
        tau: &tau[..n],
        load: (!run.thrusters.is_empty()).then_some(c.thrust),
        acc: Some(&acc[..=n]),
    };
    let isa = Isa::detect();
    batch
        .forward_isa(isa, &x, &mut s.out)
        .expect("a prepared run's columns have one length and one per joint");
    Ok(match isa {
        Isa::Baseline => post(run, s),
        // SAFETY: `Isa::detect` found these features on this processor.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { post_avx2(run, s) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { post_avx512(run, s) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => post(run, s),
    })
}

/// [`post`] compiled for AVX2: the masks, the filter and the sums are
/// plain loops, which the wider instruction set runs four lanes wide; the
/// arithmetic (no fused multiply-add) and so the results are the same.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn post_avx2(run: &PreparedRun, s: &mut AccelScratch) -> Vec<Fit> {
    post(run, s)
}

/// [`post`] compiled for AVX-512 (eight lanes), the same results.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2")]
fn post_avx512(run: &PreparedRun, s: &mut AccelScratch) -> Vec<Fit> {
    post(run, s)
}

/// From the batch's outputs in `s.out` to the fits: blank where the scalar
/// path leaves a channel blank, filter, and compare.
#[inline(always)]
fn post(run: &PreparedRun, s: &mut AccelScratch) -> Vec<Fit> {
    let c = run.columns();
    let n = run.free_joints.len();
    // Where the model can be evaluated (the rates), and where ⁰ρ̈ can (also
    // the measured accelerations).
    s.rates_ok.clear();
    s.rates_ok.extend(c.gyro.iter().map(|v| v.is_finite()));
    s.acc_ok.clear();
    s.acc_ok.extend(c.thdd.iter().map(|v| v.is_finite()));
    for k in 0..n {
        for (ok, v) in s.rates_ok.iter_mut().zip(&c.qd[k]) {
            *ok &= v.is_finite();
        }
        for (ok, v) in s.acc_ok.iter_mut().zip(&c.qdd[k]) {
            *ok &= v.is_finite();
        }
    }
    for (a, r) in s.acc_ok.iter_mut().zip(&s.rates_ok) {
        *a &= *r;
    }
    let blank = |out: &mut Vec<f64>, src: &[f64], ok: &[bool]| {
        out.clear();
        out.extend(src.iter().zip(ok).map(|(v, ok)| if *ok { *v } else { f64::NAN }));
    };
    s.calc.resize_with(n + 3, Vec::new);
    for axis in 0..2 {
        blank(&mut s.calc[axis], s.out.cm(axis), &s.rates_ok);
        let obs = &mut s.obs[axis];
        obs.clear();
        obs.extend(
            c.accel[axis]
                .iter()
                .zip(s.out.point(axis))
                .zip(&s.acc_ok)
                .map(|((a, p), ok)| if *ok { a - p } else { f64::NAN }),
        );
    }
    for k in 0..=n {
        blank(&mut s.calc[2 + k], s.out.rot(k), &s.rates_ok);
    }
    debug_assert!(s.calc.iter().all(|v| v.len() == run.len()));
    let opt = &run.options;
    if opt.stage != FilterStage::Derivatives {
        for v in s.obs.iter_mut().chain(s.calc.iter_mut()) {
            if opt.filter.kind == FilterKind::Centered {
                centred(v, opt.filter.window, &mut s.filtered);
            } else {
                opt.filter.apply_into(v, &mut s.filtered);
            }
            std::mem::swap(v, &mut s.filtered);
        }
    }
    let mut out = Vec::with_capacity(n + 3);
    out.push(fit_lanes(&s.obs[0], &s.calc[0]));
    out.push(fit_lanes(&s.obs[1], &s.calc[1]));
    for (k, o) in c.observed_rot.iter().enumerate() {
        out.push(fit_lanes(o, &s.calc[2 + k]));
    }
    out
}

/// The centred moving average of [`crate::signal::filter::Filter::apply`]
/// (NaN where the window is incomplete or touches a NaN), each window's sum
/// multiplied by 1/w instead of divided by w: within an ulp of the
/// filter's value, and a division costs a dozen multiplications (it was
/// a third of this module's time).
#[inline(always)]
fn centred(x: &[f64], window: usize, y: &mut Vec<f64>) {
    let n = x.len();
    let h = window.max(1) / 2;
    y.clear();
    y.resize(n, f64::NAN);
    if n < 2 * h + 1 {
        return;
    }
    let inv = 1.0 / (2 * h + 1) as f64;
    let out = &mut y[h..n - h];
    let full = out.len() - out.len() % LANES;
    let (blocks, tail) = out.split_at_mut(full);
    for (b, chunk) in blocks.chunks_exact_mut(LANES).enumerate() {
        let xs = &x[LANES * b..LANES * b + LANES + 2 * h];
        let mut acc = [0.0; LANES];
        for k in 0..=2 * h {
            let win = lanes(&xs[k..k + LANES]);
            for l in 0..LANES {
                acc[l] += win[l];
            }
        }
        for l in 0..LANES {
            chunk[l] = acc[l] * inv;
        }
    }
    for (j, o) in tail.iter_mut().enumerate() {
        *o = x[full + j..=full + j + 2 * h].iter().sum::<f64>() * inv;
    }
}

/// Partial sums per lane of [`fit_lanes`].
const LANES: usize = 8;

/// `v` where `mask` is all ones, +0 where it is zero: an integer `and`, which
/// the compiler cannot turn into a masked store as it does a select.
#[inline(always)]
fn keep(v: f64, mask: u64) -> f64 {
    f64::from_bits(v.to_bits() & mask)
}

/// A chunk of [`LANES`] samples as an array.
#[inline(always)]
fn lanes(chunk: &[f64]) -> &[f64; LANES] {
    chunk.try_into().expect("chunks_exact gives whole chunks")
}

/// All ones where both are finite, else zero.
#[inline(always)]
fn both_finite(o: f64, c: f64) -> u64 {
    ((o.is_finite() & c.is_finite()) as u64).wrapping_neg()
}

/// [`crate::analysis::prepared::fit`] (RMS difference, correlation and slope
/// over the samples where both are finite, with the same formulas and
/// thresholds), its sums taken in eight interleaved partial sums (lane
/// l sums the samples l, l + 8, …; then the lanes are added in order), so
/// that they vectorise. In whole chunks of eight a sample where either value
/// is not finite adds +0 (branch-free); the last, partial chunk branches
/// (with a branch-free tail the compiler keeps the partial sums in memory
/// and vectorises nothing).
#[inline(always)]
pub fn fit_lanes(observed: &[f64], calculated: &[f64]) -> Fit {
    let n = observed.len().min(calculated.len());
    let (o, c) = (&observed[..n], &calculated[..n]);
    let full = n - n % LANES;
    let sum = |v: [f64; LANES]| v.iter().sum::<f64>();
    let (mut cnt, mut sd, mut so, mut sc) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for (ob, cb) in o[..full].chunks_exact(LANES).zip(c[..full].chunks_exact(LANES)) {
        // As arrays, so that the compiler sees eight adjacent lanes.
        let (ob, cb) = (lanes(ob), lanes(cb));
        for l in 0..LANES {
            let (a, b) = (ob[l], cb[l]);
            let m = both_finite(a, b);
            cnt[l] += keep(1.0, m);
            sd[l] += keep((a - b) * (a - b), m);
            so[l] += keep(a, m);
            sc[l] += keep(b, m);
        }
    }
    for (l, (&a, &b)) in o[full..].iter().zip(&c[full..]).enumerate() {
        if a.is_finite() && b.is_finite() {
            cnt[l] += 1.0;
            sd[l] += (a - b) * (a - b);
            so[l] += a;
            sc[l] += b;
        }
    }
    let count = sum(cnt) as usize;
    let nf = count.max(1) as f64;
    let (mo, mc) = (sum(so) / nf, sum(sc) / nf);
    let (mut cov, mut vo, mut vc) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for (ob, cb) in o[..full].chunks_exact(LANES).zip(c[..full].chunks_exact(LANES)) {
        let (ob, cb) = (lanes(ob), lanes(cb));
        for l in 0..LANES {
            let (a, b) = (ob[l] - mo, cb[l] - mc);
            let m = both_finite(ob[l], cb[l]);
            cov[l] += keep(a * b, m);
            vo[l] += keep(a * a, m);
            vc[l] += keep(b * b, m);
        }
    }
    for (l, (&a0, &b0)) in o[full..].iter().zip(&c[full..]).enumerate() {
        if a0.is_finite() && b0.is_finite() {
            let (a, b) = (a0 - mo, b0 - mc);
            cov[l] += a * b;
            vo[l] += a * a;
            vc[l] += b * b;
        }
    }
    let (cov, vo, vc) = (sum(cov), sum(vo), sum(vc));
    Fit {
        samples: count,
        rms_difference: (sum(sd) / nf).sqrt(),
        correlation: if vo > 1e-24 * nf && vc > 1e-24 * nf {
            cov / (vo * vc).sqrt()
        } else {
            f64::NAN
        },
        slope: if vc > 1e-20 * nf { cov / vc } else { f64::NAN },
    }
}
