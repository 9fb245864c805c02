//! Planar vector helpers.
//!
//! Everything in spacearm is planar: vectors are [`Vec2`] (nalgebra's
//! fixed-size `Vector2<f64>`), rotations are about +z (up) and cross
//! products of in-plane vectors are the scalar z component.

/// A planar vector, SI units unless its name says otherwise.
pub type Vec2 = nalgebra::Vector2<f64>;

/// Build a [`Vec2`] from an `[x, y]` array.
#[inline]
pub fn v2(a: [f64; 2]) -> Vec2 {
    Vec2::new(a[0], a[1])
}

/// z component of `a × b` for in-plane vectors.
#[inline(always)]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `ẑ × a`: the in-plane vector `a` turned by +90°.
#[inline(always)]
pub fn perp(a: Vec2) -> Vec2 {
    Vec2::new(-a.y, a.x)
}

/// Rotate `a` by the angle whose cosine and sine are `c`, `s`.
#[inline(always)]
pub fn rotate_cs(c: f64, s: f64, a: Vec2) -> Vec2 {
    Vec2::new(c * a.x - s * a.y, s * a.x + c * a.y)
}

/// Rotate `a` by `angle` (rad, counter-clockwise about +z).
#[inline]
pub fn rotate(angle: f64, a: Vec2) -> Vec2 {
    let (s, c) = angle.sin_cos();
    rotate_cs(c, s, a)
}

/// Wrap an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = a % two_pi;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    } else if x > std::f64::consts::PI {
        x -= two_pi;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_by_quarter_turn_is_perp() {
        let a = Vec2::new(0.3, -1.2);
        let r = rotate(std::f64::consts::FRAC_PI_2, a);
        assert!((r - perp(a)).norm() < 1e-15);
    }

    #[test]
    fn cross_of_perp_is_norm_squared() {
        let a = Vec2::new(0.3, -1.2);
        assert!((cross(a, perp(a)) - a.norm_squared()).abs() < 1e-15);
    }

    #[test]
    fn wrap_keeps_range() {
        for k in -20..20 {
            let a = 0.37 * k as f64;
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
            assert!(
                ((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || (1.0 - ((a - w) / std::f64::consts::TAU).fract().abs()) < 1e-9
            );
        }
    }
}

/// sin x and cos x together, faster than `f64::sin_cos` (which calls libm
/// twice) and accurate to about one ulp for |x| < 10⁵.
///
/// Reduction by π/2 with a two-part Cody–Waite constant (exact for
/// |n| < 2²⁰), then fdlibm's minimax kernels on [−π/4, π/4]. Larger
/// arguments fall back to the standard library. This is the trigonometry of
/// the per-sample model; `tests` in this module check it against std.
#[inline]
#[allow(clippy::excessive_precision, clippy::neg_cmp_op_on_partial_ord)] // fdlibm's published constants; `!(a < b)` also catches NaN
pub fn sin_cos(x: f64) -> (f64, f64) {
    const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
    // fdlibm: first 33 bits of π/2, and the remainder.
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
    const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
    if !(x.abs() < 1.0e5) {
        return std_sin_cos(x);
    }
    // Round to nearest with the 1.5·2⁵² trick: `f64::round` is a libm call
    // on baseline x86-64, which has no rounding instruction.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let n = (x * FRAC_2_PI + SHIFT) - SHIFT;
    let r = (x - n * PIO2_1) - n * PIO2_1T;
    let z = r * r;
    // __kernel_sin
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    // Estrin's scheme: shorter dependency chains than Horner.
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = (S1 + z * S2) + z2 * (S3 + z * S4) + z4 * (S5 + z * S6);
    let s = r + r * z * ps;
    // __kernel_cos
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let pc = (C1 + z * C2) + z2 * (C3 + z * C4) + z4 * (C5 + z * C6);
    let c = w + (((1.0 - w) - hz) + z2 * pc);
    // Quadrant without branches (random angles would defeat the branch
    // predictor): swap for odd n, then flip signs by the quadrant bits.
    let q = n as i64 as u64;
    let odd = q & 1 == 1;
    let (a, b) = if odd { (c, s) } else { (s, c) };
    let sin = f64::from_bits(a.to_bits() ^ ((q & 2) << 62));
    let cos = f64::from_bits(b.to_bits() ^ ((q.wrapping_add(1) & 2) << 62));
    (sin, cos)
}

/// The standard library's sine and cosine, kept out of line: inlined, LLVM
/// hoists the (speculatable) libm calls above the range test of
/// [`sin_cos`] and evaluates them for every argument, which cost the
/// fast path its speed (issue 23's profile: `sincos` on every sample).
#[cold]
#[inline(never)]
fn std_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

#[cfg(test)]
mod sincos_tests {
    use super::sin_cos;

    /// Agreement with the standard library to a few ulps over the range the
    /// model sees (and far beyond it).
    #[test]
    fn matches_std_to_a_few_ulps() {
        let mut x = -2000.0f64;
        let mut worst = 0.0f64;
        while x < 2000.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
            x += 0.000_937;
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst error {worst:e}");
        for &x in &[
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::PI,
            1e6,
            -3e7,
        ] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(
                (s - s0).abs() < 4.0 * f64::EPSILON && (c - c0).abs() < 4.0 * f64::EPSILON,
                "{x}"
            );
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}

/// Unwrap a series of angles (rad) so that consecutive finite values never
/// jump by more than π; NaN entries stay NaN and do not break continuity.
pub fn unwrap_angles(a: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(a.len());
    let mut offset = 0.0;
    let mut prev: Option<f64> = None;
    for &x in a {
        if !x.is_finite() {
            out.push(f64::NAN);
            continue;
        }
        if let Some(p) = prev {
            let d = x + offset - p;
            if d > std::f64::consts::PI {
                offset -= std::f64::consts::TAU * ((d + std::f64::consts::PI) / std::f64::consts::TAU).floor();
            } else if d < -std::f64::consts::PI {
                offset += std::f64::consts::TAU * ((-d + std::f64::consts::PI) / std::f64::consts::TAU).floor();
            }
        }
        let v = x + offset;
        out.push(v);
        prev = Some(v);
    }
    out
}

#[cfg(test)]
mod unwrap_tests {
    use super::unwrap_angles;

    #[test]
    fn unwraps_across_pi_and_nan() {
        let a = [3.0, 3.1, -3.1, f64::NAN, -3.0, 3.1];
        let u = unwrap_angles(&a);
        assert!((u[2] - (-3.1 + std::f64::consts::TAU)).abs() < 1e-12);
        assert!(u[3].is_nan());
        assert!((u[4] - (-3.0 + std::f64::consts::TAU)).abs() < 1e-12);
        assert!((u[5] - 3.1).abs() < 1e-12);
    }
}
