//! What can be wrong with a program or its encoding.

use thiserror::Error;

use crate::op::Op;

/// Why bytes or an instruction sequence are not a valid program.
///
/// Positions count instructions from 0; byte offsets count bytes of the encoding.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ProgramError {
    #[error("not a gpcal program: the first 4 bytes must be \"GPVM\"")]
    BadMagic,
    #[error("unsupported encoding version {found} (this build reads versions 1 to {supported})")]
    BadVersion { found: u16, supported: u16 },
    #[error(
        "truncated: {what} needs {needed} bytes at byte offset {offset}, but the input has {available}"
    )]
    Truncated {
        what: &'static str,
        offset: usize,
        needed: usize,
        available: usize,
    },
    #[error("{extra} unexpected bytes after the end of the program at byte offset {offset}")]
    TrailingBytes { offset: usize, extra: usize },
    #[error("program has {length} instructions; the limit is {limit}")]
    TooLong { length: usize, limit: usize },
    #[error("constant pool has {length} entries; the limit is {limit}")]
    TooManyConstants { length: usize, limit: usize },
    #[error("unknown opcode {code} at instruction {position}")]
    UnknownOpcode { position: usize, code: u8 },
    #[error("instruction {position} (`{}`) takes no operand but carries {operand}", op.name())]
    UnexpectedOperand {
        position: usize,
        op: Op,
        operand: u16,
    },
    #[error("instruction {position} (`{}`) carries weight index {weight}, but only `weighted` has a weight", op.name())]
    UnexpectedWeight {
        position: usize,
        op: Op,
        weight: u16,
    },
    #[error("stack underflow at instruction {position}: `{}` needs {needed} operand(s), the stack holds {available}", op.name())]
    StackUnderflow {
        position: usize,
        op: Op,
        needed: usize,
        available: usize,
    },
    #[error("the program leaves {count} values on the stack instead of 1")]
    WrongResultCount { count: usize },
    #[error("stack deeper than the limit of {limit} at instruction {position}")]
    StackTooDeep { position: usize, limit: usize },
    #[error(
        "variable x{index} at instruction {position} is out of range: the dataset has {num_vars} variable(s)"
    )]
    VariableOutOfRange {
        position: usize,
        index: u16,
        num_vars: usize,
    },
    #[error(
        "constant #{index} at instruction {position} is out of range: the pool has {pool} constant(s)"
    )]
    ConstantOutOfRange {
        position: usize,
        index: u16,
        pool: usize,
    },
    #[error("constant #{index} is {value}, not a finite number")]
    NonFiniteConstant { index: usize, value: f64 },
}

/// Why a valid program cannot run on a given dataset or output buffer.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum EvalError {
    #[error(
        "the program reads variable x{needed_index} but the dataset has only {num_vars} variable(s)"
    )]
    MissingVariable {
        needed_index: usize,
        num_vars: usize,
    },
    #[error("the output buffer holds {got} values but the row range has {want}")]
    OutputLength { got: usize, want: usize },
    #[error("row range {start}..{end} is outside the dataset's {rows} rows")]
    RowRange {
        start: usize,
        end: usize,
        rows: usize,
    },
}
