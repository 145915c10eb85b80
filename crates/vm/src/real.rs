//! The evaluation types (`f32`, `f64`) and the scalar definition of every operation.
//!
//! Each method here is `#[inline(always)]` and branch-free in the form LLVM can
//! if-convert, so that a loop applying it over a block compiles to packed SIMD
//! under whichever target features the calling function enables.

use std::fmt::Debug;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Shr, Sub};

use crate::math;

/// A floating-point type the VM evaluates in.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    /// The integer of the same width, for the bit tricks of the kernels.
    type Int: Copy
        + PartialEq
        + Add<Output = Self::Int>
        + BitAnd<Output = Self::Int>
        + Shr<u32, Output = Self::Int>
        + From<i8>;
    /// `"f32"` or `"f64"`.
    const NAME: &'static str;
    const ZERO: Self;
    const ONE: Self;
    const HALF: Self;
    const TWO: Self;
    /// Largest finite value: the saturation bound of `add`, `sub`, `mul`, `div`, `square`.
    const MAX: Self;
    /// `exp`'s argument is clamped into `[EXP_LO, EXP_HI]` so the result stays finite and normal.
    const EXP_LO: Self;
    const EXP_HI: Self;
    /// Thresholds below which protected `div` and `log` take their fallback.
    const PROTECT: Self;

    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
    fn is_finite(self) -> bool;
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    /// `self` with the sign bit of `sign` (as `f64::copysign`).
    fn copysign(self, sign: Self) -> Self;
    /// `self * a + b` with one rounding (IEEE fused multiply-add). Compiled to
    /// the FMA instruction where the CPU has it, to libm's exact software fma
    /// elsewhere: the same bits on every machine, fast where it can be.
    fn mul_add(self, a: Self, b: Self) -> Self;

    // Hooks for the polynomial kernels in `math`; see there for how they are used.
    /// Polynomial coefficients, lowest power first, that reach full precision
    /// on the reduced ranges: `sin r = r P(r^2)` on [-pi/2, pi/2]; `e^r` and
    /// `(e^r - 1) / r` on [-ln2/2, ln2/2]. Taylor's in f64; near-minimax in f32,
    /// which needs two and one terms fewer for the same accuracy.
    const SIN_POLY: &'static [Self];
    const EXP_POLY: &'static [Self];
    const EXPM1_POLY: &'static [Self];
    /// Number of terms of ln's atanh series, used when `LOG1P_POLY` is empty.
    const LOG_TERMS: usize;
    /// `P` in `ln(1 + f) = f - f^2/2 + f^3 P(f)` on [sqrt(1/2) - 1, sqrt(2) - 1],
    /// lowest power first; empty to use the atanh series instead.
    const LOG1P_POLY: &'static [Self];
    /// `tanh x = x P(x^2) / Q(x^2)` for `|x| <= TANH_SATURATES` (lowest power
    /// first), where beyond it tanh rounds to ±1; `P` empty to compute tanh from
    /// expm1 instead.
    const TANH_NUMERATOR: &'static [Self];
    const TANH_DENOMINATOR: &'static [Self];
    const TANH_SATURATES: Self;
    /// pi/2 split into three parts whose leading parts multiply integers exactly
    /// (twice these split pi the same way).
    const PIO2_PARTS: [Self; 3];
    /// ln 2 split into two parts, the first exact times small integers.
    const LN2_PARTS: [Self; 2];
    /// Above this magnitude sin/cos lose accuracy (their results stay in [-1, 1]).
    const TRIG_ACCURATE_BELOW: Self;
    /// For `|x|` up to this, sin and cos stay in [-1, 1] without their final
    /// clamp (f32: every peak checked by `math`'s tests; f64: never skipped).
    const TRIG_UNCLAMPED_BELOW: Self;
    /// Round to the nearest integer; returns the rounded value and its low bits as an integer.
    fn round_with_bits(self) -> (Self, Self::Int);
    /// [`round_with_bits`](Self::round_with_bits) of `self * scale`; f32 fuses
    /// the product and the rounding shift into one step.
    fn round_product_with_bits(self, scale: Self) -> (Self, Self::Int);
    /// `self * scale + offset`: fused in f32, two roundings in f64 (see
    /// `round_product_with_bits`).
    fn scale_add(self, scale: Self, offset: Self) -> Self;
    /// `2^n` for an integer `n` that keeps the result normal.
    fn pow2(n: Self::Int) -> Self;
    /// For normal positive `self`: `(m, e)` with `self = m * 2^e`, `m` in `[sqrt(1/2), sqrt(2))`.
    fn split_exponent(self) -> (Self, Self);
    /// Negate `self` when `flip` is odd, by toggling the sign bit.
    fn negate_if(self, flip: Self::Int) -> Self;

    /// Clamp into `[lo, hi]`; NaN becomes `lo`.
    ///
    /// Written as two compare-selects in the exact shape x86 `max`/`min` implement,
    /// so each side is one instruction (std's `f32::max` needs extra NaN fix-ups).
    #[inline(always)]
    fn clamp_between(self, lo: Self, hi: Self) -> Self {
        let v = if self > lo { self } else { lo };
        if v < hi { v } else { hi }
    }

    /// Saturate into `[-MAX, MAX]` (infinities become `±MAX`).
    #[inline(always)]
    fn saturate(self) -> Self {
        self.clamp_between(-Self::MAX, Self::MAX)
    }

    #[inline(always)]
    fn op_add(a: Self, b: Self) -> Self {
        (a + b).saturate()
    }
    #[inline(always)]
    fn op_sub(a: Self, b: Self) -> Self {
        (a - b).saturate()
    }
    #[inline(always)]
    fn op_mul(a: Self, b: Self) -> Self {
        (a * b).saturate()
    }
    #[inline(always)]
    fn op_div(a: Self, b: Self) -> Self {
        Self::op_div_unclamped(a, b).saturate()
    }
    /// `op_div` without the clamp, for where the interpreter proved it a no-op
    /// (magnitude bounds over the dataset, `bounds.rs`).
    #[inline(always)]
    fn op_div_unclamped(a: Self, b: Self) -> Self {
        // Divide by a safe denominator first so no lane ever computes x/0.
        let safe = b.abs() > Self::PROTECT;
        let denominator = if safe { b } else { Self::ONE };
        let quotient = a / denominator;
        if safe { quotient } else { Self::ONE }
    }
    #[inline(always)]
    fn op_aq(a: Self, b: Self) -> Self {
        a / (Self::ONE + b * b).sqrt()
    }
    #[inline(always)]
    fn op_neg(a: Self) -> Self {
        -a
    }
    #[inline(always)]
    fn op_square(a: Self) -> Self {
        (a * a).saturate()
    }
    #[inline(always)]
    fn op_abs(a: Self) -> Self {
        a.abs()
    }
    #[inline(always)]
    fn op_sin(a: Self) -> Self {
        math::sin(a)
    }
    #[inline(always)]
    fn op_cos(a: Self) -> Self {
        math::cos(a)
    }
    /// `op_sin` / `op_cos` where `|a| <= TRIG_UNCLAMPED_BELOW` is proven.
    #[inline(always)]
    fn op_sin_unclamped(a: Self) -> Self {
        math::sin_unclamped(a)
    }
    #[inline(always)]
    fn op_cos_unclamped(a: Self) -> Self {
        math::cos_unclamped(a)
    }
    #[inline(always)]
    fn op_tanh(a: Self) -> Self {
        math::tanh(a)
    }
    /// `op_exp` where the argument is known to lie in `[EXP_LO, EXP_HI]`.
    #[inline(always)]
    fn op_exp_unclamped(a: Self) -> Self {
        math::exp(a)
    }
    #[inline(always)]
    fn op_exp(a: Self) -> Self {
        Self::op_exp_unclamped(a.clamp_between(Self::EXP_LO, Self::EXP_HI))
    }
    #[inline(always)]
    fn op_log(a: Self) -> Self {
        let magnitude = a.abs();
        let safe = magnitude > Self::PROTECT;
        let value = math::ln(if safe { magnitude } else { Self::ONE });
        if safe { value } else { Self::ZERO }
    }
    #[inline(always)]
    fn op_sqrt(a: Self) -> Self {
        a.abs().sqrt()
    }
}

macro_rules! float_basics {
    () => {
        #[inline(always)]
        fn to_f64(self) -> f64 {
            self as f64
        }
        #[inline(always)]
        fn is_finite(self) -> bool {
            self.is_finite()
        }
        #[inline(always)]
        fn abs(self) -> Self {
            self.abs()
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            self.sqrt()
        }
        #[inline(always)]
        fn copysign(self, sign: Self) -> Self {
            self.copysign(sign)
        }
        #[inline(always)]
        fn mul_add(self, a: Self, b: Self) -> Self {
            self.mul_add(a, b)
        }
    };
}

// The split constants are Cephes' values quoted in full; rounding happens at compile time.
#[allow(clippy::excessive_precision)]
impl Real for f64 {
    type Int = i64;
    const NAME: &'static str = "f64";
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const TWO: Self = 2.0;
    const MAX: Self = f64::MAX;
    const EXP_LO: Self = -708.0;
    const EXP_HI: Self = 709.0;
    const PROTECT: Self = 0.001;
    const SIN_POLY: &'static [Self] = &math::taylor::<11>(1, 2, true);
    const EXP_POLY: &'static [Self] = &math::taylor::<14>(0, 1, false);
    const EXPM1_POLY: &'static [Self] = &math::taylor::<13>(1, 1, false);
    const LOG_TERMS: usize = 11;
    // A direct polynomial would need about 20 terms here; the series' division is cheaper.
    const LOG1P_POLY: &'static [Self] = &[];
    // A rational as accurate as f64 would be longer than the expm1 route.
    const TANH_NUMERATOR: &'static [Self] = &[];
    const TANH_DENOMINATOR: &'static [Self] = &[];
    const TANH_SATURATES: Self = 0.0;
    const PIO2_PARTS: [Self; 3] = [
        1.570_796_251_296_997_070_31,
        7.549_789_415_861_596_353_35e-8,
        5.390_302_858_158_119_052_90e-15,
    ];
    const LN2_PARTS: [Self; 2] = [6.931_457_519_531_25e-1, 1.428_606_820_309_417_232_12e-6];
    const TRIG_ACCURATE_BELOW: Self = 1.0e9;
    const TRIG_UNCLAMPED_BELOW: Self = 0.0;

    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    float_basics!();

    #[inline(always)]
    fn round_with_bits(self) -> (Self, i64) {
        // Adding 1.5 * 2^52 pushes the fraction out of the mantissa (round to nearest even);
        // the low mantissa bits then hold the integer in two's complement.
        const MAGIC: f64 = 6_755_399_441_055_744.0;
        let shifted = self + MAGIC;
        let bits = shifted.to_bits() as i64;
        (shifted - MAGIC, (bits << 13) >> 13)
    }
    /// Not fused in f64: the separately rounded product keeps every f64 result
    /// (and so every calibration figure) the bits it had; f32 fuses.
    #[inline(always)]
    fn round_product_with_bits(self, scale: Self) -> (Self, i64) {
        (self * scale).round_with_bits()
    }
    #[inline(always)]
    fn scale_add(self, scale: Self, offset: Self) -> Self {
        self * scale + offset
    }
    #[inline(always)]
    fn pow2(n: i64) -> Self {
        f64::from_bits(((n + 1023) as u64) << 52)
    }
    #[inline(always)]
    fn split_exponent(self) -> (Self, Self) {
        // Shift the mantissa's range so [sqrt(1/2), sqrt(2)) maps onto one
        // exponent (musl's trick): an add, a shift and a mask, no select.
        const SQRT_HALF: u64 = 0x3fe6_a09e_667f_3bcd;
        let shifted = self.to_bits() + (0x3ff0_0000_0000_0000 - SQRT_HALF);
        let e = (shifted >> 52) as i64 - 0x3ff;
        let m = f64::from_bits((shifted & 0x000f_ffff_ffff_ffff) + SQRT_HALF);
        (m, e as f64)
    }
    #[inline(always)]
    fn negate_if(self, flip: i64) -> Self {
        f64::from_bits(self.to_bits() ^ (((flip & 1) as u64) << 63))
    }
}

/// 1.5 * 2^23: adding it rounds an f32 to an integer held in the low mantissa bits.
const ROUND_SHIFT_F32: f32 = 12_582_912.0;

/// The rounded value and its integer from `x + ROUND_SHIFT_F32`.
#[inline(always)]
fn unshift_f32(shifted: f32) -> (f32, i32) {
    let bits = shifted.to_bits() as i32;
    (shifted - ROUND_SHIFT_F32, (bits << 10) >> 10)
}

#[allow(clippy::excessive_precision)]
impl Real for f32 {
    type Int = i32;
    const NAME: &'static str = "f32";
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const TWO: Self = 2.0;
    const MAX: Self = f32::MAX;
    const EXP_LO: Self = -87.0;
    const EXP_HI: Self = 88.0;
    const PROTECT: Self = 0.001;
    // Fitted for least maximum relative error with each coefficient rounded to
    // f32 in turn (Lawson's weighted least squares); model errors 0.10, 0.05 and
    // 0.23 ulp, below the evaluation's own rounding (`math`'s tests bound the total).
    // SIN_POLY's last three were then moved a few ulps (-4, +4, -4) so that its
    // f32 evaluation never exceeds 1 near pi/2 (1.27 ulp at worst, from 1.20),
    // which lets sin and cos drop their clamp where the argument is bounded.
    const SIN_POLY: &'static [Self] = &[
        1.0,
        -0.166_666_6,
        0.008_333_066,
        -0.000_198_097_84,
        2.606_102e-6,
    ];
    const EXP_POLY: &'static [Self] = &[
        1.0,
        1.0,
        0.499_999_94,
        0.166_665_23,
        0.041_668_292,
        0.008_368_532,
        0.001_381_829_6,
    ];
    const EXPM1_POLY: &'static [Self] = &[
        1.0,
        0.499_999_97,
        0.166_665_46,
        0.041_667_443,
        0.008_366_251,
        0.001_386_994,
    ];
    // Unused while LOG1P_POLY below is set.
    const LOG_TERMS: usize = 5;
    // Fitted as the polynomials above; model error 0.10 ulp.
    const LOG1P_POLY: &'static [Self] = &[
        0.333_333_3,
        -0.250_008_2,
        0.200_012_42,
        -0.166_234_09,
        0.142_015_8,
        -0.131_596_1,
        0.127_622_17,
        -0.076_364_39,
    ];
    // Fitted for least maximum relative error on [0, 9.1] (Loeb's linearised
    // iteration with Lawson's weights); model error 0.38 ulp. Eight fused
    // steps and one division, against expm1's eleven operations, division and
    // sign fix-up. Beyond 9.05 tanh rounds to 1 in f32, as this does at 9.05.
    const TANH_NUMERATOR: &'static [Self] = &[
        1.0,
        0.133_744_67,
        0.003_487_801,
        2.048_101_1e-5,
        1.317_726_9e-8,
    ];
    const TANH_DENOMINATOR: &'static [Self] = &[
        1.0,
        0.467_077_82,
        0.025_847_351,
        0.000_327_290_33,
        7.703_944e-7,
    ];
    const TANH_SATURATES: Self = 9.05;
    const PIO2_PARTS: [Self; 3] = [1.570_312_5, 4.837_513e-4, 7.549_79e-8];
    const LN2_PARTS: [Self; 2] = [0.693_359_4, -2.121_944_4e-4];
    const TRIG_ACCURATE_BELOW: Self = 8192.0;
    const TRIG_UNCLAMPED_BELOW: Self = 8192.0;

    /// Saturating: an `f64` beyond `f32`'s range becomes `±f32::MAX`, not infinity,
    /// so constants and data stay finite in either precision.
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32
    }
    float_basics!();

    #[inline(always)]
    fn round_with_bits(self) -> (Self, i32) {
        unshift_f32(self + ROUND_SHIFT_F32)
    }
    #[inline(always)]
    fn round_product_with_bits(self, scale: Self) -> (Self, i32) {
        unshift_f32(self.mul_add(scale, ROUND_SHIFT_F32))
    }
    #[inline(always)]
    fn scale_add(self, scale: Self, offset: Self) -> Self {
        self.mul_add(scale, offset)
    }
    #[inline(always)]
    fn pow2(n: i32) -> Self {
        f32::from_bits(((n + 127) as u32) << 23)
    }
    #[inline(always)]
    fn split_exponent(self) -> (Self, Self) {
        const SQRT_HALF: u32 = 0x3f35_04f3;
        let shifted = self.to_bits() + (0x3f80_0000 - SQRT_HALF);
        let e = (shifted >> 23) as i32 - 0x7f;
        let m = f32::from_bits((shifted & 0x007f_ffff) + SQRT_HALF);
        (m, e as f32)
    }
    #[inline(always)]
    fn negate_if(self, flip: i32) -> Self {
        f32::from_bits(self.to_bits() ^ (((flip & 1) as u32) << 31))
    }
}
