//! Subtree crossover on flat arrays.

use gpcal_vm::Program;
use gpcal_vm::structure::{node_levels, subtree_heights, subtree_lengths};
use rand::{Rng, RngExt};

use super::splice::replace_subtree;
use crate::primitives::Limits;

/// Probability of picking a function node (Koza's 90/10 rule) where one exists.
const FUNCTION_BIAS: f64 = 0.9;

/// Extents of every node: `(lengths, heights, levels)`.
pub(crate) fn shape(program: &Program) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let (mut lengths, mut heights, mut levels) = (Vec::new(), Vec::new(), Vec::new());
    subtree_lengths(&program.code, &mut lengths);
    subtree_heights(&program.code, &lengths, &mut heights);
    node_levels(&program.code, &lengths, &mut levels);
    (lengths, heights, levels)
}

/// A random node, functions preferred with Koza's bias.
pub(crate) fn pick_node<R: Rng + ?Sized>(
    rng: &mut R,
    program: &Program,
    candidates: &[usize],
) -> Option<usize> {
    if candidates.is_empty() {
        return None;
    }
    let functions: Vec<usize> = candidates
        .iter()
        .copied()
        .filter(|&i| !program.code[i].op.is_leaf())
        .collect();
    let pool = if !functions.is_empty() && rng.random_bool(FUNCTION_BIAS) {
        &functions[..]
    } else {
        candidates
    };
    Some(pool[rng.random_range(0..pool.len())])
}

/// A child of `mother` with one of its subtrees replaced by one of `father`'s,
/// chosen so the child stays within `limits`. Returns a copy of `mother` when
/// no swap fits.
pub fn subtree<R: Rng + ?Sized>(
    rng: &mut R,
    mother: &Program,
    father: &Program,
    limits: &Limits,
) -> Program {
    let (m_len, _, m_level) = shape(mother);
    let (f_len, f_height, _) = shape(father);
    let all: Vec<usize> = (0..mother.code.len()).collect();
    let Some(cut) = pick_node(rng, mother, &all) else {
        return mother.clone();
    };
    let removed = m_len[cut] as usize;
    let room_length =
        limits.max_length + removed - mother.code.len().min(limits.max_length + removed);
    let room_depth = limits.max_depth + 1 - (m_level[cut] as usize).min(limits.max_depth + 1);
    let fitting: Vec<usize> = (0..father.code.len())
        .filter(|&j| f_len[j] as usize <= room_length && f_height[j] as usize <= room_depth)
        .collect();
    let Some(graft) = pick_node(rng, father, &fitting) else {
        return mother.clone();
    };
    let cut_start = cut + 1 - removed;
    let graft_start = graft + 1 - f_len[graft] as usize;
    replace_subtree(mother, (cut_start, cut), father, (graft_start, graft))
}
