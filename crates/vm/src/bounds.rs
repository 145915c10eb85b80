//! Magnitude bounds of a program's intermediate results over one dataset.
//!
//! `add`, `sub`, `mul`, `div` and `square` saturate into `[-MAX, MAX]`, `exp`
//! clamps its argument and `sin`/`cos` their result, so a program on finite data
//! stays finite (and bounded where promised). On
//! most data those clamps never fire: from the largest magnitude of each
//! column, interval arithmetic bounds every step's result, and where the bound
//! is far below `MAX` (or exp's argument inside its range) the clamp is
//! provably a no-op. The interpreter then runs the step without it: the same bits, two
//! vector operations fewer per chunk (about 20 % of an arithmetic program's
//! time measured with `gpcal bench vm`).

use crate::op::Op;
use crate::real::Real;
use crate::validate::{Source, ValidProgram};

/// A bound below `MAX / MARGIN` proves the clamp a no-op: the margin absorbs
/// the rounding of both the bound and the operation (relative 2^-23 at most).
const MARGIN: f64 = 4.0;

/// Per step of `program`'s plan, whether its saturation (or exp's argument
/// clamp) can be skipped on a dataset whose columns have the largest
/// magnitudes `magnitudes` (written into `out`, one flag per step). Nothing is skipped when a column holds a
/// non-finite value: only finite data has the closure guarantee to keep.
pub(crate) fn unsaturated_steps<T: Real>(
    program: &ValidProgram,
    magnitudes: &[f64],
    out: &mut Vec<bool>,
) {
    out.clear();
    if magnitudes.iter().any(|m| !m.is_finite()) {
        out.resize(program.plan.len(), false);
        return;
    }
    let max = T::MAX.to_f64();
    let limit = max / MARGIN;
    let protect = T::PROTECT.to_f64();
    let exp_hi = T::EXP_HI.to_f64();
    let exp_lo = T::EXP_LO.to_f64();
    let trig_unclamped_below = T::TRIG_UNCLAMPED_BELOW.to_f64();
    let constants = program.constants();
    let mut slots = [0.0f64; crate::validate::MAX_STACK_DEPTH];
    let bound = |source: Source, slots: &[f64]| -> f64 {
        match source {
            Source::Slot(s) => slots[s as usize],
            Source::Var(k) => magnitudes.get(k as usize).copied().unwrap_or(f64::INFINITY),
            Source::Const(k) => constants
                .get(k as usize)
                .map_or(f64::INFINITY, |&c| T::from_f64(c).to_f64().abs()),
        }
    };
    for step in &program.plan {
        let a = bound(step.a, &slots);
        let b = bound(step.b, &slots);
        // A bound on the step's result.
        let raw = match step.op {
            Op::Add | Op::Sub => a + b,
            Op::Mul => a * b,
            // |a / b| with |b| > PROTECT, or the fallback 1.
            Op::Div => (a / protect).max(1.0),
            Op::Square => a * a,
            Op::Aq | Op::Neg | Op::Abs => a,
            // Bounded kernels; the slack covers their last-bit errors.
            Op::Sin | Op::Cos | Op::Tanh => 2.0,
            Op::Exp => 2.0 * a.min(exp_hi).exp(),
            Op::Log => a.max(1.0).ln().max(-protect.ln()) + 1.0,
            Op::Sqrt => a.sqrt() + 1.0,
            Op::Var | Op::Const | Op::Weighted => f64::INFINITY,
        };
        // `raw < limit` is false for NaN, so an unknown bound keeps the clamp.
        let proven = raw < limit;
        out.push(match step.op {
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Square => proven,
            // exp clamps its argument into [EXP_LO, EXP_HI]: idle when |a| is
            // clearly inside (the factor covers the argument's own roundings).
            Op::Exp => a * (1.0 + 1e-3) <= exp_hi.min(-exp_lo),
            // sin and cos clamp their result: idle for arguments where the
            // kernels provably stay in [-1, 1] (`Real::TRIG_UNCLAMPED_BELOW`).
            Op::Sin | Op::Cos => a * (1.0 + 1e-3) <= trig_unclamped_below,
            _ => false,
        });
        slots[step.dst as usize] = if proven { raw } else { max };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infix;

    fn flags<T: Real>(text: &str, magnitudes: &[f64]) -> Vec<bool> {
        let names: Vec<String> = (0..magnitudes.len()).map(|i| format!("x{i}")).collect();
        let program = infix::parse(text, &names)
            .unwrap()
            .validate(names.len())
            .unwrap();
        let mut out = Vec::new();
        unsaturated_steps::<T>(&program, magnitudes, &mut out);
        out
    }

    #[test]
    fn small_data_needs_no_clamp() {
        assert_eq!(flags::<f64>("x0 * x1 + x0 / x1", &[1.0, 1.0]), [true; 3]);
    }

    #[test]
    fn a_possible_overflow_keeps_the_clamp_and_everything_after_it() {
        // 1e200^2 overflows f64; the sum after it reads a clamped value.
        assert_eq!(flags::<f64>("x0 * x0 + 1", &[1e200]), [false, false]);
        // In f32 a product of two 1e20s overflows, in f64 it does not.
        assert_eq!(flags::<f32>("x0 * x0", &[1e20]), [false]);
        assert_eq!(flags::<f64>("x0 * x0", &[1e20]), [true]);
    }

    #[test]
    fn bounded_functions_reset_the_bound() {
        // sin is in [-1, 1] whatever its argument, so the product after it is safe.
        assert_eq!(
            flags::<f64>("sin(x0 * x0) * 3", &[1e200]),
            [false, false, true]
        );
    }

    #[test]
    fn exp_skips_its_argument_clamp_only_inside_its_range() {
        assert_eq!(flags::<f32>("exp(x0)", &[10.0]), [true]);
        assert_eq!(flags::<f32>("exp(x0)", &[100.0]), [false]);
        assert_eq!(flags::<f64>("exp(x0)", &[100.0]), [true]);
        // exp(exp(x0)) with |x0| <= 5: the inner result reaches e^5 = 148.
        assert_eq!(flags::<f32>("exp(exp(x0))", &[5.0]), [true, false]);
    }

    #[test]
    fn f32_trig_skips_its_clamp_only_for_proven_small_arguments() {
        assert_eq!(
            flags::<f32>("sin(x0) + cos(x0 * 100)", &[10.0]),
            [true, true, true, true]
        );
        assert_eq!(flags::<f32>("sin(x0 * 1000)", &[10.0]), [true, false]);
        // f64 keeps the clamp: its kernel was not checked peak by peak.
        assert_eq!(flags::<f64>("sin(x0)", &[1.0]), [false]);
    }

    #[test]
    fn non_finite_data_keeps_every_clamp() {
        assert_eq!(flags::<f64>("x0 + x1", &[1.0, f64::INFINITY]), [false]);
    }
}
