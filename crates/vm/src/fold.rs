//! Constant folding: every subtree that reads no variable becomes one constant.
//!
//! Evolution leaves such subtrees behind (`sin(4519.4)`, `0.87 * 0.39`,
//! `c1 + c2`); each costs nodes of the length budget and evaluations per
//! row while saying nothing a single constant could not. Folding computes
//! them once with the VM's own f64 definitions, so a program evaluated in
//! f64 keeps its value on every row bit for bit.

use crate::op::Op;
use crate::program::{Instr, Program};
use crate::real::Real;

impl Program {
    /// This program with every constant subtree replaced by its value. The
    /// pool is rebuilt in order of use (one entry per constant and weight).
    /// `self` must be well formed (as validation or the GP operators leave it).
    pub fn fold_constant_subtrees(&self) -> Program {
        let mut folded = Program {
            code: Vec::with_capacity(self.code.len()),
            constants: Vec::with_capacity(self.constants.len()),
        };
        // The value of each operand on the stack when it is a constant subtree.
        let mut operands: Vec<Option<f64>> = Vec::with_capacity(self.code.len());
        for &instr in &self.code {
            let fresh = folded.constants.len() as u16;
            match instr.op {
                Op::Const => {
                    let value = self.constants[instr.arg as usize];
                    folded.constants.push(value);
                    folded.code.push(Instr::constant(fresh));
                    operands.push(Some(value));
                }
                Op::Weighted => {
                    folded.constants.push(self.constants[instr.weight as usize]);
                    folded.code.push(Instr::weighted(instr.arg, fresh));
                    operands.push(None);
                }
                Op::Var => {
                    folded.code.push(instr);
                    operands.push(None);
                }
                op => {
                    let arity = op.arity();
                    let args = &operands[operands.len() - arity..];
                    let value = match *args {
                        [Some(a)] => Some(unary(op, a)),
                        [Some(a), Some(b)] => Some(binary(op, a, b)),
                        _ => None,
                    };
                    operands.truncate(operands.len() - arity);
                    operands.push(value);
                    match value {
                        // The children are the last `arity` instructions, each
                        // a constant whose pool entry was the last appended.
                        Some(value) => {
                            folded.code.truncate(folded.code.len() - arity);
                            folded.constants.truncate(folded.constants.len() - arity);
                            let index = folded.constants.len() as u16;
                            folded.constants.push(value);
                            folded.code.push(Instr::constant(index));
                        }
                        None => folded.code.push(instr),
                    }
                }
            }
        }
        folded
    }
}

pub(crate) fn unary(op: Op, a: f64) -> f64 {
    match op {
        Op::Neg => f64::op_neg(a),
        Op::Square => f64::op_square(a),
        Op::Abs => f64::op_abs(a),
        Op::Sin => f64::op_sin(a),
        Op::Cos => f64::op_cos(a),
        Op::Tanh => f64::op_tanh(a),
        Op::Exp => f64::op_exp(a),
        Op::Log => f64::op_log(a),
        Op::Sqrt => f64::op_sqrt(a),
        other => unreachable!("{other:?} is not unary"),
    }
}

pub(crate) fn binary(op: Op, a: f64, b: f64) -> f64 {
    match op {
        Op::Add => f64::op_add(a, b),
        Op::Sub => f64::op_sub(a, b),
        Op::Mul => f64::op_mul(a, b),
        Op::Div => f64::op_div(a, b),
        Op::Aq => f64::op_aq(a, b),
        other => unreachable!("{other:?} is not binary"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{Kernels, evaluate_row};

    fn parse(text: &str) -> Program {
        let names: Vec<String> = vec!["x0".into(), "x1".into()];
        crate::infix::parse(text, &names).expect("test formula parses")
    }

    #[test]
    fn constant_subtrees_become_one_constant() {
        let p = parse("sin(4.5) * x0 + (0.5 * 0.25 - x1) + cos(cos(2.0) + 1.0)");
        let folded = p.fold_constant_subtrees();
        // x0 c * | c x1 - | + | c +  : 3 + 3 + 1 + 2 = 9 nodes.
        assert_eq!(folded.len(), 9, "{:?}", folded.code);
        assert!(folded.validate(2).is_ok());
        for row in [[0.3, -1.7], [2.0, 5.0], [-4.0, 0.0]] {
            let before: f64 = evaluate_row(&p, &row, Kernels::Vm);
            let after: f64 = evaluate_row(&folded, &row, Kernels::Vm);
            assert_eq!(before.to_bits(), after.to_bits(), "row {row:?}");
        }
    }

    #[test]
    fn variable_subtrees_and_weights_stay() {
        let p = parse("x0 * x1 - sin(x0)");
        assert_eq!(p.fold_constant_subtrees(), p);
        let all_constant = parse("exp(1.0) / 3.0");
        let folded = all_constant.fold_constant_subtrees();
        assert_eq!(folded.code, vec![Instr::constant(0)]);
        assert_eq!(folded.constants, vec![f64::op_div(f64::op_exp(1.0), 3.0)]);
    }
}
