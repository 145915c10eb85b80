//! Programs as plain data: a postfix instruction array and a constant pool.

use crate::op::Op;

/// One postfix instruction: an operation and, for leaves, its indices.
///
/// Six bytes in memory (Operon's node is 40), so a length-64 program fits in
/// six cache lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Instr {
    pub op: Op,
    /// Variable index for `Var` and `Weighted`, constant-pool index for
    /// `Const`, 0 otherwise.
    pub arg: u16,
    /// Constant-pool index of the weight for `Weighted`, 0 otherwise.
    pub weight: u16,
}

const _: () = assert!(std::mem::size_of::<Instr>() == 6);

impl Instr {
    #[inline]
    pub fn var(index: u16) -> Self {
        Instr {
            op: Op::Var,
            arg: index,
            weight: 0,
        }
    }

    #[inline]
    pub fn constant(index: u16) -> Self {
        Instr {
            op: Op::Const,
            arg: index,
            weight: 0,
        }
    }

    /// Variable `variable` times pool constant `weight`, as one node.
    #[inline]
    pub fn weighted(variable: u16, weight: u16) -> Self {
        Instr {
            op: Op::Weighted,
            arg: variable,
            weight,
        }
    }

    /// A function (non-leaf) instruction.
    #[inline]
    pub fn function(op: Op) -> Self {
        debug_assert!(!op.is_leaf(), "{op:?} is a leaf");
        Instr {
            op,
            arg: 0,
            weight: 0,
        }
    }
}

/// An unchecked program: what the parser, the decoder and the GP operators build.
///
/// Turn it into a [`ValidProgram`](crate::ValidProgram) with
/// [`validate`](Program::validate) before evaluating it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Program {
    pub code: Vec<Instr>,
    pub constants: Vec<f64>,
}

impl Program {
    pub fn new(code: Vec<Instr>, constants: Vec<f64>) -> Self {
        Program { code, constants }
    }

    /// Number of instructions (the "length" in GPops = length x rows).
    pub fn len(&self) -> usize {
        self.code.len()
    }

    pub fn is_empty(&self) -> bool {
        self.code.is_empty()
    }

    /// This program with every product of a constant and a variable (`c * x`
    /// or `x * c`) folded into one weighted leaf: the same value, bit for bit,
    /// in fewer nodes. The pool is kept as it is.
    pub fn fold_weighted_leaves(&self) -> Program {
        let mut code: Vec<Instr> = Vec::with_capacity(self.code.len());
        for &instr in &self.code {
            if instr.op == Op::Mul
                && let [.., a, b] = code[..]
            {
                let leaf = match (a.op, b.op) {
                    (Op::Const, Op::Var) => Some(Instr::weighted(b.arg, a.arg)),
                    (Op::Var, Op::Const) => Some(Instr::weighted(a.arg, b.arg)),
                    _ => None,
                };
                if let Some(leaf) = leaf {
                    code.truncate(code.len() - 2);
                    code.push(leaf);
                    continue;
                }
            }
            code.push(instr);
        }
        Program::new(code, self.constants.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_constant_times_variable_only() {
        // (2 * x0) * x1 + x1 * 3, and a product of two variables that stays.
        let p = Program::new(
            vec![
                Instr::constant(0),
                Instr::var(0),
                Instr::function(Op::Mul),
                Instr::var(1),
                Instr::function(Op::Mul),
                Instr::var(1),
                Instr::constant(1),
                Instr::function(Op::Mul),
                Instr::function(Op::Add),
            ],
            vec![2.0, 3.0],
        );
        let folded = p.fold_weighted_leaves();
        assert_eq!(
            folded.code,
            vec![
                Instr::weighted(0, 0),
                Instr::var(1),
                Instr::function(Op::Mul),
                Instr::weighted(1, 1),
                Instr::function(Op::Add),
            ]
        );
        assert_eq!(folded.constants, p.constants);
    }
}
