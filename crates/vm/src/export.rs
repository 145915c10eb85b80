//! Programs as source code in other languages: C and Rust functions that
//! compute what the VM computes (same protected operations, same saturation),
//! and SymPy expressions for symbolic work (protected operations as
//! `Piecewise`; saturation and the `exp` clamp left out, as they never bind on
//! the data a model was fitted to).

use crate::op::Op;
use crate::program::Program;
use crate::structure::subtree_start;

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

/// The helper functions C and Rust expressions call (`gp_add`, `gp_div`, ...),
/// each the VM's definition of the operation in `op.rs`.
pub fn helpers(language: Language) -> &'static str {
    match language {
        Language::C => C_HELPERS,
        Language::Rust => RUST_HELPERS,
        Language::Python => PYTHON_HELPERS,
        Language::Sympy => "",
    }
}

const C_HELPERS: &str = r#"#include <float.h>
#include <math.h>

/* The VM's operations (gpcal crates/vm/src/op.rs): total on finite inputs. */
static inline double gp_sat(double v) { return v > DBL_MAX ? DBL_MAX : (v < -DBL_MAX ? -DBL_MAX : v); }
static inline double gp_add(double a, double b) { return gp_sat(a + b); }
static inline double gp_sub(double a, double b) { return gp_sat(a - b); }
static inline double gp_mul(double a, double b) { return gp_sat(a * b); }
static inline double gp_div(double a, double b) { return fabs(b) > 0.001 ? gp_sat(a / b) : 1.0; }
static inline double gp_aq(double a, double b) { return a / sqrt(1.0 + b * b); }
static inline double gp_neg(double a) { return -a; }
static inline double gp_square(double a) { return gp_sat(a * a); }
static inline double gp_abs(double a) { return fabs(a); }
static inline double gp_sin(double a) { return sin(a); }
static inline double gp_cos(double a) { return cos(a); }
static inline double gp_tanh(double a) { return tanh(a); }
static inline double gp_exp(double a) { return gp_sat(exp(a < -708.0 ? -708.0 : (a > 709.0 ? 709.0 : a))); }
static inline double gp_log(double a) { return fabs(a) > 0.001 ? log(fabs(a)) : 0.0; }
static inline double gp_sqrt(double a) { return sqrt(fabs(a)); }
"#;

const RUST_HELPERS: &str = r#"// The VM's operations (gpcal crates/vm/src/op.rs): total on finite inputs.
#[allow(dead_code)]
mod gp {
    fn sat(v: f64) -> f64 { v.clamp(-f64::MAX, f64::MAX) }
    pub fn add(a: f64, b: f64) -> f64 { sat(a + b) }
    pub fn sub(a: f64, b: f64) -> f64 { sat(a - b) }
    pub fn mul(a: f64, b: f64) -> f64 { sat(a * b) }
    pub fn div(a: f64, b: f64) -> f64 { if b.abs() > 0.001 { sat(a / b) } else { 1.0 } }
    pub fn aq(a: f64, b: f64) -> f64 { a / (1.0 + b * b).sqrt() }
    pub fn neg(a: f64) -> f64 { -a }
    pub fn square(a: f64) -> f64 { sat(a * a) }
    pub fn abs(a: f64) -> f64 { a.abs() }
    pub fn sin(a: f64) -> f64 { a.sin() }
    pub fn cos(a: f64) -> f64 { a.cos() }
    pub fn tanh(a: f64) -> f64 { a.tanh() }
    pub fn exp(a: f64) -> f64 { sat(a.clamp(-708.0, 709.0).exp()) }
    pub fn log(a: f64) -> f64 { if a.abs() > 0.001 { a.abs().ln() } else { 0.0 } }
    pub fn sqrt(a: f64) -> f64 { a.abs().sqrt() }
}
"#;

const PYTHON_HELPERS: &str = r#"import math

# The VM's operations (gpcal crates/vm/src/op.rs): total on finite inputs.
_MAX = 1.7976931348623157e308
def gp_sat(v): return max(-_MAX, min(_MAX, v))
def gp_add(a, b): return gp_sat(a + b)
def gp_sub(a, b): return gp_sat(a - b)
def gp_mul(a, b): return gp_sat(a * b)
def gp_div(a, b): return gp_sat(a / b) if abs(b) > 0.001 else 1.0
def gp_aq(a, b): return a / math.sqrt(1.0 + b * b)
def gp_neg(a): return -a
def gp_square(a): return gp_sat(a * a)
def gp_abs(a): return abs(a)
def gp_sin(a): return math.sin(a)
def gp_cos(a): return math.cos(a)
def gp_tanh(a): return math.tanh(a)
def gp_exp(a): return gp_sat(math.exp(max(-708.0, min(709.0, a))))
def gp_log(a): return math.log(abs(a)) if abs(a) > 0.001 else 0.0
def gp_sqrt(a): return math.sqrt(abs(a))
"#;

/// The program (which must be valid) as an expression over variables `names`.
pub fn expression(program: &Program, names: &[String], language: Language) -> String {
    node(
        program,
        program.code.len() - 1,
        &identifiers(names, language),
        language,
    )
}

fn constant(value: f64, language: Language) -> String {
    // `{:?}` prints the shortest text that reads back to the same bits, with a
    // decimal point (Rust needs it to type the literal as f64).
    let text = format!("{value:?}");
    match language {
        Language::Sympy if value < 0.0 => format!("({text})"),
        _ => text,
    }
}

/// `ids` are the variables' identifiers (see [`identifiers`]).
fn node(program: &Program, at: usize, ids: &[String], language: Language) -> String {
    let instr = program.code[at];
    let call = |name: &str, args: &[String]| match language {
        Language::Rust => format!("gp::{name}({})", args.join(", ")),
        _ => format!("gp_{name}({})", args.join(", ")),
    };
    match instr.op {
        Op::Var => ids[instr.arg as usize].clone(),
        Op::Const => constant(program.constants[instr.arg as usize], language),
        Op::Weighted => {
            let weight = constant(program.constants[instr.weight as usize], language);
            let variable = ids[instr.arg as usize].clone();
            match language {
                Language::Sympy => format!("({weight}*{variable})"),
                _ => call(Op::Mul.name(), &[weight, variable]),
            }
        }
        op if op.arity() == 2 => {
            let b_start = subtree_start(&program.code, at - 1);
            let a = node(program, b_start - 1, ids, language);
            let b = node(program, at - 1, ids, language);
            if language == Language::Sympy {
                return match op {
                    Op::Add => format!("({a} + {b})"),
                    Op::Sub => format!("({a} - {b})"),
                    Op::Mul => format!("({a}*{b})"),
                    Op::Div => format!("Piecewise(({a}/{b}, Abs({b}) > 0.001), (1, True))"),
                    _ => format!("({a}/sqrt(1 + ({b})**2))"),
                };
            }
            call(op.name(), &[a, b])
        }
        op => {
            let a = node(program, at - 1, ids, language);
            if language == Language::Sympy {
                return match op {
                    Op::Neg => format!("(-{a})"),
                    Op::Square => format!("({a})**2"),
                    Op::Abs => format!("Abs({a})"),
                    Op::Sin => format!("sin({a})"),
                    Op::Cos => format!("cos({a})"),
                    Op::Tanh => format!("tanh({a})"),
                    Op::Exp => format!("exp({a})"),
                    Op::Log => format!("Piecewise((log(Abs({a})), Abs({a}) > 0.001), (0, True))"),
                    _ => format!("sqrt(Abs({a}))"),
                };
            }
            call(op.name(), &[a])
        }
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
    (slope, intercept): (f64, f64),
) -> String {
    let body = expression(program, names, language);
    let (slope, intercept) = (constant(slope, language), constant(intercept, language));
    // Only the variables the program reads (unused locals are warnings in C).
    let mut used = vec![false; names.len()];
    for instr in &program.code {
        if matches!(instr.op, Op::Var | Op::Weighted) {
            used[instr.arg as usize] = true;
        }
    }
    let ids = identifiers(names, language);
    let bindings = |prefix: &str, suffix: &str| -> String {
        ids.iter()
            .enumerate()
            .filter(|(k, _)| used[*k])
            .map(|(k, id)| format!("    {prefix}{id} = x[{k}]{suffix};\n"))
            .collect()
    };
    match language {
        Language::C => format!(
            "double {name}(const double *x) {{\n{}    (void)x;\n    return {slope} * {body} + {intercept};\n}}\n",
            bindings("const double ", "")
        ),
        Language::Rust => format!(
            "#[allow(unused_variables, clippy::all)]\npub fn {name}(x: &[f64]) -> f64 {{\n{}    {slope} * {body} + {intercept}\n}}\n",
            bindings("let ", "")
        ),
        Language::Python => format!(
            "def {name}(x):\n{}    return {slope} * {body} + {intercept}\n",
            bindings("", "").replace(";\n", "\n")
        ),
        Language::Sympy => format!("{slope}*{body} + {intercept}"),
    }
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
