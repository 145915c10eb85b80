//! Replacing one subtree of a flat program by another.

use gpcal_vm::{Instr, Op, Program};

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
            push_with_own_constant(&mut child, instr, &from.constants);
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

/// The program's constant pool rebuilt in order of use (each `Const` and
/// each weight gets its own entry).
pub fn compact_constants(program: &Program) -> Program {
    let mut compact = Program {
        code: Vec::with_capacity(program.code.len()),
        constants: Vec::new(),
    };
    for &instr in &program.code {
        push_with_own_constant(&mut compact, instr, &program.constants);
    }
    compact
}

/// Append `instr` to `to`, giving a constant or a weight its own new pool entry
/// (copied from `constants`, the pool `instr` indexes).
fn push_with_own_constant(to: &mut Program, mut instr: Instr, constants: &[f64]) {
    let fresh = to.constants.len() as u16;
    match instr.op {
        Op::Const => {
            to.constants.push(constants[instr.arg as usize]);
            instr.arg = fresh;
        }
        Op::Weighted => {
            to.constants.push(constants[instr.weight as usize]);
            instr.weight = fresh;
        }
        _ => {}
    }
    to.code.push(instr);
}
