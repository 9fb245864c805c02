//! The per-sample arithmetic of the batch, for a chain of `NJ` ≤ 3 free
//! joints, and the loop that runs it over blocks of [`LANES`] samples.
//!
//! Each sample follows the scalar path's equations ([`crate::model::Workspace`]):
//! cos ψᵢ and sin ψᵢ by composing the joint rotations, D_ij = α cos Δ + β sin Δ
//! and d̂_ij = β cos Δ − α sin Δ, H⁺ = SᵀDS by suffix sums, C⁺ = Sᵀ(d̂ω²),
//! and ü = H⁺⁻¹([0; τ] + Q − C⁺). Two things differ, both in rounding only:
//! H⁺ is factorised as LDLᵀ (no square root; the scalar path uses Cholesky),
//! and a load's generalized force is precomputed per body as
//! Q_ω,i = f (cos ψᵢ aᵢ − sin ψᵢ bᵢ) instead of a cross product per sample.
//! Every loop has a compile-time bound (`NJ` is a const parameter), so the
//! factorization and the solve are fully unrolled, and nothing branches on
//! the data: the loop over the lanes of a block vectorises.

use super::trig::{TRIG_LIMIT, madd, sin_cos};

/// Bodies of the largest chain the batch handles (base + 3 links).
pub(crate) const MAXB: usize = 4;
/// Samples per block: one AVX-512 register of f64, two AVX2 ones.
pub(crate) const LANES: usize = 8;

/// The constants of one model for the batch (see [`super::BatchModel`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Coeffs {
    /// D_ii.
    pub d_diag: [f64; MAXB],
    /// α_ij, β_ij for i < j.
    pub alpha: [[f64; MAXB]; MAXB],
    pub beta: [[f64; MAXB]; MAXB],
    /// Angle offset of each joint (index 1..=NJ).
    pub offset: [f64; MAXB],
    /// τ_j = scale_j · input_j (index 0 = joint 1).
    pub tau_scale: [f64; MAXB],
    /// The load: CM acceleration per unit magnitude (link 0 axes).
    pub load_cm: [f64; 2],
    /// The load: Q_ω,i per unit magnitude = cos ψᵢ · a_i − sin ψᵢ · b_i.
    pub load_a: [f64; MAXB],
    pub load_b: [f64; MAXB],
    /// The point: p_i = ⁱv_{ik,p} in body i's frame.
    pub point: [[f64; 2]; MAXB],
}

impl Coeffs {
    pub(crate) const ZERO: Coeffs = Coeffs {
        d_diag: [0.0; MAXB],
        alpha: [[0.0; MAXB]; MAXB],
        beta: [[0.0; MAXB]; MAXB],
        offset: [0.0; MAXB],
        tau_scale: [1.0; MAXB],
        load_cm: [0.0; 2],
        load_a: [0.0; MAXB],
        load_b: [0.0; MAXB],
        point: [[0.0; 2]; MAXB],
    };
}

/// One sample's inputs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample {
    pub q: [f64; MAXB],
    pub rates: [f64; MAXB],
    pub tau: [f64; MAXB],
    pub load: f64,
    pub acc: [f64; MAXB],
}

/// One sample's outputs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SampleOut {
    pub rot: [f64; MAXB],
    pub cm: [f64; 2],
    pub point: [f64; 2],
}

/// Input columns of a batch: every slice at least as long as the batch; the
/// entries past the chain's size are unused.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Columns<'a> {
    pub q: [&'a [f64]; MAXB - 1],
    pub rates: [&'a [f64]; MAXB],
    pub tau: [&'a [f64]; MAXB - 1],
    pub load: &'a [f64],
    pub acc: [&'a [f64]; MAXB],
}

/// Output columns of a batch (each at least as long as the batch).
#[derive(Debug)]
pub(crate) struct ColumnsMut<'a> {
    pub rot: [&'a mut [f64]; MAXB],
    pub cm: [&'a mut [f64]; 2],
    pub point: [&'a mut [f64]; 2],
}

/// cos ψᵢ, sin ψᵢ of every body relative to link 0 from (sin, cos) of each
/// joint's angle plus offset, composed as the scalar path composes them.
#[inline(always)]
pub(crate) fn compose<const NJ: usize>(joint: &[(f64, f64); MAXB]) -> ([f64; MAXB], [f64; MAXB]) {
    let mut c = [1.0; MAXB];
    let mut s = [0.0; MAXB];
    for i in 1..=NJ {
        let (si, ci) = joint[i];
        if i == 1 {
            (c[1], s[1]) = (ci, si);
        } else {
            c[i] = c[i - 1] * ci - s[i - 1] * si;
            s[i] = s[i - 1] * ci + c[i - 1] * si;
        }
    }
    (c, s)
}

/// The dynamics of one sample given the body rotations (cos ψ, sin ψ).
#[inline(always)]
pub(crate) fn dynamics<const NJ: usize, const FMA: bool, const LOAD: bool, const POINT: bool>(
    k: &Coeffs,
    c: &[f64; MAXB],
    s: &[f64; MAXB],
    x: &Sample,
) -> SampleOut {
    let nb = NJ + 1;
    // D_ij (i ≤ j) and d̂_ij (i < j), Δ = ψ_j − ψ_i.
    let mut d = [[0.0; MAXB]; MAXB];
    let mut dh = [[0.0; MAXB]; MAXB];
    for i in 0..nb {
        d[i][i] = k.d_diag[i];
        for j in i + 1..nb {
            let (cd, sd) = if i == 0 {
                (c[j], s[j])
            } else {
                (
                    madd::<FMA>(c[j], c[i], s[j] * s[i]),
                    madd::<FMA>(s[j], c[i], -(c[j] * s[i])),
                )
            };
            let (a, b) = (k.alpha[i][j], k.beta[i][j]);
            d[i][j] = madd::<FMA>(a, cd, b * sd);
            d[j][i] = d[i][j];
            dh[i][j] = madd::<FMA>(b, cd, -(a * sd));
            dh[j][i] = -dh[i][j];
        }
    }
    // H_mn = Σ_{i≥m} Σ_{j≥n} D_ij (lower triangle m ≥ n), by suffix sums.
    let mut g = [[0.0; MAXB]; MAXB];
    for i in 0..nb {
        g[i][nb - 1] = d[i][nb - 1];
        for n in (0..nb - 1).rev() {
            g[i][n] = g[i][n + 1] + d[i][n];
        }
    }
    let mut h = [[0.0; MAXB]; MAXB];
    for n in 0..nb {
        h[nb - 1][n] = g[nb - 1][n];
        for m in (n..nb - 1).rev() {
            h[m][n] = h[m + 1][n] + g[m][n];
        }
    }
    // ω_i, ω_i², C⁺ = Sᵀ(d̂ ω²).
    let mut w = [0.0; MAXB];
    let mut w2 = [0.0; MAXB];
    w[0] = x.rates[0];
    for i in 1..nb {
        w[i] = w[i - 1] + x.rates[i];
    }
    for i in 0..nb {
        w2[i] = w[i] * w[i];
    }
    let mut cw = [0.0; MAXB];
    for i in 0..nb {
        let mut acc = 0.0;
        for j in 0..nb {
            if j != i {
                acc = madd::<FMA>(dh[i][j], w2[j], acc);
            }
        }
        cw[i] = acc;
    }
    // Right-hand side b = [0; τ] + Q − C⁺, all suffix sums over bodies.
    let mut qw = [0.0; MAXB];
    if LOAD {
        for i in 0..nb {
            qw[i] = x.load * madd::<FMA>(c[i], k.load_a[i], -(s[i] * k.load_b[i]));
        }
    }
    let mut b = [0.0; MAXB];
    let mut suffix = 0.0;
    for m in (0..nb).rev() {
        suffix += qw[m] - cw[m];
        b[m] = if m == 0 {
            suffix
        } else {
            madd::<FMA>(x.tau[m - 1], k.tau_scale[m - 1], suffix)
        };
    }
    // H = L D Lᵀ, unrolled; u_jk = L_jk d_k.
    let mut l = [[0.0; MAXB]; MAXB];
    let mut u = [[0.0; MAXB]; MAXB];
    let mut inv = [0.0; MAXB];
    for j in 0..nb {
        let mut dj = h[j][j];
        for kk in 0..j {
            dj -= l[j][kk] * u[j][kk];
        }
        inv[j] = 1.0 / dj;
        for i in j + 1..nb {
            let mut v = h[i][j];
            for kk in 0..j {
                v -= l[i][kk] * u[j][kk];
            }
            u[i][j] = v;
            l[i][j] = v * inv[j];
        }
    }
    // Solve L y = b, then D z = y, then Lᵀ x = z.
    let mut y = b;
    for i in 1..nb {
        for kk in 0..i {
            y[i] -= l[i][kk] * y[kk];
        }
    }
    let mut rot = [0.0; MAXB];
    for i in (0..nb).rev() {
        let mut v = y[i] * inv[i];
        for kk in i + 1..nb {
            v -= l[kk][i] * rot[kk];
        }
        rot[i] = v;
    }
    let cm = if LOAD {
        [x.load * k.load_cm[0], x.load * k.load_cm[1]]
    } else {
        [0.0; 2]
    };
    // ⁰ρ̈_p = Σ_i (ω̇_i ẑ × v_i − ω_i² v_i), v_i = R(ψ_i) p_i.
    let mut point = [0.0; 2];
    if POINT {
        let mut wd = 0.0;
        for i in 0..nb {
            wd += x.acc[i];
            let [px, py] = k.point[i];
            let vx = madd::<FMA>(c[i], px, -(s[i] * py));
            let vy = madd::<FMA>(s[i], px, c[i] * py);
            point[0] += madd::<FMA>(-vy, wd, -(vx * w2[i]));
            point[1] += madd::<FMA>(vx, wd, -(vy * w2[i]));
        }
    }
    SampleOut { rot, cm, point }
}

/// Run the batch over `len` samples. Returns true when some angle (joint
/// angle plus offset) was outside the range of the vectorised sine and
/// cosine, so that the caller redoes those samples.
#[inline(always)]
pub(crate) fn run<const NJ: usize, const FMA: bool, const LOAD: bool, const POINT: bool>(
    k: &Coeffs,
    x: &Columns,
    out: &mut ColumnsMut,
    len: usize,
) -> bool {
    let full = len - len % LANES;
    let mut out_of_range = false;
    let mut i0 = 0;
    // Whole blocks: the copies have a constant length and become vector moves.
    while i0 < full {
        out_of_range |= block::<NJ, FMA, LOAD, POINT>(k, x, out, i0, LANES);
        i0 += LANES;
    }
    if full < len {
        out_of_range |= block::<NJ, FMA, LOAD, POINT>(k, x, out, full, len - full);
    }
    out_of_range
}

/// One block of `m` ≤ [`LANES`] samples from `i0` (zeros in the padding lanes).
#[inline(always)]
fn block<const NJ: usize, const FMA: bool, const LOAD: bool, const POINT: bool>(
    k: &Coeffs,
    x: &Columns,
    out: &mut ColumnsMut,
    i0: usize,
    m: usize,
) -> bool {
    let nb = NJ + 1;
    let r = i0..i0 + m;
    let mut q = [[0.0; LANES]; MAXB];
    let mut rates = [[0.0; LANES]; MAXB];
    let mut tau = [[0.0; LANES]; MAXB];
    let mut acc = [[0.0; LANES]; MAXB];
    let mut load = [0.0; LANES];
    for j in 0..NJ {
        q[j][..m].copy_from_slice(&x.q[j][r.clone()]);
        tau[j][..m].copy_from_slice(&x.tau[j][r.clone()]);
    }
    for j in 0..nb {
        rates[j][..m].copy_from_slice(&x.rates[j][r.clone()]);
        if POINT {
            acc[j][..m].copy_from_slice(&x.acc[j][r.clone()]);
        }
    }
    if LOAD {
        load[..m].copy_from_slice(&x.load[r.clone()]);
    }
    let mut o_rot = [[0.0; LANES]; MAXB];
    let mut o_cm = [[0.0; LANES]; 2];
    let mut o_pt = [[0.0; LANES]; 2];
    let mut out_of_range = 0u64;
    for lane in 0..LANES {
        let smp = Sample {
            q: [q[0][lane], q[1][lane], q[2][lane], q[3][lane]],
            rates: [rates[0][lane], rates[1][lane], rates[2][lane], rates[3][lane]],
            tau: [tau[0][lane], tau[1][lane], tau[2][lane], tau[3][lane]],
            load: load[lane],
            acc: [acc[0][lane], acc[1][lane], acc[2][lane], acc[3][lane]],
        };
        let mut joint = [(0.0, 1.0); MAXB];
        for i in 1..=NJ {
            let a = smp.q[i - 1] + k.offset[i];
            out_of_range |= (a.abs() > TRIG_LIMIT) as u64;
            joint[i] = sin_cos::<FMA>(a);
        }
        let (c, s) = compose::<NJ>(&joint);
        let o = dynamics::<NJ, FMA, LOAD, POINT>(k, &c, &s, &smp);
        for j in 0..nb {
            o_rot[j][lane] = o.rot[j];
        }
        if LOAD {
            o_cm[0][lane] = o.cm[0];
            o_cm[1][lane] = o.cm[1];
        }
        if POINT {
            o_pt[0][lane] = o.point[0];
            o_pt[1][lane] = o.point[1];
        }
    }
    for j in 0..nb {
        out.rot[j][r.clone()].copy_from_slice(&o_rot[j][..m]);
    }
    if LOAD {
        for j in 0..2 {
            out.cm[j][r.clone()].copy_from_slice(&o_cm[j][..m]);
        }
    }
    if POINT {
        for j in 0..2 {
            out.point[j][r.clone()].copy_from_slice(&o_pt[j][..m]);
        }
    }
    out_of_range != 0
}

/// One sample with the standard library's sine and cosine: the fallback for
/// angles beyond the vectorised range.
pub(crate) fn exact_sample<const NJ: usize, const LOAD: bool, const POINT: bool>(k: &Coeffs, x: &Sample) -> SampleOut {
    let mut joint = [(0.0, 1.0); MAXB];
    for i in 1..=NJ {
        joint[i] = (x.q[i - 1] + k.offset[i]).sin_cos();
    }
    let (c, s) = compose::<NJ>(&joint);
    dynamics::<NJ, false, LOAD, POINT>(k, &c, &s, x)
}
