//! A plain recursive evaluator: the independent truth the VM is tested against.
//!
//! It walks the postfix array as a tree, one row at a time, with no plan, no
//! blocks and no SIMD. With [`Kernels::Vm`] it applies the same scalar
//! definitions as the VM (so the two must agree to the bit); with
//! [`Kernels::Std`] it uses std's libm for the transcendental functions (so
//! the difference is the kernels' stated error). For tests and fuzzing only:
//! it is slow on purpose.

use crate::math;
use crate::op::Op;
use crate::program::Program;
use crate::real::Real;
use crate::structure::subtree_start;

/// Which definitions of sin, cos, tanh, exp and ln to apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernels {
    /// The VM's own polynomial kernels.
    Vm,
    /// std's libm, through `f64`.
    Std,
}

/// The program's value on one row (`row[k]` is variable `k`). `program` must be valid.
pub fn evaluate_row<T: Real>(program: &Program, row: &[T], kernels: Kernels) -> T {
    node(program, program.code.len() - 1, row, kernels)
}

fn node<T: Real>(program: &Program, at: usize, row: &[T], kernels: Kernels) -> T {
    let instr = program.code[at];
    let child = |end: usize| node(program, end, row, kernels);
    match instr.op {
        Op::Var => row[instr.arg as usize],
        Op::Const => T::from_f64(program.constants[instr.arg as usize]),
        Op::Weighted => T::op_mul(
            T::from_f64(program.constants[instr.weight as usize]),
            row[instr.arg as usize],
        ),
        op if op.arity() == 2 => {
            let b_start = subtree_start(&program.code, at - 1);
            let a = child(b_start - 1);
            let b = child(at - 1);
            match op {
                Op::Add => T::op_add(a, b),
                Op::Sub => T::op_sub(a, b),
                Op::Mul => T::op_mul(a, b),
                Op::Div => T::op_div(a, b),
                _ => T::op_aq(a, b),
            }
        }
        op => {
            let a = child(at - 1);
            match (op, kernels) {
                (Op::Neg, _) => T::op_neg(a),
                (Op::Square, _) => T::op_square(a),
                (Op::Abs, _) => T::op_abs(a),
                (Op::Sqrt, _) => T::op_sqrt(a),
                (Op::Sin, Kernels::Vm) => math::sin(a),
                (Op::Cos, Kernels::Vm) => math::cos(a),
                (Op::Tanh, Kernels::Vm) => math::tanh(a),
                (Op::Exp, Kernels::Vm) => T::op_exp(a),
                (Op::Log, Kernels::Vm) => T::op_log(a),
                (Op::Sin, Kernels::Std) => T::from_f64(a.to_f64().sin()),
                (Op::Cos, Kernels::Std) => T::from_f64(a.to_f64().cos()),
                (Op::Tanh, Kernels::Std) => T::from_f64(a.to_f64().tanh()),
                (Op::Exp, Kernels::Std) => {
                    T::from_f64(a.clamp_between(T::EXP_LO, T::EXP_HI).to_f64().exp())
                }
                (_, Kernels::Std) => {
                    if a.abs() > T::PROTECT {
                        T::from_f64(a.abs().to_f64().ln())
                    } else {
                        T::ZERO
                    }
                }
                _ => unreachable!("every unary op is matched above"),
            }
        }
    }
}
