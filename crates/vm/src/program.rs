//! Programs as plain data: a postfix instruction array and a constant pool.

use crate::op::Op;

/// One postfix instruction: an operation and, for `Var`/`Const`, its index.
///
/// Four bytes in memory (Operon's node is 40), so a length-64 program fits in
/// four cache lines with its plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Instr {
    pub op: Op,
    /// Variable index for `Var`, constant-pool index for `Const`, 0 otherwise.
    pub arg: u16,
}

impl Instr {
    #[inline]
    pub fn var(index: u16) -> Self {
        Instr {
            op: Op::Var,
            arg: index,
        }
    }

    #[inline]
    pub fn constant(index: u16) -> Self {
        Instr {
            op: Op::Const,
            arg: index,
        }
    }

    /// A function (non-leaf) instruction.
    #[inline]
    pub fn function(op: Op) -> Self {
        debug_assert!(!op.is_leaf(), "{op:?} is a leaf");
        Instr { op, arg: 0 }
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
}
