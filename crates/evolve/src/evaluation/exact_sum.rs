//! Sums of doubles that do not depend on the order they are added in.
//!
//! Every finite double is an integer multiple of 2^-1074 below 2^1024, so a
//! fixed-point number of about 2,100 bits holds any sum of them exactly
//! (Kulisch's long accumulator). Adding is then associative, and a sum
//! split among threads or MPI ranks in any way, its parts combined in any
//! order, rounds to the same double. gpcal sums rows in fixed-size chunks
//! (plain, fast double sums within a chunk) and chunks exactly, so the
//! result is the same for any partition of the rows aligned to the chunks.

/// Bits of a limb's digit: limbs hold 32-bit digits in 64-bit integers, so
/// carries wait until [`ExactSum::normalise`] (every add moves a limb by
/// less than 2^32, and 2^30 adds fit before one could overflow).
const DIGIT: u32 = 32;
/// Limbs: 2,098 bits of doubles' range (2^-1074 to 2^1024) in 66, and two
/// more so sums of up to 2^64 doubles near the largest do not overflow.
pub const LIMBS: usize = 68;
/// Adds between normalisations, far below the 2^31 a limb could take.
const ADDS_BEFORE_CARRY: u32 = 1 << 30;

/// An exact sum of doubles, rounded once at the end ([`ExactSum::value`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExactSum {
    /// Little-endian digits of the sum in units of 2^-1074, each limb's
    /// weight 2^(32 i); carries pending until normalised.
    limbs: [i64; LIMBS],
    /// Adds since the last normalisation.
    adds: u32,
    /// Non-finite terms seen: they decide the sum, whatever their order.
    nan: bool,
    positive_infinity: bool,
    negative_infinity: bool,
}

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum {
            limbs: [0; LIMBS],
            adds: 0,
            nan: false,
            positive_infinity: false,
            negative_infinity: false,
        }
    }
}

impl ExactSum {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `x` exactly.
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.nan |= x.is_nan();
            self.positive_infinity |= x == f64::INFINITY;
            self.negative_infinity |= x == f64::NEG_INFINITY;
            return;
        }
        let bits = x.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as u32;
        let fraction = bits & ((1u64 << 52) - 1);
        // x = mantissa * 2^(shift - 1074): subnormals have exponent 0 and no hidden bit.
        let (mantissa, shift) = if exponent == 0 {
            (fraction, 0)
        } else {
            (fraction | (1u64 << 52), exponent - 1)
        };
        if mantissa == 0 {
            return;
        }
        let (limb, offset) = ((shift / DIGIT) as usize, shift % DIGIT);
        let spread = u128::from(mantissa) << offset;
        let sign = if x < 0.0 { -1 } else { 1 };
        for k in 0..3 {
            let digit = ((spread >> (DIGIT * k)) & 0xffff_ffff) as i64;
            if digit != 0 {
                self.limbs[limb + k as usize] += sign * digit;
            }
        }
        self.adds += 1;
        if self.adds >= ADDS_BEFORE_CARRY {
            self.normalise();
        }
    }

    /// Adds every value of `other` exactly (what a split sum's parts need).
    pub fn merge(&mut self, other: &ExactSum) {
        self.normalise();
        let mut other = other.clone();
        other.normalise();
        for (a, b) in self.limbs.iter_mut().zip(other.limbs) {
            *a += b;
        }
        self.adds = 2;
        self.nan |= other.nan;
        self.positive_infinity |= other.positive_infinity;
        self.negative_infinity |= other.negative_infinity;
    }

    /// The limbs with every carry done: each in [0, 2^32) but the top,
    /// which carries the sign (two's complement in base 2^32). One
    /// representation per value, so equal sums compare equal.
    pub fn normalise(&mut self) {
        let mut carry = 0i64;
        for limb in self.limbs.iter_mut().take(LIMBS - 1) {
            let v = *limb + carry;
            carry = v >> DIGIT;
            *limb = v & 0xffff_ffff;
        }
        self.limbs[LIMBS - 1] += carry;
        self.adds = 0;
    }

    /// The normalised limbs, for carrying the sum elsewhere (an MPI
    /// reduction adds them limb by limb: each below 2^32, so 2^30 parts fit).
    pub fn limbs(&mut self) -> [i64; LIMBS] {
        self.normalise();
        self.limbs
    }

    /// Non-finite terms seen, as flags: NaN, +inf, -inf.
    pub fn specials(&self) -> [bool; 3] {
        [self.nan, self.positive_infinity, self.negative_infinity]
    }

    /// A sum from limbs (added limb by limb from normalised parts) and
    /// special flags (or-ed), as [`ExactSum::limbs`] and [`ExactSum::specials`] gave.
    pub fn from_parts(limbs: [i64; LIMBS], specials: [bool; 3]) -> Self {
        let mut sum = ExactSum {
            limbs,
            adds: 2,
            nan: specials[0],
            positive_infinity: specials[1],
            negative_infinity: specials[2],
        };
        sum.normalise();
        sum
    }

    /// The sum rounded to the nearest double (ties to even); infinite when
    /// beyond the doubles, NaN for NaN terms or infinities of both signs.
    pub fn value(&self) -> f64 {
        if self.nan || (self.positive_infinity && self.negative_infinity) {
            return f64::NAN;
        }
        if self.positive_infinity {
            return f64::INFINITY;
        }
        if self.negative_infinity {
            return f64::NEG_INFINITY;
        }
        let mut n = self.clone();
        n.normalise();
        let negative = n.limbs[LIMBS - 1] < 0;
        if negative {
            // The magnitude: two's complement negation in base 2^32.
            let mut borrow = 1i64;
            for limb in n.limbs.iter_mut() {
                let v = (!*limb & 0xffff_ffff) + borrow;
                borrow = v >> DIGIT;
                *limb = v & 0xffff_ffff;
            }
        }
        let Some(top) = n.limbs.iter().rposition(|&l| l != 0) else {
            return 0.0;
        };
        // The top three digits (at least 65 significant bits), with a sticky
        // bit for anything below: enough to round to 53 bits correctly.
        let low = top.saturating_sub(2);
        let mut window: u128 = 0;
        for k in (low..=top).rev() {
            window = (window << DIGIT) | n.limbs[k] as u128;
        }
        let sticky = n.limbs[..low].iter().any(|&l| l != 0);
        let magnitude = round_scaled(window, sticky, (DIGIT as i32) * low as i32 - 1074);
        if negative { -magnitude } else { magnitude }
    }
}

/// `(window + sticky) * 2^scale` rounded once to the nearest double, ties
/// to even, where `sticky` says nonzero bits lie below the window.
fn round_scaled(window: u128, sticky: bool, scale: i32) -> f64 {
    let bits = 128 - window.leading_zeros() as i32;
    // The exponent of the value's leading bit, and how many bits the double
    // keeps: 53, fewer for a subnormal.
    let leading = bits - 1 + scale;
    let keep = if leading >= -1022 {
        53
    } else {
        53 - (-1022 - leading)
    };
    if keep <= 0 {
        // Below half the smallest subnormal (or exactly half: ties to even, 0).
        let half = keep == 0 && (window.count_ones() > 1 || sticky);
        return if half { f64::from_bits(1) } else { 0.0 };
    }
    let drop = bits - keep;
    let (mut kept, exponent) = if drop > 0 {
        let kept = window >> drop;
        let rest = window & ((1u128 << drop) - 1);
        let half = 1u128 << (drop - 1);
        let up = rest > half || (rest == half && (sticky || kept & 1 == 1));
        (kept + u128::from(up), scale + drop)
    } else {
        // The whole window fits (the sticky bits lie far below it only when
        // the window is full, so here nothing is below).
        (window << -drop, scale + drop)
    };
    let mut exponent = exponent;
    if kept >> keep != 0 {
        // Rounding carried into a new bit.
        kept >>= 1;
        exponent += 1;
    }
    // kept * 2^exponent, kept below 2^53: exact in two power-of-two steps.
    let value = kept as f64;
    scale_by_power_of_two(value, exponent)
}

/// `x * 2^e` for an `x` whose product is a double (or overflows to infinity), exactly.
fn scale_by_power_of_two(mut x: f64, mut e: i32) -> f64 {
    // Steps within the normal range keep every product exact.
    while e > 1000 {
        x *= 2f64.powi(1000);
        e -= 1000;
        if x.is_infinite() {
            return x;
        }
    }
    while e < -1000 {
        // Only reached for values that end subnormal or normal: the
        // significand has at most `keep` bits, so halving stays exact.
        x *= 2f64.powi(-1000);
        e += 1000;
    }
    x * 2f64.powi(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact(values: &[f64]) -> f64 {
        let mut s = ExactSum::new();
        for &v in values {
            s.add(v);
        }
        s.value()
    }

    #[test]
    fn one_value_comes_back_exactly() {
        for v in [
            0.0,
            1.0,
            -1.5,
            0.1,
            1e300,
            -1e-300,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::from_bits(1),
            f64::from_bits(0x000f_ffff_ffff_ffff),
            std::f64::consts::PI,
        ] {
            assert_eq!(exact(&[v]).to_bits(), (v + 0.0).to_bits(), "{v:e}");
        }
    }

    #[test]
    fn sums_are_exact_where_doubles_lose_digits() {
        assert_eq!(exact(&[1e16, 1.0, -1e16]), 1.0);
        assert_eq!(exact(&[1e308, 1e308, -1e308]), 1e308);
        // The three doubles' exact sum is 2^-55 (plain doubles give twice that).
        assert_eq!(exact(&[0.1, 0.2, -0.3]), 2f64.powi(-55));
        // 2^53 + 1 rounds to even; with a tiny extra term it rounds up.
        let big = 2f64.powi(53);
        assert_eq!(exact(&[big, 1.0]), big);
        assert_eq!(exact(&[big, 1.0, 1e-300]), big + 2.0);
        assert_eq!(exact(&[f64::MAX, f64::MAX]), f64::INFINITY);
    }

    #[test]
    fn any_order_and_any_split_give_the_same_bits() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let values: Vec<f64> = (0..2000)
            .map(|_| {
                let m: f64 = rng.random_range(-1.0..1.0);
                m * 10f64.powi(rng.random_range(-30..30))
            })
            .collect();
        let whole = exact(&values);
        let mut reversed = values.clone();
        reversed.reverse();
        assert_eq!(exact(&reversed).to_bits(), whole.to_bits());
        for parts in [2, 3, 7] {
            let mut total = ExactSum::new();
            for chunk in values.chunks(values.len().div_ceil(parts)).rev() {
                let mut part = ExactSum::new();
                for &v in chunk {
                    part.add(v);
                }
                let carried = ExactSum::from_parts(part.limbs(), part.specials());
                total.merge(&carried);
            }
            assert_eq!(total.value().to_bits(), whole.to_bits(), "{parts} parts");
        }
        // Against the same sum done in 128-bit integers of a fixed grid.
        let grid: Vec<f64> = (0..500).map(|i| (i as f64 - 250.0) * 0.125).collect();
        let reference: f64 = grid.iter().map(|v| (v * 8.0) as i128).sum::<i128>() as f64 / 8.0;
        assert_eq!(exact(&grid), reference);
    }

    #[test]
    fn non_finite_terms_decide_the_sum() {
        assert!(exact(&[1.0, f64::NAN]).is_nan());
        assert_eq!(exact(&[1.0, f64::INFINITY]), f64::INFINITY);
        assert_eq!(exact(&[f64::NEG_INFINITY, 5.0]), f64::NEG_INFINITY);
        assert!(exact(&[f64::INFINITY, f64::NEG_INFINITY]).is_nan());
        assert_eq!(exact(&[-0.0]), 0.0);
        assert_eq!(exact(&[]), 0.0);
    }

    /// Against an independent exact sum: doubles between 2^-20 and 2^20 are
    /// multiples of 2^-72, so 2^72 times their sum is an i128, and i128 to
    /// f64 rounds to nearest, ties to even.
    #[test]
    fn sums_round_as_the_exact_integer_sum_does() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        for trial in 0..200 {
            let values: Vec<f64> = (0..1 + trial * 10)
                .map(|_| {
                    let m: f64 = rng.random_range(-2.0..2.0);
                    m * 2f64.powi(rng.random_range(-19..19))
                })
                .collect();
            let scale = 2f64.powi(72);
            let integer: i128 = values.iter().map(|v| (v * scale) as i128).sum();
            let reference = integer as f64 / scale;
            assert_eq!(
                exact(&values).to_bits(),
                reference.to_bits(),
                "trial {trial}"
            );
        }
    }
}
