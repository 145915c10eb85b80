//! Programs as source code in other languages: C, Rust and Python functions
//! that compute what the VM computes (same protected operations, same
//! saturation), and SymPy expressions for symbolic work (protected operations
//! as `Piecewise`; saturation and the `exp` clamp left out, as they never bind
//! on the data a model was fitted to).
//!
//! One code generator serves every export: builders write [`ir`] items
//! (tables, functions of straight-line statements and loops), and one
//! [`Emitter`] per language prints them. Regression models use
//! [`function`]; calibration layers build their kinematics in the IR too.

mod c;
mod emitter;
pub mod ir;
mod python;
mod rust;

pub use emitter::{Emitter, emit, expr as ir_expr};

use crate::op::Op;
use crate::program::Program;
use crate::structure::subtree_start;
use c::C;
use ir::{Expr, Function, Output, ParamKind, Stmt, build};
use python::Python;
use rust::Rust;

/// A target language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Language {
    C,
    Rust,
    /// Plain Python (`math`), computing what the VM computes.
    Python,
    /// SymPy expressions (`sympy.sympify` reads them), for symbolic work.
    Sympy,
}

/// `name` as an identifier: anything but letters, digits and `_` becomes `_`,
/// and a leading digit gets a `v` in front.
pub fn identifier(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'v');
    }
    out
}

/// Words no identifier may be in any target language: keywords, the
/// exported function's own parameter `x`, and the helpers' prefixes.
const RESERVED: &[&str] = &[
    // C
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    // Rust
    "as",
    "async",
    "await",
    "crate",
    "dyn",
    "false",
    "fn",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "self",
    "Self",
    "super",
    "trait",
    "true",
    "type",
    "unsafe",
    "use",
    "where",
    "abstract",
    "become",
    "box",
    "final",
    "gen",
    "macro",
    "override",
    "priv",
    "try",
    "typeof",
    "unsized",
    "virtual",
    "yield",
    "f64",
    "gp",
    // Python and SymPy
    "and",
    "assert",
    "class",
    "def",
    "del",
    "elif",
    "except",
    "finally",
    "from",
    "global",
    "import",
    "is",
    "lambda",
    "nonlocal",
    "not",
    "or",
    "pass",
    "raise",
    "with",
    "None",
    "True",
    "False",
    "math",
    "sin",
    "cos",
    "tanh",
    "exp",
    "log",
    "sqrt",
    "Abs",
    "Piecewise",
];

/// The parameter the exported C, Rust and Python functions read their inputs from.
const PARAMETER: &str = "x";

/// One identifier per name, all distinct and none reserved: `identifier`'s
/// spelling, with `_<k>` added where two names would meet (`x-1` and `x_1`)
/// or a name is a keyword (or, in a function, its parameter `x`), so the
/// code computes what the program does.
pub fn identifiers(names: &[String], language: Language) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        let mut id = identifier(name);
        let taken = RESERVED.contains(&id.as_str())
            || (language != Language::Sympy && id == PARAMETER)
            || id.starts_with("gp_")
            || out.contains(&id);
        if taken {
            id = format!("{id}_{k}");
            while out.contains(&id) {
                id.push('_');
            }
        }
        out.push(id);
    }
    out
}

/// The language's emitter.
pub fn emitter(language: Language) -> &'static dyn Emitter {
    match language {
        Language::C => &C,
        Language::Rust => &Rust,
        Language::Python => &Python { symbolic: false },
        Language::Sympy => &Python { symbolic: true },
    }
}

/// The helper functions C, Rust and Python expressions call (`gp_add`,
/// `gp_div`, ...), each the VM's definition of the operation in `op.rs`,
/// after the includes or imports they need: what a file holding
/// [`function`]s starts with.
pub fn helpers(language: Language) -> String {
    let em = emitter(language);
    format!("{}{}", em.prelude(), em.helpers())
}

/// The program (which must be valid) as an expression over variables `names`.
pub fn expression(program: &Program, names: &[String], language: Language) -> String {
    let ids = identifiers(names, language);
    ir_expr(emitter(language), &program_expr(program, &ids))
}

/// The program (which must be valid) as an expression over variables `ids`
/// (see [`identifiers`]).
pub fn program_expr(program: &Program, ids: &[String]) -> Expr {
    node(program, program.code.len() - 1, ids)
}

fn node(program: &Program, at: usize, ids: &[String]) -> Expr {
    let instr = program.code[at];
    match instr.op {
        Op::Var => Expr::Var(ids[instr.arg as usize].clone()),
        Op::Const => Expr::Num(program.constants[instr.arg as usize]),
        Op::Weighted => Expr::Op(
            Op::Mul,
            vec![
                Expr::Num(program.constants[instr.weight as usize]),
                Expr::Var(ids[instr.arg as usize].clone()),
            ],
        ),
        op if op.arity() == 2 => {
            let b_start = subtree_start(&program.code, at - 1);
            let a = node(program, b_start - 1, ids);
            let b = node(program, at - 1, ids);
            Expr::Op(op, vec![a, b])
        }
        op => Expr::Op(op, vec![node(program, at - 1, ids)]),
    }
}

/// `name(x) = slope * program(x) + intercept` as a function reading its
/// variables from the array `x` in the order of `names` (only those the
/// program reads are bound: unused locals are warnings in C).
pub fn program_function(
    program: &Program,
    names: &[String],
    language: Language,
    name: &str,
    (slope, intercept): (f64, f64),
) -> Function {
    let mut used = vec![false; names.len()];
    for instr in &program.code {
        if matches!(instr.op, Op::Var | Op::Weighted) {
            used[instr.arg as usize] = true;
        }
    }
    let ids = identifiers(names, language);
    let mut body: Vec<Stmt> = ids
        .iter()
        .enumerate()
        .filter(|(k, _)| used[*k])
        .map(|(k, id)| build::real(id, build::at(PARAMETER, build::int(k))))
        .collect();
    let value = build::add(
        build::mul(build::num(slope), program_expr(program, &ids)),
        build::num(intercept),
    );
    body.push(Stmt::Return(Some(value)));
    Function {
        name: name.into(),
        doc: "The evolved program, linear scaling included.".into(),
        public: true,
        params: vec![build::param(PARAMETER, ParamKind::Array)],
        output: Output::Real,
        body,
    }
}

/// A whole function `name(x) = slope * program(x) + intercept`, reading its
/// variables from an array in the order of `names` (C: `const double *x`;
/// Rust: `&[f64]`), or for SymPy the expression alone.
pub fn function(
    program: &Program,
    names: &[String],
    language: Language,
    name: &str,
    scaling: (f64, f64),
) -> String {
    let em = emitter(language);
    if language == Language::Sympy {
        let ids = identifiers(names, language);
        let value = build::add(
            build::mul(build::num(scaling.0), program_expr(program, &ids)),
            build::num(scaling.1),
        );
        return ir_expr(em, &value);
    }
    em.function(&program_function(program, names, language, name, scaling))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infix::parse;

    #[test]
    fn identifiers_are_valid() {
        assert_eq!(identifier("temperature_c"), "temperature_c");
        assert_eq!(identifier("x [mm]"), "x__mm_");
        assert_eq!(identifier("2x"), "v2x");
    }

    #[test]
    fn names_that_meet_or_are_keywords_get_distinct_identifiers() {
        let names: Vec<String> = ["x-1", "x_1", "int", "x", "gp_add", "y"]
            .map(String::from)
            .to_vec();
        let ids = identifiers(&names, Language::C);
        assert_eq!(ids, ["x_1", "x_1_1", "int_2", "x_3", "gp_add_4", "y"]);
        assert_eq!(identifiers(&names, Language::Sympy)[3], "x");
        let program = parse("`x-1` - x_1 + int * x + gp_add", &names).unwrap();
        let c = function(&program, &names, Language::C, "f", (1.0, 0.0));
        assert!(
            c.contains("const double x_1 = x[0];") && c.contains("const double x_1_1 = x[1];"),
            "{c}"
        );
        assert!(
            c.contains("const double int_2 = x[2];") && c.contains("const double x_3 = x[3];"),
            "{c}"
        );
    }

    #[test]
    fn sympy_text_reads_as_the_formula() {
        let names = vec!["x".to_string(), "y".to_string()];
        let program = parse("x / (y - 0.5) + sqrt(x)", &names).unwrap();
        let text = function(&program, &names, Language::Sympy, "f", (2.0, -1.0));
        assert_eq!(
            text,
            "2.0*(Piecewise((x/(y - 0.5), Abs((y - 0.5)) > 0.001), (1, True)) + sqrt(Abs(x))) + (-1.0)"
        );
    }
}
