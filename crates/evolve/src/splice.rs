//! Replacing one subtree of a flat program by another.

use gpcal_vm::{Op, Program};

/// `target` with its subtree `[start, end]` replaced by `donor`'s subtree
/// `[donor_start, donor_end]`. Constants are copied over, and the pool is
/// rebuilt in order of use, so it holds exactly the constants the code reads.
pub fn replace_subtree(
    target: &Program,
    (start, end): (usize, usize),
    donor: &Program,
    (donor_start, donor_end): (usize, usize),
) -> Program {
    let mut child = Program {
        code: Vec::with_capacity(target.code.len() + donor_end + 1 - donor_start),
        constants: Vec::with_capacity(target.constants.len() + 4),
    };
    let mut copy = |from: &Program, range: std::ops::RangeInclusive<usize>| {
        for &instr in &from.code[range] {
            if instr.op == Op::Const {
                child
                    .code
                    .push(gpcal_vm::Instr::constant(child.constants.len() as u16));
                child.constants.push(from.constants[instr.arg as usize]);
            } else {
                child.code.push(instr);
            }
        }
    };
    if start > 0 {
        copy(target, 0..=start - 1);
    }
    copy(donor, donor_start..=donor_end);
    if end + 1 < target.code.len() {
        copy(target, end + 1..=target.code.len() - 1);
    }
    child
}

/// The program's constant pool rebuilt in order of use (each `Const` gets its own entry).
pub fn compact_constants(program: &Program) -> Program {
    let mut compact = Program {
        code: Vec::with_capacity(program.code.len()),
        constants: Vec::new(),
    };
    for &instr in &program.code {
        if instr.op == Op::Const {
            compact
                .code
                .push(gpcal_vm::Instr::constant(compact.constants.len() as u16));
            compact
                .constants
                .push(program.constants[instr.arg as usize]);
        } else {
            compact.code.push(instr);
        }
    }
    compact
}
