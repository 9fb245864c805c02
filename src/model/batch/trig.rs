//! sin and cos for the batch: branch-free, so that a loop over samples
//! vectorises, and within one ulp of the correctly rounded value (tested
//! against the standard library, which is glibc's correctly rounded libm on
//! the project machine) for |x| ≤ [`TRIG_LIMIT`].
//!
//! **Range reduction.** n = round(x·2/π) by the 1.5·2⁵² trick (the low bits of
//! the shifted value are n mod 4, the quadrant), then r = x − n·π/2 in
//! double-double with π/2 split in three pieces of at most 33 bits and a
//! tail (fdlibm's `pio2_1`, `pio2_2`, `pio2_3`, `pio2_3t`): each n·pioᵢ is
//! exact for |n| < 2²⁰, x − n·pio2_1 is exact (Sterbenz), and the rest is
//! carried by two exact two-sums, so r = r₀ + r₁ is good to about 2⁻¹⁴⁰
//! absolute. That is what makes the result accurate even next to the zeros
//! of sin and cos (x the double nearest to kπ/2, where r is about 10⁻¹⁷):
//! a two-piece reduction (the scalar [`crate::math::sin_cos`]) loses up to
//! 10⁵ ulps there, although its absolute error stays below 4·10⁻¹⁶.
//!
//! **Kernels.** fdlibm's minimax polynomials on [−π/4, π/4] with the tail r₁
//! (`__kernel_sin(x, y, 1)`, `__kernel_cos(x, y)`), Horner's scheme: in a
//! throughput-bound batch the fewer operations win over a shorter chain.
//!
//! **Range.** |x| ≤ [`TRIG_LIMIT`] = 10⁶ rad (n < 2²⁰ with margin). The model
//! needs joint angles plus their zero offsets, a few radians; the scalar
//! path's own fast range is |x| < 10⁵. Beyond the limit the result is wrong
//! and callers must not use it: [`crate::model::batch`] detects such
//! samples and evaluates them with the standard library. NaN and ±∞ give
//! NaN, as the standard library does.
//!
//! `FMA` selects fused multiply-adds in the reduction's products and the
//! polynomials (only where the batch runs with the `fma` target feature:
//! without it `f64::mul_add` is a slow library call). The exact two-sums
//! never fuse. Both forms are tested to one ulp (`tests/suite/model_batch.rs`).

/// Largest |x| (rad) for which [`sin_cos`] is accurate.
pub const TRIG_LIMIT: f64 = 1.0e6;

/// a·b + c, fused when `FMA`.
#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// Knuth's two-sum: s + e = a + b exactly.
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

// fdlibm's split of π/2 (e_rem_pio2.c), as bit patterns.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5·2⁵²

// fdlibm __kernel_sin and __kernel_cos (k_sin.c, k_cos.c).
#[allow(clippy::excessive_precision)]
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
#[allow(clippy::excessive_precision)]
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// (sin x, cos x) for |x| ≤ [`TRIG_LIMIT`], branch-free (see the module
/// docs). Inlined into the batch loops, where it vectorises.
#[inline(always)]
pub fn sin_cos<const FMA: bool>(x: f64) -> (f64, f64) {
    let t = madd::<FMA>(x, std::f64::consts::FRAC_2_PI, SHIFT);
    let quadrant = t.to_bits();
    let n = t - SHIFT;
    // r = x − n·π/2 as r0 + r1.
    let a = madd::<FMA>(-n, PIO2_1, x);
    let (s1, e1) = two_sum(a, -(n * PIO2_2));
    let (s2, e2) = two_sum(s1, -(n * PIO2_3));
    let lo = madd::<FMA>(-n, PIO2_3T, e1 + e2);
    let r0 = s2 + lo;
    let r1 = lo - (r0 - s2);
    let z = r0 * r0;
    // __kernel_sin(r0, r1, 1)
    let v = z * r0;
    let ps = madd::<FMA>(
        z,
        madd::<FMA>(z, madd::<FMA>(z, madd::<FMA>(z, S[5], S[4]), S[3]), S[2]),
        S[1],
    );
    let sin_r = r0 - ((z * (0.5 * r1 - v * ps) - r1) - v * S[0]);
    // __kernel_cos(r0, r1)
    let pc = z * madd::<FMA>(
        z,
        madd::<FMA>(
            z,
            madd::<FMA>(z, madd::<FMA>(z, madd::<FMA>(z, C[5], C[4]), C[3]), C[2]),
            C[1],
        ),
        C[0],
    );
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos_r = w + (((1.0 - w) - hz) + (z * pc - r0 * r1));
    // Quadrant: swap for odd n, then flip the signs by its bits.
    let odd = quadrant & 1 == 1;
    let (a, b) = if odd { (cos_r, sin_r) } else { (sin_r, cos_r) };
    let sin = f64::from_bits(a.to_bits() ^ ((quadrant & 2) << 62));
    let cos = f64::from_bits(b.to_bits() ^ ((quadrant.wrapping_add(1) & 2) << 62));
    (sin, cos)
}
