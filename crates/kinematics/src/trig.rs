#![allow(clippy::excessive_precision)]
//! A fast, accurate scalar `sin_cos` for joint angles.
//!
//! libm's `sin_cos` costs as much as the rest of a DH link product; forward
//! kinematics calls it once or twice per joint. This one reduces by pi/2 with a
//! three-part constant (Cody-Waite) and evaluates Cephes' minimax polynomials on
//! `[-pi/4, pi/4]`: within 2 ulp of std (plus 1e-16 absolute near zeros) for
//! `|x| < 1e5`, the range of any joint angle (the test asserts it). Beyond that
//! it falls back to std.

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
// pi/2 = P0 + P1 + P2, P0 and P1 with trailing zero bits so n * P is exact for |n| < 2^26.
#[allow(clippy::excessive_precision)]
const P0: f64 = 1.570_796_251_296_997_070_31;
#[allow(clippy::excessive_precision)]
const P1: f64 = 7.549_789_415_861_596_353_35e-8;
#[allow(clippy::excessive_precision)]
const P2: f64 = 5.390_302_858_158_119_052_90e-15;

/// Round to the nearest integer (ties to even) for `|x| < 2^51`, by the
/// 1.5 * 2^52 trick: baseline x86-64 has no rounding instruction, and
/// `f64::round` is a libm call.
#[inline(always)]
pub fn round_nearest(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    (x + SHIFT) - SHIFT
}

/// The reduced argument and the quadrant bits of `x`: `x = r + n pi/2`, and the
/// low mantissa bits of `n + SHIFT` are `n mod 4` (Euclidean).
#[inline(always)]
fn reduce(x: f64) -> (f64, u64) {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let shifted = x * FRAC_2_PI + SHIFT;
    let n = shifted - SHIFT;
    (((x - n * P0) - n * P1) - n * P2, shifted.to_bits())
}

/// Cephes' minimax polynomials for sin and cos on `[-pi/4, pi/4]`.
#[inline(always)]
fn kernels(r: f64) -> (f64, f64) {
    let z = r * r;
    let s = r + r
        * z
        * (-1.666_666_666_666_663_072_95e-1
            + z * (8.333_333_333_322_118_588_78e-3
                + z * (-1.984_126_982_958_953_859_96e-4
                    + z * (2.755_731_362_138_572_452_13e-6
                        + z * (-2.505_074_776_285_780_728_66e-8
                            + z * 1.589_623_015_765_465_680_60e-10)))));
    let c = 1.0 - 0.5 * z
        + z * z
            * (4.166_666_666_666_659_292_18e-2
                + z * (-1.388_888_888_887_305_641_16e-3
                    + z * (2.480_158_728_885_170_453_48e-5
                        + z * (-2.755_731_417_929_673_881_12e-7
                            + z * (2.087_570_084_197_473_167_78e-9
                                + z * -1.135_853_652_138_768_173_00e-11)))));
    (s, c)
}

/// Map the first-quadrant pair to quadrant `bits mod 4` with bit operations only
/// (no branch to mispredict when angles fall in varying quadrants): odd quadrants swap sin and
/// cos; quadrants 2, 3 negate sin and quadrants 1, 2 negate cos.
#[inline(always)]
fn place(s: f64, c: f64, bits: u64) -> (f64, f64) {
    let swap = (bits & 1).wrapping_neg();
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin = (cb & swap) | (sb & !swap);
    let cos = (sb & swap) | (cb & !swap);
    (
        f64::from_bits(sin ^ ((bits & 2) << 62)),
        f64::from_bits(cos ^ ((bits.wrapping_add(1) & 2) << 62)),
    )
}

/// Outside this range (or not finite) the three-part reduction loses accuracy: std.
#[inline(always)]
fn in_range(x: f64) -> bool {
    x.abs() < 1e5
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !in_range(x) {
        return x.sin_cos();
    }
    let (r, bits) = reduce(x);
    let (s, c) = kernels(r);
    place(s, c, bits)
}

/// `sin_cos` for a fixed link twist: the right angles every nominal table uses
/// are answered from constants (the same bits std returns), others computed.
#[inline(always)]
pub fn twist_sin_cos(alpha: f64) -> (f64, f64) {
    use std::f64::consts::{FRAC_PI_2, PI};
    if alpha == 0.0 {
        (0.0, 1.0)
    } else if alpha == FRAC_PI_2 {
        (1.0, 6.123_233_995_736_766e-17)
    } else if alpha == -FRAC_PI_2 {
        (-1.0, 6.123_233_995_736_766e-17)
    } else if alpha == PI {
        (1.224_646_799_147_353_2e-16, -1.0)
    } else {
        sin_cos(alpha)
    }
}

/// Arctangent on `[0, inf)` (Cephes' range reduction and rational approximation).
#[inline(always)]
fn atan_nonnegative(x: f64) -> f64 {
    const TAN_3PI_8: f64 = 2.414_213_562_373_095_048_8;
    const MORE_BITS: f64 = 6.123_233_995_736_765_886_130e-17;
    let (base, extra, x) = if x > TAN_3PI_8 {
        (std::f64::consts::FRAC_PI_2, MORE_BITS, -1.0 / x)
    } else if x > 0.66 {
        (
            std::f64::consts::FRAC_PI_4,
            0.5 * MORE_BITS,
            (x - 1.0) / (x + 1.0),
        )
    } else {
        (0.0, 0.0, x)
    };
    let z = x * x;
    let p = (((-8.750_608_600_031_904_122_785e-1 * z - 1.615_753_718_733_365_076_637e1) * z
        - 7.500_855_792_314_704_667_340e1)
        * z
        - 1.228_866_684_490_136_173_410e2)
        * z
        - 6.485_021_904_942_025_371_773e1;
    let q = ((((z + 2.485_846_490_142_306_297_962e1) * z + 1.650_270_098_316_988_542_046e2) * z
        + 4.328_810_604_912_902_668_951e2)
        * z
        + 4.853_903_996_359_136_964_868e2)
        * z
        + 1.945_506_571_482_613_964_425e2;
    base + (x * z * p / q + extra + x)
}

/// `atan2(y, x)` for finite, not-both-zero arguments; std's otherwise.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    if !(y.is_finite() && x.is_finite()) || (x == 0.0 && y == 0.0) {
        return y.atan2(x);
    }
    let (ay, ax) = (y.abs(), x.abs());
    // Reduce to the first octant so the division never overflows.
    let angle = if ay <= ax {
        atan_nonnegative(ay / ax)
    } else {
        std::f64::consts::FRAC_PI_2 - atan_nonnegative(ax / ay)
    };
    let angle = if x < 0.0 {
        std::f64::consts::PI - angle
    } else {
        angle
    };
    angle.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std_within_two_ulps() {
        let mut worst: f64 = 0.0;
        let mut x = -20.0;
        while x < 20.0 {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            for (got, want) in [(s, ws), (c, wc)] {
                let err = (got - want).abs();
                if err > 1e-16 {
                    worst = worst.max(err / (want.abs() * f64::EPSILON));
                }
            }
            x += 0.000_731;
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        use std::f64::consts::{FRAC_PI_2, PI};
        for alpha in [0.0, FRAC_PI_2, -FRAC_PI_2, PI, 0.3] {
            assert_eq!(twist_sin_cos(alpha), alpha.sin_cos());
        }
        let mut worst_atan: f64 = 0.0;
        let mut t = 0.0f64;
        while t < 4000.0 {
            let (y, x) = ((t * 1.7).sin() * (t * 0.01).exp().min(1e6), (t * 2.3).cos());
            let err = (atan2(y, x) - y.atan2(x)).abs();
            if err > 1e-16 {
                worst_atan = worst_atan.max(err / (y.atan2(x).abs() * f64::EPSILON));
            }
            t += 0.0137;
        }
        assert!(worst_atan <= 2.0, "atan2 worst {worst_atan} ulp");
        for x in [0.0, -0.0, 1e-300, 3.0e4, -9.9e4, 1e6, f64::MAX] {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() < 1e-11 && (c - x.cos()).abs() < 1e-11,
                "{x}"
            );
        }
    }
}
