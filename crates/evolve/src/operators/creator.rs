//! Initial programs: grow, full, ramped half-and-half (Koza) and PTC2.

use gpcal_vm::{Instr, Program};
use rand::{Rng, RngExt};

use crate::primitives::{Limits, PrimitiveSet};

/// How the first generation's programs are built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initialisation {
    /// Koza's ramped half-and-half: depths 2 to the depth limit, grow and full
    /// alternating, each capped by the length limit (so many start at it).
    RampedHalfAndHalf,
    /// PTC2 (Luke) with target lengths drawn uniformly from 1 to `max_length`
    /// (within the run's limits), as Operon starts: small programs that grow
    /// where growing pays, instead of a population born at the length limit.
    Ptc2 { max_length: usize },
}

/// A random tree where every branch stops at `depth` (full) or anywhere up to it (grow),
/// never longer than `max_length`.
fn build<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    depth: usize,
    full: bool,
    max_length: usize,
) -> Program {
    let mut program = Program::default();
    // Recursion depth is bounded by `depth` (the caller's depth limit).
    grow_into(
        rng,
        set,
        depth.max(1),
        full,
        max_length.max(1),
        &mut program,
    );
    program
}

fn grow_into<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    depth: usize,
    full: bool,
    budget: usize,
    program: &mut Program,
) -> usize {
    // A function needs at least 1 + arity nodes of budget.
    let terminal_ratio = if set.num_vars > 0 { 0.5 } else { 0.0 };
    let choose_function =
        depth > 1 && budget >= 2 && (full || rng.random_bool(1.0 - terminal_ratio * 0.5));
    let op = if choose_function {
        set.random_function(rng, budget - 1)
    } else {
        None
    };
    let Some(op) = op else {
        set.push_terminal(rng, program);
        return 1;
    };
    let mut used = 1;
    let arity = op.arity();
    for child in 0..arity {
        // Leave at least one node for each child still to come.
        let reserve = arity - child - 1;
        used += grow_into(rng, set, depth - 1, full, budget - used - reserve, program);
    }
    program.code.push(Instr::function(op));
    used
}

/// Koza's grow: any shape up to `depth`.
pub fn grow<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    depth: usize,
    max_length: usize,
) -> Program {
    build(rng, set, depth, false, max_length)
}

/// Koza's full: every branch reaches `depth` (where the length limit allows).
pub fn full<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    depth: usize,
    max_length: usize,
) -> Program {
    build(rng, set, depth, true, max_length)
}

/// Ramped half-and-half: depths ramp from 2 to `limits.max_depth`, half grow, half full.
pub fn ramped_half_and_half<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    limits: &Limits,
    count: usize,
) -> Vec<Program> {
    (0..count).map(|i| ramped(rng, set, limits, i)).collect()
}

/// Individual `index` of a ramped half-and-half population (its depth and method
/// follow from the index, so each individual can be built from its own stream).
pub fn ramped<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    limits: &Limits,
    index: usize,
) -> Program {
    let min_depth = 2.min(limits.max_depth.max(1));
    let depths = limits.max_depth.max(min_depth) - min_depth + 1;
    let depth = min_depth + (index / 2) % depths;
    if index.is_multiple_of(2) {
        grow(rng, set, depth, limits.max_length)
    } else {
        full(rng, set, depth, limits.max_length)
    }
}

/// Individual `index` of generation 0 under `initialisation`.
pub fn initial<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    limits: &Limits,
    initialisation: Initialisation,
    index: usize,
) -> Program {
    match initialisation {
        Initialisation::RampedHalfAndHalf => ramped(rng, set, limits, index),
        Initialisation::Ptc2 { max_length } => {
            let longest = max_length.clamp(1, limits.max_length.max(1));
            let target = rng.random_range(1..=longest);
            ptc2(rng, set, limits, target)
        }
    }
}

/// PTC2 (Luke): a tree of about `target_length` nodes (never more than the
/// limits), grown breadth-first by expanding random open slots.
pub fn ptc2<R: Rng + ?Sized>(
    rng: &mut R,
    set: &PrimitiveSet,
    limits: &Limits,
    target_length: usize,
) -> Program {
    let target = target_length.clamp(1, limits.max_length.max(1));
    // Tree as nodes with child lists; each open slot records its depth.
    struct Node {
        op: Option<gpcal_vm::Op>,
        children: Vec<usize>,
    }
    let mut nodes = vec![Node {
        op: None,
        children: Vec::new(),
    }];
    let mut open: Vec<(usize, usize)> = vec![(0, 1)]; // (node, depth)
    let mut size = 1;
    while !open.is_empty() {
        let pick = rng.random_range(0..open.len());
        let (node, depth) = open.swap_remove(pick);
        let room = target.saturating_sub(size);
        let op = if depth < limits.max_depth && room > 0 {
            set.random_function(rng, room)
        } else {
            None
        };
        if let Some(op) = op {
            nodes[node].op = Some(op);
            for _ in 0..op.arity() {
                nodes.push(Node {
                    op: None,
                    children: Vec::new(),
                });
                let child = nodes.len() - 1;
                nodes[node].children.push(child);
                open.push((child, depth + 1));
            }
            size += op.arity();
        }
    }
    // Emit postfix with an explicit stack.
    let mut program = Program::default();
    let mut stack = vec![(0usize, false)];
    while let Some((node, expanded)) = stack.pop() {
        match nodes[node].op {
            None => set.push_terminal(rng, &mut program),
            Some(op) if expanded => program.code.push(Instr::function(op)),
            Some(_) => {
                stack.push((node, true));
                for &child in nodes[node].children.iter().rev() {
                    stack.push((child, false));
                }
            }
        }
    }
    program
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpcal_vm::Op;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    fn weighted_leaves(p: &Program) -> usize {
        p.code.iter().filter(|i| i.op == Op::Weighted).count()
    }

    #[test]
    fn weighted_variables_enter_as_one_node_with_weight_one() {
        let plain = PrimitiveSet {
            variable_probability: 1.0,
            ..PrimitiveSet::new(&[Op::Add], 2)
        };
        let weighted = PrimitiveSet {
            weighted_variables: true,
            ..plain.clone()
        };
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        // Depth 3, full: (w x + w x) + (w x + w x).
        let p = full(&mut rng, &weighted, 3, 7);
        assert_eq!((p.len(), weighted_leaves(&p)), (7, 4));
        assert_eq!(p.constants, vec![1.0; 4]);
        assert!(p.validate(2).is_ok());
        let p = full(&mut rng, &plain, 3, 7);
        assert_eq!((p.len(), weighted_leaves(&p)), (7, 0));
        let p = ptc2(
            &mut rng,
            &weighted,
            &Limits {
                max_length: 9,
                max_depth: 4,
            },
            9,
        );
        assert!(p.len() <= 9 && weighted_leaves(&p) == p.constants.len());
        assert!(weighted_leaves(&p) >= 1);
    }

    #[test]
    fn random_weights_are_drawn_from_the_constant_range() {
        let set = PrimitiveSet {
            variable_probability: 1.0,
            weighted_variables: true,
            random_weights: true,
            constants: crate::primitives::Constants::Uniform {
                low: -2.0,
                high: 3.0,
            },
            ..PrimitiveSet::new(&[Op::Add], 2)
        };
        let mut rng = Pcg64Mcg::seed_from_u64(6);
        let weights: Vec<f64> = (0..50)
            .flat_map(|_| full(&mut rng, &set, 3, 7).constants)
            .collect();
        assert_eq!(weights.len(), 200);
        assert!(weights.iter().all(|w| (-2.0..3.0).contains(w)));
        // Spread over the range, not stuck at one value.
        let mean = weights.iter().sum::<f64>() / 200.0;
        assert!((0.0..1.0).contains(&mean), "{mean}");
        assert!(weights.iter().any(|&w| w < -1.0) && weights.iter().any(|&w| w > 2.0));
    }

    #[test]
    fn ptc2_initialisation_spreads_lengths_up_to_its_cap() {
        let set = PrimitiveSet::new(&[Op::Add, Op::Mul, Op::Sin], 3);
        let limits = Limits {
            max_length: 50,
            max_depth: 10,
        };
        let init = Initialisation::Ptc2 { max_length: 20 };
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        let lengths: Vec<usize> = (0..400)
            .map(|i| {
                let p = initial(&mut rng, &set, &limits, init, i);
                assert!(p.validate(3).is_ok());
                p.len()
            })
            .collect();
        assert!(
            lengths.iter().all(|&n| (1..=20).contains(&n)),
            "{lengths:?}"
        );
        // PTC2 lands within one binary node of its target: short and long both occur.
        assert!(lengths.iter().filter(|&&n| n <= 5).count() > 40);
        assert!(lengths.iter().filter(|&&n| n >= 16).count() > 40);
        // The cap never exceeds the run's limits.
        let tight = Limits {
            max_length: 7,
            max_depth: 3,
        };
        for i in 0..100 {
            let p = initial(&mut rng, &set, &tight, init, i);
            assert!(p.len() <= 7 && gpcal_vm::structure::depth(&p.code) <= 3);
        }
    }
}
