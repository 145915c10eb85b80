//! Mutation operators on flat arrays: subtree, point, hoist, insert, remove and
//! constant perturbation.

use gpcal_vm::{Instr, Op, Program};
use rand::{Rng, RngExt};

use super::creator;
use super::crossover::{pick_node, shape};
use super::splice::{compact_constants, replace_subtree};
use crate::primitives::{Limits, PrimitiveSet};

/// A mutation operator (the functions of this module).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Mutation {
    /// A random subtree replaced by a new one.
    Subtree,
    /// One node changed in place.
    Point,
    /// The program becomes one of its subtrees.
    Hoist,
    /// A function placed above a subtree.
    Insert,
    /// A function node gives way to one of its arguments.
    Remove,
    /// Every constant perturbed by up to 10 % (+0.1).
    Constant,
}

impl Mutation {
    pub const ALL: [Mutation; 6] = [
        Mutation::Subtree,
        Mutation::Point,
        Mutation::Hoist,
        Mutation::Insert,
        Mutation::Remove,
        Mutation::Constant,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Mutation::Subtree => "subtree",
            Mutation::Point => "point",
            Mutation::Hoist => "hoist",
            Mutation::Insert => "insert",
            Mutation::Remove => "remove",
            Mutation::Constant => "constant",
        }
    }

    /// The mutation called `name` ([`Mutation::name`]).
    pub fn parse(name: &str) -> Option<Mutation> {
        Mutation::ALL.into_iter().find(|m| m.name() == name)
    }

    /// `names` (each trimmed) as a set in [`Mutation::ALL`]'s order; an
    /// unknown name is an error that lists the known ones.
    pub fn parse_set<'a>(
        names: impl IntoIterator<Item = &'a str>,
    ) -> Result<Vec<Mutation>, String> {
        let mut set = Vec::new();
        for name in names {
            set.push(Mutation::parse(name.trim()).ok_or_else(|| {
                let known: Vec<&str> = Mutation::ALL.iter().map(|m| m.name()).collect();
                format!("unknown mutation `{name}` (known: {})", known.join(","))
            })?);
        }
        set.sort();
        set.dedup();
        Ok(set)
    }

    /// `program` after this mutation, drawn from `rng`.
    pub fn apply<R: Rng + ?Sized>(
        self,
        rng: &mut R,
        program: &Program,
        set: &PrimitiveSet,
        limits: &Limits,
    ) -> Program {
        match self {
            Mutation::Subtree => subtree(rng, program, set, limits),
            Mutation::Point => point(rng, program, set),
            Mutation::Hoist => hoist(rng, program),
            Mutation::Insert => insert(rng, program, set, limits),
            Mutation::Remove => remove(rng, program),
            Mutation::Constant => perturb_constants(rng, program, 0.1),
        }
    }
}

/// Replace a random subtree by a freshly grown one that keeps the program within `limits`.
pub fn subtree<R: Rng + ?Sized>(
    rng: &mut R,
    program: &Program,
    set: &PrimitiveSet,
    limits: &Limits,
) -> Program {
    let (lengths, _, levels) = shape(program);
    let all: Vec<usize> = (0..program.code.len()).collect();
    let Some(cut) = pick_node(rng, program, &all) else {
        return program.clone();
    };
    let removed = lengths[cut] as usize;
    let room_length = (limits.max_length + removed)
        .saturating_sub(program.code.len())
        .max(1);
    let room_depth = (limits.max_depth + 1)
        .saturating_sub(levels[cut] as usize)
        .max(1);
    let depth = rng.random_range(1..=room_depth);
    let fresh = creator::grow(rng, set, depth, room_length);
    let last = fresh.code.len() - 1;
    replace_subtree(program, (cut + 1 - removed, cut), &fresh, (0, last))
}

/// Change one node in place: a function to another of the same arity, a variable
/// to another variable (a weighted one keeps its weight), a constant to a new
/// random constant. Length and depth
/// are unchanged.
pub fn point<R: Rng + ?Sized>(rng: &mut R, program: &Program, set: &PrimitiveSet) -> Program {
    let mut child = program.clone();
    if child.code.is_empty() {
        return child;
    }
    let at = rng.random_range(0..child.code.len());
    let instr = child.code[at];
    match instr.op {
        Op::Var if set.num_vars > 0 => {
            child.code[at] = Instr::var(rng.random_range(0..set.num_vars) as u16)
        }
        // Another input under the same weight (perturbation moves weights).
        Op::Weighted if set.num_vars > 0 => {
            child.code[at].arg = rng.random_range(0..set.num_vars) as u16
        }
        Op::Const => child.constants[instr.arg as usize] = set.random_constant(rng),
        Op::Var | Op::Weighted => {}
        op => {
            let same: Vec<Op> = set
                .functions
                .iter()
                .copied()
                .filter(|f| f.arity() == op.arity())
                .collect();
            if !same.is_empty() {
                child.code[at] = Instr::function(same[rng.random_range(0..same.len())]);
            }
        }
    }
    child
}

/// Hoist: the program becomes one of its own subtrees (a function node where one
/// exists, so the result is smaller but not trivial).
pub fn hoist<R: Rng + ?Sized>(rng: &mut R, program: &Program) -> Program {
    let (lengths, _, _) = shape(program);
    let all: Vec<usize> = (0..program.code.len()).collect();
    let Some(root) = pick_node(rng, program, &all) else {
        return program.clone();
    };
    let start = root + 1 - lengths[root] as usize;
    compact_constants(&Program {
        code: program.code[start..=root].to_vec(),
        constants: program.constants.clone(),
    })
}

/// Perturb every constant: `c + sigma * (|c| + 1) * n` with `n` uniform in [-1, 1]
/// (relative for large constants, absolute near zero). Structure is unchanged.
pub fn perturb_constants<R: Rng + ?Sized>(rng: &mut R, program: &Program, sigma: f64) -> Program {
    let mut child = program.clone();
    for c in &mut child.constants {
        let moved = *c + sigma * (c.abs() + 1.0) * rng.random_range(-1.0..=1.0);
        if moved.is_finite() {
            *c = moved;
        }
    }
    child
}

/// Insert: a random function above a random subtree (Operon's insert-subtree,
/// PySR's insert-node): the subtree becomes an argument, a binary function's
/// other argument a fresh terminal on a random side. Lets `x` grow into
/// `sin(x)` or `x * c` in one step, keeping the rest. A copy when nothing fits.
pub fn insert<R: Rng + ?Sized>(
    rng: &mut R,
    program: &Program,
    set: &PrimitiveSet,
    limits: &Limits,
) -> Program {
    let room = limits.max_length.saturating_sub(program.code.len());
    let Some(op) = set.random_function(rng, room.min(2)) else {
        return program.clone();
    };
    let (lengths, heights, levels) = shape(program);
    // The subtree sinks one level: its deepest leaf must stay within the limit.
    let fitting: Vec<usize> = (0..program.code.len())
        .filter(|&i| (levels[i] + heights[i]) as usize <= limits.max_depth)
        .collect();
    if fitting.is_empty() {
        return program.clone();
    }
    let at = fitting[rng.random_range(0..fitting.len())];
    let start = at + 1 - lengths[at] as usize;
    let mut donor = Program {
        code: program.code[start..=at].to_vec(),
        constants: program.constants.clone(),
    };
    if op.arity() == 2 {
        let mut leaf = Program {
            code: Vec::new(),
            constants: donor.constants,
        };
        set.push_terminal(rng, &mut leaf);
        donor.constants = leaf.constants;
        if rng.random_bool(0.5) {
            donor.code.insert(0, leaf.code[0]);
        } else {
            donor.code.push(leaf.code[0]);
        }
    }
    donor.code.push(Instr::function(op));
    let last = donor.code.len() - 1;
    replace_subtree(program, (start, at), &donor, (0, last))
}

/// Remove: a random function node gives way to one of its arguments (PySR's
/// delete-node; hoist at an inner node). Shorter, never deeper.
pub fn remove<R: Rng + ?Sized>(rng: &mut R, program: &Program) -> Program {
    let functions: Vec<usize> = (0..program.code.len())
        .filter(|&i| !program.code[i].op.is_leaf())
        .collect();
    if functions.is_empty() {
        return program.clone();
    }
    let (lengths, _, _) = shape(program);
    let at = functions[rng.random_range(0..functions.len())];
    // Postfix: the last argument ends just before its function, each earlier
    // one just before the start of the next.
    let mut end = at - 1;
    for _ in 0..rng.random_range(0..program.code[at].op.arity()) {
        end -= lengths[end] as usize;
    }
    let kept = (end + 1 - lengths[end] as usize, end);
    replace_subtree(program, (at + 1 - lengths[at] as usize, at), program, kept)
}
