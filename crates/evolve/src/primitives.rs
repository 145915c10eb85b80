//! What programs are built from, and how big they may grow.

use gpcal_vm::{Instr, Op, Program};
use rand::{Rng, RngExt};

/// Length and depth limits every operator respects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    pub max_length: usize,
    pub max_depth: usize,
}

/// The function and terminal sets (Koza's F and T, with the ephemeral random constant R).
#[derive(Clone, Debug, PartialEq)]
pub struct PrimitiveSet {
    pub functions: Vec<Op>,
    pub num_vars: usize,
    /// Ephemeral random constants are drawn uniformly from this range.
    pub constant_range: (f64, f64),
    /// Probability that a new terminal is a variable rather than a constant.
    pub variable_probability: f64,
    /// New variables enter as weighted leaves `w * x` with `w = 1` (one
    /// node, as Operon's): local search then scales every input without
    /// structure search having to find a constant and a product for it.
    pub weighted_variables: bool,
}

impl PrimitiveSet {
    /// Functions and variables, constants in `[-1, 1]`, terminals half variables.
    pub fn new(functions: &[Op], num_vars: usize) -> Self {
        let functions: Vec<Op> = functions
            .iter()
            .copied()
            .filter(|op| !op.is_leaf())
            .collect();
        PrimitiveSet {
            functions,
            num_vars,
            constant_range: (-1.0, 1.0),
            variable_probability: 0.5,
            weighted_variables: false,
        }
    }

    pub(crate) fn random_function<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        max_arity: usize,
    ) -> Option<Op> {
        let fitting: Vec<Op> = self
            .functions
            .iter()
            .copied()
            .filter(|op| op.arity() <= max_arity)
            .collect();
        (!fitting.is_empty()).then(|| fitting[rng.random_range(0..fitting.len())])
    }

    pub(crate) fn random_constant<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let (lo, hi) = self.constant_range;
        if lo < hi {
            rng.random_range(lo..hi)
        } else {
            lo
        }
    }

    /// Append a random terminal to `program` (one node): a variable
    /// (weighted with weight 1 if the set says so) or a random constant.
    pub(crate) fn push_terminal<R: Rng + ?Sized>(&self, rng: &mut R, program: &mut Program) {
        if self.num_vars > 0 && rng.random_bool(self.variable_probability.clamp(0.0, 1.0)) {
            let variable = rng.random_range(0..self.num_vars) as u16;
            if self.weighted_variables {
                program
                    .code
                    .push(Instr::weighted(variable, program.constants.len() as u16));
                program.constants.push(1.0);
            } else {
                program.code.push(Instr::var(variable));
            }
        } else {
            let value = self.random_constant(rng);
            program
                .code
                .push(Instr::constant(program.constants.len() as u16));
            program.constants.push(value);
        }
    }
}
