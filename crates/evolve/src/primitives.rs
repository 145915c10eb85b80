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
    /// New weighted leaves draw their weight like a constant (from
    /// `constant_range`) instead of 1, as Operon draws its leaves'
    /// coefficients: without local search, the scale of each input is then
    /// searched from the start rather than only by small perturbations.
    pub random_weights: bool,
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
            random_weights: false,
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
    /// (weighted, with weight 1 or a random one, if the set says so) or a
    /// random constant.
    pub(crate) fn push_terminal<R: Rng + ?Sized>(&self, rng: &mut R, program: &mut Program) {
        if self.num_vars > 0 && rng.random_bool(self.variable_probability.clamp(0.0, 1.0)) {
            let variable = rng.random_range(0..self.num_vars) as u16;
            if self.weighted_variables {
                program
                    .code
                    .push(Instr::weighted(variable, program.constants.len() as u16));
                let weight = if self.random_weights {
                    self.random_constant(rng)
                } else {
                    1.0
                };
                program.constants.push(weight);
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
