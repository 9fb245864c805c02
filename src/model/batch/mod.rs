//! The batched model: forward dynamics of many states at once, for chains
//! of at most [`MAX_BATCH_JOINTS`] free joints (issue 23).
//!
//! The scalar [`Workspace`](super::Workspace) stays the reference and the
//! general path (any chain up to [`MAX_BODIES`](super::MAX_BODIES)); a
//! [`BatchModel`] evaluates the same equations over a structure of arrays,
//! one slice per coordinate, and agrees with it to 10⁻¹³ (`tests/suite/model_batch.rs`,
//! 10⁶ random states). Per sample it gives (θ̈, q̈) and optionally the
//! system CM acceleration of a load, and the acceleration ⁰ρ̈ of one point
//! about the system CM given measured (θ̈, q̈), which is what the chapter-4
//! analysis of a sweep needs per variant.
//!
//! # How it is fast
//!
//! * **Fixed N.** The kernel (`kernel.rs`) is a const-generic function of the
//!   joint count (1, 2 or 3), so every loop over bodies has a compile-time
//!   bound: D, d̂, the suffix sums of H⁺ = SᵀDS, its LDLᵀ factorization and
//!   the solves are fully unrolled, with no square root (the scalar path's
//!   Cholesky needs n+1 of them).
//! * **Vectorised sine and cosine** ([`trig`]): a branch-free polynomial with
//!   an exact three-piece range reduction, within one ulp of libm for
//!   |x| ≤ 10⁶ rad. A sample with a larger angle is redone with the standard
//!   library after the batch (never silently wrong).
//! * **Plain loops, no SIMD crate.** Samples go through in blocks of eight,
//!   gathered from the input slices into stack arrays; the loop over the
//!   eight lanes has no branch and no call, and LLVM's loop vectoriser turns
//!   it into one AVX-512 register per quantity (two AVX2 ones, four SSE2
//!   ones). `std::simd` is nightly-only, and the SIMD crates on crates.io
//!   would add a dependency for what the compiler already does here; the
//!   price is that vectorisation is the compiler's choice, so the bench
//!   (`cargo bench --bench model`, beside the C++ anchor) is what checks it.
//! * **Multiversioned.** The release build targets baseline x86-64 (SSE2),
//!   where the loop vectorises only two lanes wide. The kernel is compiled
//!   three times, for baseline, AVX2 + FMA and AVX-512 + FMA, through
//!   `#[target_feature]`, and [`Isa::detect`] picks the best at run time
//!   (`is_x86_feature_detected!`, cached by std). Results differ between
//!   the three in the last bits (fused multiply-adds); each agrees with the
//!   scalar path to 10⁻¹³, and the scalar path itself is untouched.

mod dispatch;
mod kernel;
pub mod trig;

use kernel::{Coeffs, Columns, ColumnsMut, MAXB, Sample};

use super::{BodyPoint, Model};
use crate::math::{Vec2, cross};

/// Most free joints the batch handles; longer chains use the scalar
/// [`Workspace`](super::Workspace).
pub const MAX_BATCH_JOINTS: usize = MAXB - 1;

/// The instruction set a batch runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// Baseline x86-64 (SSE2), or any other architecture: no fused multiply-add.
    Baseline,
    /// AVX2 with FMA.
    Avx2,
    /// AVX-512 (F, DQ, VL) with FMA.
    Avx512,
}

impl Isa {
    /// The best instruction set this processor has.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }

    /// Every instruction set this processor can run, baseline first.
    pub fn available() -> Vec<Isa> {
        let best = Isa::detect();
        [Isa::Baseline, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|i| *i <= best)
            .collect()
    }
}

/// Why a model cannot be batched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BatchError {
    /// The chain is longer than the batch handles.
    #[error(
        "the batched model handles at most {MAX_BATCH_JOINTS} free joints; this model has {0} (use the scalar Workspace)"
    )]
    TooManyJoints(usize),
    /// A slice of the wrong count or length.
    #[error("batch input `{what}`: {message}")]
    Input {
        /// Which input.
        what: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// A model prepared for batches: the constants of the equations of motion
/// of a [`Model`] with n ≤ [`MAX_BATCH_JOINTS`] free joints, and optionally a
/// load and a point. Cheap to build (no allocation): build one per model.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchModel {
    nj: usize,
    k: Coeffs,
    has_load: bool,
    has_point: bool,
}

/// The inputs of a batch: structure of arrays, every slice `len` samples.
#[derive(Debug, Clone, Copy)]
pub struct BatchInputs<'a> {
    /// Joint angles q_k (rad), one slice per free joint (n).
    pub q: &'a [&'a [f64]],
    /// θ̇ then q̇_1..q̇_n (rad/s): n+1 slices.
    pub rates: &'a [&'a [f64]],
    /// Joint torque inputs, one slice per free joint, each multiplied by its
    /// [`BatchModel::with_torque_scale`] factor (1 by default; N m per unit).
    pub tau: &'a [&'a [f64]],
    /// The load's magnitude per sample (required when the model has a load).
    pub load: Option<&'a [f64]>,
    /// Measured θ̈ then q̈ (rad/s²), n+1 slices, for the point's acceleration
    /// (required when the model has a point).
    pub acc: Option<&'a [&'a [f64]]>,
}

/// The outputs of a batch, reused from call to call (no allocation once
/// the columns are long enough).
#[derive(Debug, Clone, Default)]
pub struct BatchOutputs {
    len: usize,
    rot: [Vec<f64>; MAXB],
    cm: [Vec<f64>; 2],
    point: [Vec<f64>; 2],
    /// Leading entries of `cm` and `point` known to be zero (so that a model
    /// without a load or a point does not rewrite them every batch).
    cm_zeros: usize,
    point_zeros: usize,
}

impl BatchOutputs {
    /// Samples in the last batch.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when the last batch had no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// θ̈ (k = 0) or q̈_k (rad/s²) of every sample.
    pub fn rot(&self, k: usize) -> &[f64] {
        &self.rot[k][..self.len]
    }
    /// The system CM acceleration's x (axis 0) or y (axis 1) component,
    /// link 0 axes (m/s²): the load's force over the total mass, zero
    /// without a load.
    pub fn cm(&self, axis: usize) -> &[f64] {
        &self.cm[axis][..self.len]
    }
    /// The point's ⁰ρ̈ about the system CM, x or y (m/s²); zero without a point.
    pub fn point(&self, axis: usize) -> &[f64] {
        &self.point[axis][..self.len]
    }
    fn resize(&mut self, len: usize) {
        self.len = len;
        for v in self.rot.iter_mut().chain(&mut self.cm).chain(&mut self.point) {
            if v.len() < len {
                v.resize(len, 0.0);
            }
        }
    }
}

impl BatchModel {
    /// The constants of `model` for batches, with unit torque scales, no load
    /// and no point.
    pub fn new(model: &Model) -> Result<BatchModel, BatchError> {
        let nj = model.n_joints();
        if nj > MAX_BATCH_JOINTS {
            return Err(BatchError::TooManyJoints(nj));
        }
        let mut k = Coeffs::ZERO;
        for i in 0..=nj {
            k.d_diag[i] = model.d_diag[i];
            k.offset[i] = model.offset[i];
            for j in i + 1..=nj {
                k.alpha[i][j] = model.alpha[i][j];
                k.beta[i][j] = model.beta[i][j];
            }
        }
        Ok(BatchModel {
            nj,
            k,
            has_load: false,
            has_point: false,
        })
    }

    /// Number of free joints n.
    pub fn n_joints(&self) -> usize {
        self.nj
    }

    /// τ_j = `scale[j]` × the torque input of joint j (e.g. the torque
    /// constants, with currents as inputs). Panics unless `scale` has n entries.
    pub fn with_torque_scale(mut self, scale: &[f64]) -> BatchModel {
        assert_eq!(scale.len(), self.nj, "one torque scale per free joint");
        self.k.tau_scale[..self.nj].copy_from_slice(scale);
        self
    }

    /// A load: point forces `(point, force)`, the force in link 0 components
    /// (N per unit of the load's magnitude), all scaled per sample by
    /// [`BatchInputs::load`]. Its generalized force is that of
    /// [`Workspace::add_point_force`](super::Workspace::add_point_force),
    /// and the CM accelerates by the total force over the total mass.
    pub fn with_load(mut self, model: &Model, forces: &[(BodyPoint, Vec2)]) -> BatchModel {
        let mut total = Vec2::zeros();
        for (p, f) in forces {
            total += f;
            for i in 0..=self.nj {
                // cross(R(ψ) a, f) = cos ψ (a × f) − sin ψ (a · f).
                let a = point_vector(model, i, p);
                self.k.load_a[i] += cross(a, *f);
                self.k.load_b[i] += a.dot(f);
            }
        }
        self.k.load_cm = [total.x / model.total_mass, total.y / model.total_mass];
        self.has_load = true;
        self
    }

    /// The thrusters `ids` as the load, each pushing along its direction with
    /// `per_unit` newtons per unit of the load's magnitude (as
    /// [`Workspace::add_thrusters`](super::Workspace::add_thrusters) with
    /// `force_each` = magnitude × `per_unit`). Unknown ids are skipped.
    pub fn with_thrusters(self, model: &Model, ids: &[u32], per_unit: f64) -> BatchModel {
        let forces: Vec<(BodyPoint, Vec2)> = ids
            .iter()
            .filter_map(|id| model.thruster(*id))
            .map(|t| (t.point, t.direction * per_unit))
            .collect();
        self.with_load(model, &forces)
    }

    /// The point whose ⁰ρ̈ the batch gives (from [`BatchInputs::acc`]), as
    /// [`Workspace::acceleration`](super::Workspace::acceleration).
    pub fn with_point(mut self, model: &Model, point: &BodyPoint) -> BatchModel {
        for i in 0..=self.nj {
            let v = point_vector(model, i, point);
            self.k.point[i] = [v.x, v.y];
        }
        self.has_point = true;
        self
    }

    /// Forward dynamics of every sample, with the best instruction set of
    /// this processor ([`Isa::detect`]).
    pub fn forward(&self, x: &BatchInputs, out: &mut BatchOutputs) -> Result<(), BatchError> {
        self.forward_isa(Isa::detect(), x, out)
    }

    /// [`forward`](Self::forward) with a given instruction set. Panics if the
    /// processor does not have it.
    pub fn forward_isa(&self, isa: Isa, x: &BatchInputs, out: &mut BatchOutputs) -> Result<(), BatchError> {
        assert!(isa <= Isa::detect(), "{isa:?} is not available on this processor");
        let len = self.check(x)?;
        out.resize(len);
        let empty: &[f64] = &[];
        let mut cols = Columns {
            q: [empty; MAXB - 1],
            rates: [empty; MAXB],
            tau: [empty; MAXB - 1],
            load: x.load.unwrap_or(empty),
            acc: [empty; MAXB],
        };
        for j in 0..self.nj {
            cols.q[j] = x.q[j];
            cols.tau[j] = x.tau[j];
        }
        for j in 0..=self.nj {
            cols.rates[j] = x.rates[j];
            if let Some(acc) = x.acc {
                cols.acc[j] = acc[j];
            }
        }
        let [r0, r1, r2, r3] = &mut out.rot;
        let [c0, c1] = &mut out.cm;
        let [p0, p1] = &mut out.point;
        let mut o = ColumnsMut {
            rot: [r0, r1, r2, r3],
            cm: [c0, c1],
            point: [p0, p1],
        };
        let redo = dispatch::run(isa, self.nj, self.has_load, self.has_point, &self.k, &cols, &mut o, len);
        if redo {
            self.redo_out_of_range(&cols, &mut o, len);
        }
        if self.has_load {
            out.cm_zeros = 0;
        } else if out.cm_zeros < len {
            let z = out.cm_zeros;
            out.cm.iter_mut().for_each(|v| v[z..len].fill(0.0));
            out.cm_zeros = len;
        }
        if self.has_point {
            out.point_zeros = 0;
        } else if out.point_zeros < len {
            let z = out.point_zeros;
            out.point.iter_mut().for_each(|v| v[z..len].fill(0.0));
            out.point_zeros = len;
        }
        Ok(())
    }

    /// Check the input counts and lengths; the common length.
    fn check(&self, x: &BatchInputs) -> Result<usize, BatchError> {
        let n = self.nj;
        let bad = |what, message: String| Err(BatchError::Input { what, message });
        if x.q.len() != n {
            return bad("q", format!("{} slices for {n} joints", x.q.len()));
        }
        if x.rates.len() != n + 1 {
            return bad(
                "rates",
                format!("{} slices, expected θ̇ and {n} joint rates", x.rates.len()),
            );
        }
        if x.tau.len() != n {
            return bad("tau", format!("{} slices for {n} joints", x.tau.len()));
        }
        let len = x.rates[0].len();
        let mut all: Vec<(&'static str, &[f64])> = Vec::with_capacity(4 * MAXB);
        all.extend(x.q.iter().map(|s| ("q", *s)));
        all.extend(x.rates.iter().map(|s| ("rates", *s)));
        all.extend(x.tau.iter().map(|s| ("tau", *s)));
        match (self.has_load, x.load) {
            (true, Some(l)) => all.push(("load", l)),
            (true, None) => return bad("load", "the model has a load: give its magnitude per sample".into()),
            _ => {}
        }
        match (self.has_point, x.acc) {
            (true, Some(a)) if a.len() == n + 1 => all.extend(a.iter().map(|s| ("acc", *s))),
            (true, Some(a)) => {
                return bad(
                    "acc",
                    format!("{} slices, expected θ̈ and {n} joint accelerations", a.len()),
                );
            }
            (true, None) => return bad("acc", "the model has a point: give the measured (θ̈, q̈)".into()),
            _ => {}
        }
        if let Some((what, s)) = all.iter().find(|(_, s)| s.len() != len) {
            return bad(what, format!("{} samples, the rates have {len}", s.len()));
        }
        Ok(len)
    }

    /// Redo, with the standard library's sine and cosine, every sample with
    /// an angle beyond [`trig::TRIG_LIMIT`].
    #[cold]
    fn redo_out_of_range(&self, x: &Columns, o: &mut ColumnsMut, len: usize) {
        let nj = self.nj;
        for i in 0..len {
            if !(0..nj).any(|j| (x.q[j][i] + self.k.offset[j + 1]).abs() > trig::TRIG_LIMIT) {
                continue;
            }
            let mut s = Sample {
                q: [0.0; MAXB],
                rates: [0.0; MAXB],
                tau: [0.0; MAXB],
                load: if self.has_load { x.load[i] } else { 0.0 },
                acc: [0.0; MAXB],
            };
            for j in 0..nj {
                s.q[j] = x.q[j][i];
                s.tau[j] = x.tau[j][i];
            }
            for j in 0..=nj {
                s.rates[j] = x.rates[j][i];
                if self.has_point {
                    s.acc[j] = x.acc[j][i];
                }
            }
            let r = match nj {
                1 => kernel::exact_sample::<1, true, true>(&self.k, &s),
                2 => kernel::exact_sample::<2, true, true>(&self.k, &s),
                _ => kernel::exact_sample::<3, true, true>(&self.k, &s),
            };
            for j in 0..=nj {
                o.rot[j][i] = r.rot[j];
            }
            for a in 0..2 {
                o.cm[a][i] = r.cm[a];
                o.point[a][i] = r.point[a];
            }
        }
    }
}

/// ⁱv_{ik,p}: body i's barycentric vector for `point`, in body i's frame.
fn point_vector(model: &Model, i: usize, point: &BodyPoint) -> Vec2 {
    let mut v = model.vstar[i][point.body];
    if i == point.body {
        v += point.from_cm;
    }
    v
}
