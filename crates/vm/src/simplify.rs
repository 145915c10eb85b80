//! Simplification for people: the junk evolution leaves (`x - -y`,
//! `a*x - a*x`, `1 * x`, `-(a - b)`, constant subtrees) rewritten away so
//! a printed formula says what it computes.
//!
//! Every rewrite keeps the VM's f64 value bit for bit (up to the sign of a
//! zero, which no VM operation tells apart), so a simplified formula
//! evaluates exactly as its program: the arithmetic operations saturate
//! (values stay finite), so `x - x == 0`, `x * 0 == 0`, `a - -b == a + b` and
//! `-(a - b) == b - a` hold exactly, and reordering a commutative operation
//! changes nothing. Collecting constants (`c1 * (c2 * x)` -> `(c1 c2) * x`)
//! would round once more, which inside `cos(exp(..))` shows in the 7th digit,
//! so it is not done.

use crate::fold::{binary, unary};
use crate::op::Op;
use crate::program::{Instr, Program};

/// One node in postfix order, leaves carrying their values.
#[derive(Clone, Copy, Debug)]
enum Item {
    Var(u16),
    Const(f64),
    /// Variable times weight (the VM's weighted leaf).
    Weighted(u16, f64),
    Op(Op),
}

impl PartialEq for Item {
    fn eq(&self, other: &Item) -> bool {
        match (*self, *other) {
            (Item::Var(a), Item::Var(b)) => a == b,
            (Item::Const(a), Item::Const(b)) => a.to_bits() == b.to_bits(),
            (Item::Weighted(a, w), Item::Weighted(b, v)) => a == b && w.to_bits() == v.to_bits(),
            (Item::Op(a), Item::Op(b)) => a == b,
            _ => false,
        }
    }
}

/// A subtree as its postfix items (children before their operation).
type Tree = Vec<Item>;

impl Program {
    /// This program simplified for display (see the module notes); `self`
    /// must be well formed. Never longer than `self`.
    pub fn simplify(&self) -> Program {
        let mut stack: Vec<Tree> = Vec::with_capacity(16);
        for instr in &self.code {
            let tree = match instr.op {
                Op::Var => vec![Item::Var(instr.arg)],
                Op::Const => vec![Item::Const(self.constants[instr.arg as usize])],
                Op::Weighted => weighted(instr.arg, self.constants[instr.weight as usize]),
                op if op.arity() == 2 => {
                    let b = stack.pop().expect("well-formed code");
                    let a = stack.pop().expect("well-formed code");
                    binary_node(op, a, b)
                }
                op => {
                    let a = stack.pop().expect("well-formed code");
                    unary_node(op, a)
                }
            };
            stack.push(tree);
        }
        let simplified = to_program(&stack.pop().unwrap_or_default());
        // A rewrite can only shorten, but the guarantee is cheap to keep.
        if simplified.len() <= self.len() {
            simplified
        } else {
            self.clone()
        }
    }
}

fn to_program(tree: &Tree) -> Program {
    let mut program = Program::default();
    for item in tree {
        let next = program.constants.len() as u16;
        let instr = match *item {
            Item::Var(v) => Instr::var(v),
            Item::Const(c) => {
                program.constants.push(c);
                Instr::constant(next)
            }
            Item::Weighted(v, w) => {
                program.constants.push(w);
                Instr::weighted(v, next)
            }
            Item::Op(op) => Instr::function(op),
        };
        program.code.push(instr);
    }
    program
}

fn arity(item: &Item) -> usize {
    match item {
        Item::Op(op) => op.arity(),
        _ => 0,
    }
}

/// The value of a tree that is one constant.
fn constant(tree: &[Item]) -> Option<f64> {
    match tree {
        [Item::Const(c)] => Some(*c),
        _ => None,
    }
}

/// The root operation of a tree whose root is a function.
fn root(tree: &[Item]) -> Option<Op> {
    match tree.last() {
        Some(Item::Op(op)) => Some(*op),
        _ => None,
    }
}

/// The operands of a function node, in order (left, right for binary ones).
fn operands(tree: &[Item]) -> Vec<&[Item]> {
    let body = &tree[..tree.len() - 1];
    let mut children = Vec::with_capacity(2);
    let mut end = body.len();
    for _ in 0..arity(tree.last().expect("a node")) {
        // Walk back until the subtree ending at `end` is complete.
        let mut needed = 1usize;
        let mut start = end;
        while needed > 0 {
            start -= 1;
            needed = needed - 1 + arity(&body[start]);
        }
        children.push(&body[start..end]);
        end = start;
    }
    children.reverse();
    children
}

fn node(op: Op, children: &[&[Item]]) -> Tree {
    let mut tree: Tree = children.iter().flat_map(|c| c.iter().copied()).collect();
    tree.push(Item::Op(op));
    tree
}

fn weighted(variable: u16, weight: f64) -> Tree {
    if weight == 1.0 {
        vec![Item::Var(variable)]
    } else if weight == 0.0 {
        vec![Item::Const(0.0)]
    } else {
        vec![Item::Weighted(variable, weight)]
    }
}

/// `-t` when `t` leads with a negative factor (a negative constant or
/// weight, through products): the magnitude that `a - t` becomes `a + |t|`
/// with, exactly (negation only flips the sign bit). Not through quotients:
/// protected division answers 1 for a denominator near zero whatever the
/// numerator's sign, so `(-a) / b` and `-(a / b)` differ there.
fn negative_multiple(tree: &[Item]) -> Option<Tree> {
    match tree {
        [Item::Weighted(v, w)] if *w < 0.0 => Some(weighted(*v, -w)),
        [Item::Const(c)] if *c < 0.0 => Some(vec![Item::Const(-c)]),
        _ => match root(tree)? {
            op @ Op::Mul => {
                let parts = operands(tree);
                let leading = negative_multiple(parts[0])?;
                Some(binary_node(op, leading, parts[1].to_vec()))
            }
            _ => None,
        },
    }
}

fn unary_node(op: Op, a: Tree) -> Tree {
    if let Some(c) = constant(&a) {
        return vec![Item::Const(unary(op, c))];
    }
    if op == Op::Neg {
        match (a.as_slice(), root(&a)) {
            ([Item::Weighted(v, w)], _) => return weighted(*v, -w),
            (_, Some(Op::Neg)) => return operands(&a)[0].to_vec(),
            (_, Some(Op::Sub)) => {
                let parts = operands(&a);
                return binary_node(Op::Sub, parts[1].to_vec(), parts[0].to_vec());
            }
            (_, Some(Op::Mul)) => {
                let parts = operands(&a);
                if let Some(c) = constant(parts[0]) {
                    return binary_node(Op::Mul, vec![Item::Const(-c)], parts[1].to_vec());
                }
            }
            _ => {}
        }
    }
    node(op, &[&a])
}

fn binary_node(op: Op, a: Tree, b: Tree) -> Tree {
    let (ca, cb) = (constant(&a), constant(&b));
    if let (Some(x), Some(y)) = (ca, cb) {
        return vec![Item::Const(binary(op, x, y))];
    }
    match op {
        Op::Add => sum(a, b),
        Op::Sub => difference(a, b),
        Op::Mul => product(a, b),
        Op::Div if cb == Some(1.0) => a,
        Op::Div if cb == Some(-1.0) => unary_node(Op::Neg, a),
        _ => node(op, &[&a, &b]),
    }
}

fn sum(a: Tree, b: Tree) -> Tree {
    if constant(&a) == Some(0.0) {
        return b;
    }
    if constant(&b) == Some(0.0) {
        return a;
    }
    // Constants last in a sum (`x + 1`), as people write them.
    if constant(&a).is_some() {
        return sum(b, a);
    }
    if root(&b) == Some(Op::Neg) {
        return difference(a, operands(&b)[0].to_vec());
    }
    if root(&a) == Some(Op::Neg) {
        return difference(b, operands(&a)[0].to_vec());
    }
    if let Some(magnitude) = negative_multiple(&b) {
        return difference(a, magnitude);
    }
    if a == b {
        return product(vec![Item::Const(2.0)], a);
    }
    node(Op::Add, &[&a, &b])
}

fn difference(a: Tree, b: Tree) -> Tree {
    if a == b {
        return vec![Item::Const(0.0)];
    }
    if constant(&b) == Some(0.0) {
        return a;
    }
    if constant(&a) == Some(0.0) {
        return unary_node(Op::Neg, b);
    }
    if root(&b) == Some(Op::Neg) {
        return sum(a, operands(&b)[0].to_vec());
    }
    if let Some(magnitude) = negative_multiple(&b) {
        return sum(a, magnitude);
    }
    node(Op::Sub, &[&a, &b])
}

fn product(a: Tree, b: Tree) -> Tree {
    // Constants first in a product (`2 * x`).
    if constant(&b).is_some() && constant(&a).is_none() {
        return product(b, a);
    }
    if let Some(c) = constant(&a) {
        if c == 1.0 {
            return b;
        }
        if c == 0.0 {
            return vec![Item::Const(0.0)];
        }
        if c == -1.0 {
            return unary_node(Op::Neg, b);
        }
        if root(&b) == Some(Op::Neg) {
            return product(vec![Item::Const(-c)], operands(&b)[0].to_vec());
        }
    }
    if root(&a) == Some(Op::Neg) && root(&b) == Some(Op::Neg) {
        return product(operands(&a)[0].to_vec(), operands(&b)[0].to_vec());
    }
    // (-p) * (-q) == p * q exactly.
    if let (Some(p), Some(q)) = (negative_multiple(&a), negative_multiple(&b)) {
        return product(p, q);
    }
    node(Op::Mul, &[&a, &b])
}

#[cfg(test)]
mod tests {
    use crate::infix;

    fn simplified(text: &str) -> String {
        let names: Vec<String> = vec!["x".into(), "y".into()];
        let program = infix::parse(text, &names).expect("test formula parses");
        infix::print(&program.fold_weighted_leaves().simplify(), &names)
    }

    #[test]
    fn junk_is_rewritten_away() {
        assert_eq!(simplified("x - -y"), "x + y");
        assert_eq!(simplified("x + -y"), "x - y");
        assert_eq!(simplified("-x + y"), "y - x");
        assert_eq!(simplified("(0.5 * x - 0.5 * x) + y"), "y");
        assert_eq!(simplified("1 * x + 0"), "x");
        assert_eq!(simplified("x * 2"), "2 * x");
        assert_eq!(simplified("2 * -(y + x)"), "-2 * (y + x)");
        assert_eq!(simplified("x - -0.25"), "x + 0.25");
        assert_eq!(simplified("y - -3 * x"), "y + 3 * x");
        assert_eq!(simplified("-(x - y)"), "y - x");
        assert_eq!(
            simplified("sin(2 * 0.5) * x"),
            format!("{} * x", 1.0f64.sin())
        );
        assert_eq!(simplified("x / 1 + -1 * y"), "x - y");
        assert_eq!(simplified("x + x"), "2 * x");
        assert_eq!(simplified("-x * -y"), "x * y");
        assert_eq!(simplified("y - -2 * x * (3 * y)"), "y + 2 * x * (3 * y)");
        assert_eq!(simplified("-0.5 * (-2 * x)"), "0.5 * (2 * x)");
    }
}
