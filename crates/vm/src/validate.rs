//! Validation: the one place a program is checked, yielding [`ValidProgram`].
//!
//! Validation proves everything the interpreter's unchecked loop relies on:
//! every variable and constant index is in range, the stack never underflows
//! and never exceeds [`MAX_STACK_DEPTH`], exactly one value remains, and every
//! constant is finite. It also compiles the postfix code into a register plan
//! (each function instruction names its operand sources and its result slot),
//! so plain leaves cost nothing at evaluation time; a weighted leaf is one
//! product step.

use crate::error::ProgramError;
use crate::op::Op;
use crate::program::{Instr, Program};

/// Longest program accepted (instructions).
pub const MAX_LENGTH: usize = 65_535;
/// Largest constant pool accepted (indices are `u16`).
pub const MAX_CONSTANTS: usize = 65_536;
/// Deepest evaluation stack accepted; it bounds the interpreter's scratch memory.
pub const MAX_STACK_DEPTH: usize = 128;

/// Where an operand comes from at evaluation time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Source {
    /// A scratch block holding an intermediate result (its stack position).
    Slot(u16),
    /// A dataset column, read in place.
    Var(u16),
    /// A block pre-filled with a pool constant.
    Const(u16),
}

/// One function instruction of the plan: `dst = op(a, b)` (`b` unused by unary ops).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Step {
    pub op: Op,
    pub dst: u16,
    pub a: Source,
    pub b: Source,
}

/// A program proven well-formed for datasets with at least `num_vars` variables.
///
/// Only this type can be evaluated, so the interpreter needs no per-op checks.
#[derive(Clone, Debug)]
pub struct ValidProgram {
    program: Program,
    num_vars: usize,
    highest_var: Option<usize>,
    stack_depth: usize,
    pub(crate) plan: Vec<Step>,
    pub(crate) result: Source,
}

impl Program {
    /// Check this program for datasets of `num_vars` variables.
    pub fn validate(&self, num_vars: usize) -> Result<ValidProgram, ProgramError> {
        ValidProgram::new(self.clone(), num_vars)
    }
}

impl ValidProgram {
    /// Check `program` for datasets of `num_vars` variables, taking ownership.
    pub fn new(program: Program, num_vars: usize) -> Result<Self, ProgramError> {
        if program.code.len() > MAX_LENGTH {
            return Err(ProgramError::TooLong {
                length: program.code.len(),
                limit: MAX_LENGTH,
            });
        }
        if program.constants.len() > MAX_CONSTANTS {
            return Err(ProgramError::TooManyConstants {
                length: program.constants.len(),
                limit: MAX_CONSTANTS,
            });
        }
        check_constants(&program.constants)?;

        let mut stack: Vec<Source> = Vec::with_capacity(16);
        let mut plan = Vec::with_capacity(program.code.len() / 2 + 1);
        let mut stack_depth = 0;
        let mut highest_var = None;
        let pool = program.constants.len();
        let variable = |position: usize, index: u16| {
            if index as usize >= num_vars {
                return Err(ProgramError::VariableOutOfRange {
                    position,
                    index,
                    num_vars,
                });
            }
            Ok(Source::Var(index))
        };
        let constant = |position: usize, index: u16| {
            if index as usize >= pool {
                return Err(ProgramError::ConstantOutOfRange {
                    position,
                    index,
                    pool,
                });
            }
            Ok(Source::Const(index))
        };
        for (position, &Instr { op, arg, weight }) in program.code.iter().enumerate() {
            if weight != 0 && op != Op::Weighted {
                return Err(ProgramError::UnexpectedWeight {
                    position,
                    op,
                    weight,
                });
            }
            match op {
                Op::Var => {
                    stack.push(variable(position, arg)?);
                    highest_var = highest_var.max(Some(arg as usize));
                }
                Op::Const => stack.push(constant(position, arg)?),
                Op::Weighted => {
                    // One plan step with exactly the bits of `x c Mul`.
                    let a = variable(position, arg)?;
                    let b = constant(position, weight)?;
                    highest_var = highest_var.max(Some(arg as usize));
                    let dst = stack.len() as u16;
                    plan.push(Step {
                        op: Op::Mul,
                        dst,
                        a,
                        b,
                    });
                    stack.push(Source::Slot(dst));
                }
                _ => {
                    if arg != 0 {
                        return Err(ProgramError::UnexpectedOperand {
                            position,
                            op,
                            operand: arg,
                        });
                    }
                    let needed = op.arity();
                    if stack.len() < needed {
                        return Err(ProgramError::StackUnderflow {
                            position,
                            op,
                            needed,
                            available: stack.len(),
                        });
                    }
                    let b = if needed == 2 { stack.pop() } else { None };
                    let a = stack.pop().expect("underflow checked above");
                    let dst = stack.len() as u16;
                    plan.push(Step {
                        op,
                        dst,
                        a,
                        b: b.unwrap_or(a),
                    });
                    stack.push(Source::Slot(dst));
                }
            }
            if stack.len() > MAX_STACK_DEPTH {
                return Err(ProgramError::StackTooDeep {
                    position,
                    limit: MAX_STACK_DEPTH,
                });
            }
            stack_depth = stack_depth.max(stack.len());
        }
        if stack.len() != 1 {
            return Err(ProgramError::WrongResultCount { count: stack.len() });
        }
        Ok(ValidProgram {
            program,
            num_vars,
            highest_var,
            stack_depth,
            plan,
            result: stack[0],
        })
    }

    pub fn program(&self) -> &Program {
        &self.program
    }

    pub fn into_program(self) -> Program {
        self.program
    }

    pub fn code(&self) -> &[Instr] {
        &self.program.code
    }

    pub fn constants(&self) -> &[f64] {
        &self.program.constants
    }

    /// Replace the constant pool (same length, all finite): what local search does.
    pub fn set_constants(&mut self, values: &[f64]) -> Result<(), ProgramError> {
        if values.len() != self.program.constants.len() {
            return Err(ProgramError::ConstantOutOfRange {
                position: 0,
                index: values.len().min(u16::MAX as usize) as u16,
                pool: self.program.constants.len(),
            });
        }
        check_constants(values)?;
        self.program.constants.copy_from_slice(values);
        Ok(())
    }

    /// Number of instructions.
    pub fn len(&self) -> usize {
        self.program.code.len()
    }

    /// Always false: a valid program has at least one instruction.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The variable count this program was validated for.
    pub fn num_vars(&self) -> usize {
        self.num_vars
    }

    /// The highest variable index read, if any.
    pub fn highest_var(&self) -> Option<usize> {
        self.highest_var
    }

    /// Largest number of values on the stack at once.
    pub fn stack_depth(&self) -> usize {
        self.stack_depth
    }
}

fn check_constants(values: &[f64]) -> Result<(), ProgramError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ProgramError::NonFiniteConstant {
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::Instr as I;

    fn program(code: Vec<Instr>, constants: Vec<f64>) -> Program {
        Program::new(code, constants)
    }

    #[test]
    fn accepts_a_well_formed_program() {
        let p = program(
            vec![
                I::var(0),
                I::constant(0),
                I::function(Op::Mul),
                I::function(Op::Sin),
            ],
            vec![2.5],
        );
        let v = p.validate(1).unwrap();
        assert_eq!(v.stack_depth(), 2);
        assert_eq!(v.highest_var(), Some(0));
        assert_eq!(v.plan.len(), 2);
        assert_eq!(v.result, Source::Slot(0));
    }

    #[test]
    fn a_weighted_leaf_is_one_product_step() {
        let p = program(
            vec![I::var(0), I::weighted(2, 0), I::function(Op::Add)],
            vec![2.5],
        );
        let v = p.validate(3).unwrap();
        assert_eq!((v.stack_depth(), v.highest_var()), (2, Some(2)));
        assert_eq!(v.plan.len(), 2);
        let step = v.plan[0];
        assert_eq!((step.op, step.dst), (Op::Mul, 1));
        assert_eq!((step.a, step.b), (Source::Var(2), Source::Const(0)));
        assert_eq!(
            p.validate(2).unwrap_err(),
            ProgramError::VariableOutOfRange {
                position: 1,
                index: 2,
                num_vars: 2
            }
        );
        let no_weight = program(vec![I::weighted(0, 1)], vec![2.5]);
        assert_eq!(
            no_weight.validate(1).unwrap_err(),
            ProgramError::ConstantOutOfRange {
                position: 0,
                index: 1,
                pool: 1
            }
        );
    }

    #[test]
    fn names_each_defect_and_its_position() {
        let cases = [
            (
                program(vec![I::var(0), I::function(Op::Add)], vec![]),
                ProgramError::StackUnderflow {
                    position: 1,
                    op: Op::Add,
                    needed: 2,
                    available: 1,
                },
            ),
            (
                program(vec![I::var(0), I::var(0)], vec![]),
                ProgramError::WrongResultCount { count: 2 },
            ),
            (
                program(vec![], vec![]),
                ProgramError::WrongResultCount { count: 0 },
            ),
            (
                program(vec![I::var(3)], vec![]),
                ProgramError::VariableOutOfRange {
                    position: 0,
                    index: 3,
                    num_vars: 2,
                },
            ),
            (
                program(vec![I::constant(1)], vec![1.0]),
                ProgramError::ConstantOutOfRange {
                    position: 0,
                    index: 1,
                    pool: 1,
                },
            ),
            (
                program(vec![I::constant(0)], vec![f64::NAN]),
                ProgramError::NonFiniteConstant {
                    index: 0,
                    value: f64::NAN,
                },
            ),
            (
                program(
                    vec![
                        I::var(0),
                        Instr {
                            op: Op::Neg,
                            arg: 4,
                            weight: 0,
                        },
                    ],
                    vec![],
                ),
                ProgramError::UnexpectedOperand {
                    position: 1,
                    op: Op::Neg,
                    operand: 4,
                },
            ),
        ];
        for (p, want) in cases {
            let got = p.validate(2).unwrap_err();
            // NaN != NaN, so compare the messages, which carry every field.
            assert_eq!(got.to_string(), want.to_string());
        }
    }

    #[test]
    fn rejects_too_deep_and_too_long() {
        let deep = program(vec![I::var(0); MAX_STACK_DEPTH + 1], vec![]);
        assert_eq!(
            deep.validate(1).unwrap_err(),
            ProgramError::StackTooDeep {
                position: MAX_STACK_DEPTH,
                limit: MAX_STACK_DEPTH
            }
        );
        let long = program(vec![I::var(0); MAX_LENGTH + 1], vec![]);
        assert!(matches!(
            long.validate(1),
            Err(ProgramError::TooLong { .. })
        ));
    }
}
