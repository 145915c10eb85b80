//! Vectorizable sin, cos, tanh, exp and ln.
//!
//! std's transcendental functions are calls into libm, which LLVM cannot
//! vectorize; these kernels are straight-line code (range reduction by bit
//! tricks, a polynomial by Horner's rule, selects instead of branches),
//! so a loop over a block compiles to packed SIMD. Polynomials use fused
//! multiply-add ([`Real::mul_add`]): one instruction per Horner step on
//! AVX2/AVX-512, and libm's exact software fma on CPUs without FMA (slow there,
//! but the same bits), so results are bit-identical on every CPU and at every
//! SIMD width: the same seed gives the same run on any machine.
//!
//! Accuracy against std, measured by the tests at the bottom of this file over
//! a million inputs each (the test asserts these bounds):
//!
//! | kernel | domain | f64 max error | f32 max error |
//! |--------|--------|---------------|---------------|
//! | `sin`, `cos` | `|x| <= 1e4` | 2 ulp (abs 2e-16 near zeros) | 2 ulp (abs 1e-7 near zeros) |
//! | `exp` | `[EXP_LO, EXP_HI]` | 2 ulp | 2 ulp |
//! | `ln` | normal positive | 3 ulp (2.2 seen, just below sqrt(1/2)) | 2 ulp |
//! | `tanh` | all finite | 3 ulp | 3 ulp (2.4 seen, near x = 7) |
//!
//! f64 tanh is built on expm1; f32 tanh is one rational minimax fit (eight
//! fused steps and a division: fewer vector operations, and the division runs
//! on the divider, beside other work).
//!
//! Beyond [`Real::TRIG_ACCURATE_BELOW`], sin and cos lose accuracy as the
//! reduction runs out of bits, but their results stay finite and in `[-1, 1]`.

use crate::real::Real;

/// `1/k!` for `k` in `0..24`, the Taylor coefficients of exp, sin and cos.
const INV_FACTORIAL: [f64; 24] = {
    let mut table = [1.0; 24];
    let mut k = 1;
    while k < 24 {
        table[k] = table[k - 1] / k as f64;
        k += 1;
    }
    table
};

/// Taylor coefficients `sign^j / (first + step j)!` for `j < N` (the f64 kernels').
pub(crate) const fn taylor<const N: usize>(first: usize, step: usize, alternate: bool) -> [f64; N] {
    let mut out = [0.0; N];
    let mut j = 0;
    while j < N {
        let c = INV_FACTORIAL[first + step * j];
        out[j] = if alternate && j % 2 == 1 { -c } else { c };
        j += 1;
    }
    out
}

/// `sum_j coefficients[j] z^j` by Horner's rule, one fused multiply-add per term.
#[inline(always)]
fn horner<T: Real>(z: T, coefficients: &[T]) -> T {
    let mut acc = coefficients[coefficients.len() - 1];
    for &c in coefficients[..coefficients.len() - 1].iter().rev() {
        acc = acc.mul_add(z, c);
    }
    acc
}

/// sin(r) for `|r| <= pi/2` (one odd polynomial: no quadrant select).
#[inline(always)]
fn sin_half_turn<T: Real>(r: T) -> T {
    r * horner(r * r, T::SIN_POLY)
}

/// `x - t (p0 + p1 + p2)`: `t` turns of a split pi or pi/2. The leading
/// product is exact, so fusing each step only drops roundings.
#[inline(always)]
fn subtract_turns<T: Real>(x: T, t: T, [p0, p1, p2]: [T; 3]) -> T {
    let minus_t = -t;
    minus_t.mul_add(p2, minus_t.mul_add(p1, minus_t.mul_add(p0, x)))
}

/// Sine; finite and in `[-1, 1]` for every finite input.
///
/// `x = n pi + r` with `|r| <= pi/2`, `sin x = (-1)^n sin r`.
#[inline(always)]
pub fn sin<T: Real>(x: T) -> T {
    sin_unclamped(x).clamp_between(-T::ONE, T::ONE)
}

/// [`sin`] without its final clamp: the same value wherever
/// `|x| <= Real::TRIG_UNCLAMPED_BELOW`.
#[inline(always)]
pub fn sin_unclamped<T: Real>(x: T) -> T {
    let (r, parity) = sin_reduced(x);
    sin_half_turn(r).negate_if(parity)
}

/// `(r, n)` with `x = n pi + r`, `|r| <= pi/2` (up to the reduction's rounding).
#[inline(always)]
fn sin_reduced<T: Real>(x: T) -> (T, T::Int) {
    let (n, parity) = x.round_product_with_bits(T::from_f64(std::f64::consts::FRAC_1_PI));
    // pi split as twice pi/2's parts (exact), so `n pi` needs no doubling of n.
    let [p0, p1, p2] = T::PIO2_PARTS;
    (subtract_turns(x, n, [p0 + p0, p1 + p1, p2 + p2]), parity)
}

/// Cosine; finite and in `[-1, 1]` for every finite input.
///
/// `x = (n - 1/2) pi + r` with `|r| <= pi/2`, `cos x = (-1)^n sin r`.
#[inline(always)]
pub fn cos<T: Real>(x: T) -> T {
    cos_unclamped(x).clamp_between(-T::ONE, T::ONE)
}

/// [`cos`] without its final clamp, as [`sin_unclamped`].
#[inline(always)]
pub fn cos_unclamped<T: Real>(x: T) -> T {
    let (r, parity) = cos_reduced(x);
    sin_half_turn(r).negate_if(parity)
}

/// `(r, n)` with `x = (n - 1/2) pi + r`, `|r| <= pi/2` (up to rounding).
#[inline(always)]
fn cos_reduced<T: Real>(x: T) -> (T, T::Int) {
    let (n, parity) = x
        .scale_add(T::from_f64(std::f64::consts::FRAC_1_PI), T::HALF)
        .round_with_bits();
    // 2n - 1 in one exact fused step (n is an integer well inside the mantissa).
    (
        subtract_turns(x, n.mul_add(T::TWO, -T::ONE), T::PIO2_PARTS),
        parity,
    )
}

/// Split `x = k ln2 + r` with `|r| <= ln2 / 2`.
#[inline(always)]
fn reduce_ln2<T: Real>(x: T) -> (T, T::Int) {
    let (n, k) = x.round_product_with_bits(T::from_f64(std::f64::consts::LOG2_E));
    let [l0, l1] = T::LN2_PARTS;
    ((-n).mul_add(l1, (-n).mul_add(l0, x)), k)
}

/// e^x for `x` in `[EXP_LO, EXP_HI]` (the caller clamps).
#[inline(always)]
pub fn exp<T: Real>(x: T) -> T {
    let (r, k) = reduce_ln2(x);
    horner(r, T::EXP_POLY) * T::pow2(k)
}

/// e^x - 1 without cancellation near zero, for `x` in `[0, EXP_HI]`.
#[inline(always)]
fn exp_minus_one<T: Real>(x: T) -> T {
    let (r, k) = reduce_ln2(x);
    let scale = T::pow2(k);
    // r * (1 + r/2 + r^2/6 + ...) is e^r - 1 with full relative accuracy.
    let e_r_minus_one = r * horner(r, T::EXPM1_POLY);
    e_r_minus_one * scale + (scale - T::ONE)
}

/// Hyperbolic tangent, in `[-1, 1]`.
#[inline(always)]
pub fn tanh<T: Real>(x: T) -> T {
    if !T::TANH_NUMERATOR.is_empty() {
        // Odd, so the sign needs no fix-up; Q >= 1 (positive coefficients).
        let c = x.clamp_between(-T::TANH_SATURATES, T::TANH_SATURATES);
        let z = c * c;
        return (c * horner(z, T::TANH_NUMERATOR) / horner(z, T::TANH_DENOMINATOR))
            .clamp_between(-T::ONE, T::ONE);
    }
    let doubled = (x.abs() + x.abs()).clamp_between(T::ZERO, T::EXP_HI);
    let e = exp_minus_one(doubled);
    (e / (e + T::TWO)).copysign(x)
}

/// Natural logarithm of a normal positive number (the caller guarantees it).
#[inline(always)]
pub fn ln<T: Real>(x: T) -> T {
    let (m, e) = x.split_exponent();
    let ln_m = if T::LOG1P_POLY.is_empty() {
        // ln m = 2 atanh(s) = 2 (s + s^3/3 + s^5/5 + ...), s = (m-1)/(m+1), |s| < 0.172.
        let s = (m - T::ONE) / (m + T::ONE);
        let z = s * s;
        let mut acc = T::from_f64(1.0 / (2 * T::LOG_TERMS - 1) as f64);
        let mut j = T::LOG_TERMS - 1;
        while j > 0 {
            j -= 1;
            acc = acc.mul_add(z, T::from_f64(1.0 / (2 * j + 1) as f64));
        }
        (s + s) * acc
    } else {
        // ln(1 + f) = f - f^2/2 + f^3 P(f), f = m - 1 (exact): no division,
        // which would queue behind every other division and square root.
        let f = m - T::ONE;
        let u = horner(f, T::LOG1P_POLY).mul_add(f, -T::HALF);
        u.mul_add(f * f, f)
    };
    let [l0, l1] = T::LN2_PARTS;
    // e * l0 is exact, so fusing it changes no bits; f32 fuses e * l1 too.
    e.mul_add(l0, e.scale_add(l1, ln_m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    /// Distance in units in the last place, plus an absolute floor for results near zero.
    fn ulps_f64(got: f64, want: f64, abs_floor: f64) -> f64 {
        if (got - want).abs() <= abs_floor {
            return 0.0;
        }
        let ulp = (want.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
        (got - want).abs() / ulp
    }

    fn ulps_f32(got: f32, want: f64, abs_floor: f64) -> f64 {
        let got = got as f64;
        if (got - want).abs() <= abs_floor {
            return 0.0;
        }
        let ulp = (want.abs() * f32::EPSILON as f64).max(f32::MIN_POSITIVE as f64);
        (got - want).abs() / ulp
    }

    type Sample = fn(&mut Pcg64Mcg) -> f64;

    fn worst_f64(
        kernel: fn(f64) -> f64,
        reference: fn(f64) -> f64,
        sample: Sample,
        floor: f64,
    ) -> f64 {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        (0..1_000_000)
            .map(|_| {
                let x = sample(&mut rng);
                ulps_f64(kernel(x), reference(x), floor)
            })
            .fold(0.0, f64::max)
    }

    fn worst_f32(
        kernel: fn(f32) -> f32,
        reference: fn(f64) -> f64,
        sample: Sample,
        floor: f64,
    ) -> f64 {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        (0..1_000_000)
            .map(|_| {
                let x = sample(&mut rng) as f32;
                ulps_f32(kernel(x), reference(x as f64), floor)
            })
            .fold(0.0, f64::max)
    }

    fn wide(rng: &mut Pcg64Mcg) -> f64 {
        rng.random_range(-1.0e4..1.0e4)
    }
    fn narrow(rng: &mut Pcg64Mcg) -> f64 {
        rng.random_range(-4.0..4.0)
    }
    fn exp_range(rng: &mut Pcg64Mcg) -> f64 {
        rng.random_range(-87.0..88.0)
    }
    fn positive_log_uniform(rng: &mut Pcg64Mcg) -> f64 {
        10f64.powf(rng.random_range(-30.0..30.0))
    }
    fn near_one(rng: &mut Pcg64Mcg) -> f64 {
        rng.random_range(0.5..2.0)
    }

    #[test]
    fn sin_cos_within_two_ulps() {
        for sample in [wide as Sample, narrow] {
            assert!(worst_f64(sin, f64::sin, sample, 2e-16) <= 2.0);
            assert!(worst_f64(cos, f64::cos, sample, 2e-16) <= 2.0);
            assert!(worst_f32(sin, f64::sin, sample, 1e-7) <= 2.0);
            assert!(worst_f32(cos, f64::cos, sample, 1e-7) <= 2.0);
        }
    }

    #[test]
    fn exp_within_two_ulps() {
        let f64_range: Sample = |rng| rng.random_range(-708.0..709.0);
        assert!(worst_f64(exp, f64::exp, f64_range, 0.0) <= 2.0);
        assert!(worst_f64(exp, f64::exp, narrow, 0.0) <= 2.0);
        assert!(worst_f32(exp, f64::exp, exp_range, 0.0) <= 2.0);
        assert!(worst_f32(exp, f64::exp, narrow, 0.0) <= 2.0);
    }

    #[test]
    fn ln_within_three_ulps() {
        for sample in [positive_log_uniform as Sample, near_one] {
            assert!(worst_f64(ln, f64::ln, sample, 0.0) <= 3.0);
            assert!(worst_f32(ln, f64::ln, sample, 0.0) <= 2.0);
        }
    }

    #[test]
    fn tanh_within_three_ulps() {
        let tiny: Sample = |rng| rng.random_range(-1e-3..1e-3);
        let far: Sample = |rng| rng.random_range(-50.0..50.0);
        for sample in [narrow as Sample, tiny, far] {
            assert!(worst_f64(tanh, f64::tanh, sample, 0.0) <= 3.0);
            assert!(worst_f32(tanh, f64::tanh, sample, 0.0) <= 3.0);
        }
    }

    /// The rational f32 tanh overshoots 1 by an ulp above x = 8.27 before its
    /// clamp; every f32 from 7 to 12 (where that happens) stays in [-1, 1],
    /// and from 9.05 on it is exactly 1, as tanh rounds in f32.
    #[test]
    fn f32_tanh_never_leaves_the_unit_interval() {
        let mut x = 7.0f32;
        while x < 12.0 {
            assert!(
                tanh(x) <= 1.0 && tanh(-x) >= -1.0,
                "tanh({x}) = {}",
                tanh(x)
            );
            if x >= 9.05 {
                assert_eq!(tanh(x), 1.0, "tanh({x}) saturates");
            }
            x = f32::from_bits(x.to_bits() + 1);
        }
    }

    /// Why f32 sin and cos may skip their clamp below `TRIG_UNCLAMPED_BELOW`.
    /// Both evaluate `sin_half_turn` on a reduced argument `r`. Where
    /// `|r| < pi/2 - 2e-3`, `|sin r| < 1 - 2e-6` and the kernel (2 ulp) stays
    /// below 1; every f32 `r` from there to `pi/2 + 1e-3` is checked here, and
    /// the next test shows the reduction never reaches past that.
    #[test]
    fn f32_sin_half_turn_stays_in_the_unit_interval_near_its_peak() {
        let mut r = (std::f64::consts::FRAC_PI_2 - 2e-3) as f32;
        let mut checked = 0;
        while (r as f64) <= std::f64::consts::FRAC_PI_2 + 1e-3 {
            assert!(
                sin_half_turn(r) <= 1.0 && sin_half_turn(-r) >= -1.0,
                "at {r}"
            );
            r = f32::from_bits(r.to_bits() + 1);
            checked += 1;
        }
        assert!(checked > 20_000);
    }

    #[test]
    fn f32_trig_reduction_stays_near_a_half_turn_below_the_unclamped_bound() {
        let limit = f32::TRIG_UNCLAMPED_BELOW;
        let within = |r: f32| (r.abs() as f64) <= std::f64::consts::FRAC_PI_2 + 1e-3;
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        for _ in 0..200_000 {
            let x = rng.random_range(-limit..=limit);
            assert!(
                within(sin_reduced(x).0) && within(cos_reduced(x).0),
                "at {x}"
            );
        }
        // Reductions switch turns at odd multiples of pi/2 (sin) and of pi (cos):
        // check the floats around every switch up to the bound.
        let mut k = 0.0f64;
        while k * std::f64::consts::FRAC_PI_2 <= limit as f64 {
            let centre = (k * std::f64::consts::FRAC_PI_2) as f32;
            let mut x = f32::from_bits(centre.to_bits().saturating_sub(200));
            for _ in 0..400 {
                for v in [x, -x] {
                    assert!(
                        within(sin_reduced(v).0) && within(cos_reduced(v).0),
                        "at {v}"
                    );
                }
                x = f32::from_bits(x.to_bits() + 1);
            }
            k += 1.0;
        }
    }

    #[test]
    fn unclamped_trig_matches_the_clamped_kernels_in_range() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        for _ in 0..200_000 {
            let x = rng.random_range(-f32::TRIG_UNCLAMPED_BELOW..f32::TRIG_UNCLAMPED_BELOW);
            assert_eq!(sin_unclamped(x).to_bits(), sin(x).to_bits());
            assert_eq!(cos_unclamped(x).to_bits(), cos(x).to_bits());
        }
    }

    #[test]
    fn huge_trig_arguments_stay_bounded() {
        for x in [1e10, -3e15, 1e300, f64::MAX, -f64::MAX] {
            assert!(sin(x).abs() <= 1.0 && cos(x).abs() <= 1.0);
            let x32 = (x as f32).clamp(-f32::MAX, f32::MAX);
            assert!(sin(x32).abs() <= 1.0 && cos(x32).abs() <= 1.0);
        }
    }
}
