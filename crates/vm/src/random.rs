//! Random programs for benchmarks, tests and fuzz seeds.
//!
//! The GP engine has its own initialisers (ramped half-and-half, PTC2); this is
//! the simple generator the throughput protocol needs: a uniform target length,
//! a tree grown to exactly that length where the function set allows.

use rand::{Rng, RngExt};

use crate::op::Op;
use crate::program::{Instr, Program};

/// Longest program [`random_program`] builds (keeps the stack far below its limit).
pub const MAX_RANDOM_LENGTH: usize = 255;

/// What random programs are made of.
#[derive(Clone, Debug)]
pub struct RandomSpec<'a> {
    pub num_vars: usize,
    pub functions: &'a [Op],
    pub max_length: usize,
    /// Constants are drawn uniformly from this range.
    pub constant_range: (f64, f64),
    /// Probability that a leaf is a variable rather than a constant.
    pub variable_probability: f64,
    /// Probability that a variable leaf is weighted (its weight drawn like a
    /// constant). At 0 no extra random draw is made, so the programs are the
    /// ones this generator always gave.
    pub weighted_probability: f64,
}

/// A random valid program with length in `1..=max_length` (clamped to
/// [`MAX_RANDOM_LENGTH`]).
pub fn random_program<R: Rng + ?Sized>(rng: &mut R, spec: &RandomSpec) -> Program {
    let max_length = spec.max_length.clamp(1, MAX_RANDOM_LENGTH);
    let target = rng.random_range(1..=max_length);
    let mut program = Program::default();
    grow(rng, spec, target, &mut program);
    program
}

fn grow<R: Rng + ?Sized>(rng: &mut R, spec: &RandomSpec, target: usize, program: &mut Program) {
    let unary: Vec<Op> = spec
        .functions
        .iter()
        .copied()
        .filter(|op| op.arity() == 1)
        .collect();
    let binary: Vec<Op> = spec
        .functions
        .iter()
        .copied()
        .filter(|op| op.arity() == 2)
        .collect();
    let can_unary = target >= 2 && !unary.is_empty();
    let can_binary = target >= 3 && !binary.is_empty();
    if !can_unary && !can_binary {
        push_leaf(rng, spec, program);
        return;
    }
    let pick_binary =
        can_binary && (!can_unary || rng.random_range(0..spec.functions.len()) < binary.len());
    if pick_binary {
        let left = rng.random_range(1..target - 1);
        grow(rng, spec, left, program);
        grow(rng, spec, target - 1 - left, program);
        program
            .code
            .push(Instr::function(binary[rng.random_range(0..binary.len())]));
    } else {
        grow(rng, spec, target - 1, program);
        program
            .code
            .push(Instr::function(unary[rng.random_range(0..unary.len())]));
    }
}

fn push_leaf<R: Rng + ?Sized>(rng: &mut R, spec: &RandomSpec, program: &mut Program) {
    let (lo, hi) = spec.constant_range;
    let draw_constant = |rng: &mut R, program: &mut Program| -> u16 {
        program.constants.push(if lo < hi {
            rng.random_range(lo..hi)
        } else {
            lo
        });
        (program.constants.len() - 1) as u16
    };
    if spec.num_vars > 0 && rng.random_bool(spec.variable_probability) {
        let variable = rng.random_range(0..spec.num_vars) as u16;
        if spec.weighted_probability > 0.0 && rng.random_bool(spec.weighted_probability.min(1.0)) {
            let weight = draw_constant(rng, program);
            program.code.push(Instr::weighted(variable, weight));
        } else {
            program.code.push(Instr::var(variable));
        }
    } else {
        let index = draw_constant(rng, program);
        program.code.push(Instr::constant(index));
    }
}
