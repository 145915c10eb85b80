//! Infix text for programs: a printer and a parser that read each other exactly.
//!
//! Grammar (loosest binding first; `^` takes a small integer exponent):
//!
//! ```text
//! expr  := term (('+' | '-') term)*
//! term  := unary (('*' | '/') unary)*
//! unary := '-' unary | power
//! power := atom ('^' integer)?
//! atom  := number | variable | function '(' expr (',' expr)* ')' | '(' expr ')'
//! variable := identifier | '`' any text, '``' for a backquote '`'
//! ```
//!
//! `/` is the VM's protected division and `aq(a, b)` the analytic quotient.
//! Variables are the dataset's column names (in backquotes when not plain
//! identifiers: `` `x-1` ``), or `x0`, `x1`, ... by index when there are no names.
//! The printer puts parentheses only where the grammar needs them and prints
//! constants in the shortest form that parses back to the same bits, so
//! `print(parse(print(p))) == print(p)` for every program. A weighted leaf
//! prints as the product it equals (`2.5 * x`), which parses back to three
//! plain nodes of the same value; [`Program::fold_weighted_leaves`] turns it
//! back into one.
//!
//! [`Program::fold_weighted_leaves`]: crate::Program::fold_weighted_leaves

mod parse;
mod print;

pub use parse::{ParseError, parse};
pub use print::{print, print_rounded};

/// Function names as written in infix, with their operation.
pub(crate) const FUNCTION_NAMES: [(&str, crate::Op); 10] = [
    ("sin", crate::Op::Sin),
    ("cos", crate::Op::Cos),
    ("tanh", crate::Op::Tanh),
    ("exp", crate::Op::Exp),
    ("log", crate::Op::Log),
    ("sqrt", crate::Op::Sqrt),
    ("abs", crate::Op::Abs),
    ("square", crate::Op::Square),
    ("neg", crate::Op::Neg),
    ("aq", crate::Op::Aq),
];
