//! Tree structure read straight off the flat postfix array.
//!
//! In postfix order a subtree is a contiguous slice ending at its root, so
//! subtree crossover and mutation are slice splices. These functions find the
//! slices. Each takes well-formed code (as [`ValidProgram::code`](crate::ValidProgram::code)
//! is) and allocates nothing beyond the output buffer it is handed.

use crate::program::Instr;

/// Start of the subtree whose root is at `end`; O(subtree length).
///
/// ```
/// use gpcal_vm::{Instr, Op, structure::subtree_start};
/// // x0 x1 + sin  ->  the subtree rooted at `+` (index 2) starts at 0.
/// let code = [Instr::var(0), Instr::var(1), Instr::function(Op::Add), Instr::function(Op::Sin)];
/// assert_eq!(subtree_start(&code, 2), 0);
/// assert_eq!(subtree_start(&code, 1), 1);
/// ```
pub fn subtree_start(code: &[Instr], end: usize) -> usize {
    let mut open = 1usize;
    let mut i = end;
    loop {
        open = open - 1 + code[i].op.arity();
        if open == 0 {
            return i;
        }
        i -= 1;
    }
}

/// Length of the subtree rooted at every position, in one forward pass.
pub fn subtree_lengths(code: &[Instr], lengths: &mut Vec<u32>) {
    lengths.clear();
    for (i, instr) in code.iter().enumerate() {
        let mut length = 1u32;
        let mut child_end = i;
        for _ in 0..instr.op.arity() {
            let child_length = lengths[child_end - 1];
            length += child_length;
            child_end -= child_length as usize;
        }
        lengths.push(length);
    }
}

/// Height of the subtree rooted at every position (a leaf has height 1).
pub fn subtree_heights(code: &[Instr], lengths: &[u32], heights: &mut Vec<u32>) {
    heights.clear();
    for (i, instr) in code.iter().enumerate() {
        let mut tallest_child = 0;
        let mut child_end = i;
        for _ in 0..instr.op.arity() {
            tallest_child = tallest_child.max(heights[child_end - 1]);
            child_end -= lengths[child_end - 1] as usize;
        }
        heights.push(tallest_child + 1);
    }
}

/// Depth of every node below the root (the root, the last instruction, has level 1).
pub fn node_levels(code: &[Instr], lengths: &[u32], levels: &mut Vec<u32>) {
    levels.clear();
    levels.resize(code.len(), 0);
    let Some(root) = code.len().checked_sub(1) else {
        return;
    };
    levels[root] = 1;
    for i in (0..code.len()).rev() {
        let mut child_end = i;
        for _ in 0..code[i].op.arity() {
            levels[child_end - 1] = levels[i] + 1;
            child_end -= lengths[child_end - 1] as usize;
        }
    }
}

/// Height of the whole program (its depth as a tree).
pub fn depth(code: &[Instr]) -> usize {
    let mut lengths = Vec::with_capacity(code.len());
    let mut heights = Vec::with_capacity(code.len());
    subtree_lengths(code, &mut lengths);
    subtree_heights(code, &lengths, &mut heights);
    heights.last().copied().unwrap_or(0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::op::Op;

    // (x0 + 2) * sin(x1)   postfix: x0 c0 + x1 sin *
    fn sample() -> Vec<Instr> {
        vec![
            Instr::var(0),
            Instr::constant(0),
            Instr::function(Op::Add),
            Instr::var(1),
            Instr::function(Op::Sin),
            Instr::function(Op::Mul),
        ]
    }

    #[test]
    fn extents_heights_and_levels() {
        let code = sample();
        let mut lengths = Vec::new();
        subtree_lengths(&code, &mut lengths);
        assert_eq!(lengths, [1, 1, 3, 1, 2, 6]);
        for (end, &length) in lengths.iter().enumerate() {
            assert_eq!(subtree_start(&code, end), end + 1 - length as usize);
        }
        let mut heights = Vec::new();
        subtree_heights(&code, &lengths, &mut heights);
        assert_eq!(heights, [1, 1, 2, 1, 2, 3]);
        let mut levels = Vec::new();
        node_levels(&code, &lengths, &mut levels);
        assert_eq!(levels, [3, 3, 2, 3, 2, 1]);
        assert_eq!(depth(&code), 3);
    }
}
