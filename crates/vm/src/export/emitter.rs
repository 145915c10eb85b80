//! One interface for printing the code generator's [`Item`]s in a language;
//! the expression printer (precedence, parentheses) is shared, each language
//! supplies its spelling.

use super::Language;
use super::ir::{Arg, BinOp, Expr, Function, Item, MathFn, Stmt, Table, Ty};
use crate::op::Op;

/// Binding strength of what is not a binary operation.
const ATOM: u8 = 9;
const UNARY: u8 = 7;
const SELECT: u8 = 0;

/// How one language spells the code generator's pieces.
pub trait Emitter {
    fn language(&self) -> Language;
    /// A real literal that reads back to the same bits.
    fn num(&self, v: f64) -> String {
        // `{:?}` is the shortest round-tripping text, with a decimal point
        // (Rust needs it to type the literal as f64).
        format!("{v:?}")
    }
    fn boolean(&self, v: bool) -> String;
    /// A binary operator with its spacing.
    fn bin_token(&self, op: BinOp) -> &'static str {
        bin_token(op)
    }
    fn not_token(&self) -> &'static str {
        "!"
    }
    fn math(&self, f: MathFn, a: String) -> String;
    /// A VM operation on printed operands (a whole, parenthesised term).
    fn op(&self, op: Op, args: &[String]) -> String;
    fn select(&self, cond: String, then: String, otherwise: String) -> String;
    fn call(&self, name: &str, args: &[String]) -> String {
        format!("{name}({})", args.join(", "))
    }
    fn arg(&self, arg: &Arg) -> String;
    /// One line of commentary (names from users' files are made harmless).
    fn comment(&self, text: &str) -> String;
    /// What every file starts with (includes, imports).
    fn prelude(&self) -> &'static str;
    /// The VM's operations as helper functions (after the prelude).
    fn helpers(&self) -> &'static str;
    fn table(&self, table: &Table) -> String;
    fn function(&self, function: &Function) -> String;
    fn stmt(&self, stmt: &Stmt, indent: usize, function: &Function) -> String;
}

/// A binary operator with its spacing, as C and Rust (and mostly Python) spell it.
pub fn bin_token(op: BinOp) -> &'static str {
    match op {
        BinOp::Add => " + ",
        BinOp::Sub => " - ",
        BinOp::Mul => " * ",
        BinOp::Div => " / ",
        BinOp::Rem => " % ",
        BinOp::Lt => " < ",
        BinOp::Gt => " > ",
        BinOp::Eq => " == ",
        BinOp::And => " && ",
        BinOp::Or => " || ",
    }
}

/// The file for `items` in `emitter`'s language.
pub fn emit(emitter: &dyn Emitter, items: &[Item]) -> String {
    let mut out = emitter.prelude().to_string();
    for item in items {
        match item {
            Item::Comment(text) => out += &emitter.comment(text),
            Item::Helpers => {
                out += emitter.helpers();
                out.push('\n');
            }
            Item::Table(table) => out += &emitter.table(table),
            Item::Function(function) => {
                out += &emitter.function(function);
                out.push('\n');
            }
        }
    }
    out
}

/// `expr` as text in `emitter`'s language.
pub fn expr(emitter: &dyn Emitter, e: &Expr) -> String {
    printed(emitter, e).0
}

/// The text and how strongly it binds.
fn printed(em: &dyn Emitter, e: &Expr) -> (String, u8) {
    match e {
        Expr::Num(v) if *v < 0.0 => (em.num(*v), UNARY),
        Expr::Num(v) => (em.num(*v), ATOM),
        Expr::Int(v) => (v.to_string(), ATOM),
        Expr::Bool(v) => (em.boolean(*v), ATOM),
        Expr::Var(name) => (name.clone(), ATOM),
        Expr::At(array, index) => (format!("{array}[{}]", expr(em, index)), ATOM),
        Expr::Bin(op, a, b) => {
            let p = op.precedence();
            // Left-associative: the right operand must bind tighter; a
            // comparison's operands both (they do not chain in Rust).
            let left_min = if p == 3 { p + 1 } else { p };
            let text = format!(
                "{}{}{}",
                wrapped(em, a, left_min),
                em.bin_token(*op),
                wrapped(em, b, p + 1)
            );
            (text, p)
        }
        Expr::Neg(a) => (format!("-{}", wrapped(em, a, UNARY)), UNARY),
        Expr::Not(a) => (
            format!("{}{}", em.not_token(), wrapped(em, a, UNARY)),
            UNARY,
        ),
        Expr::Math(f, a) => (em.math(*f, expr(em, a)), ATOM),
        Expr::Op(op, args) => {
            let args: Vec<String> = args.iter().map(|a| expr(em, a)).collect();
            (em.op(*op, &args), ATOM)
        }
        Expr::Call(name, args) => {
            let args: Vec<String> = args.iter().map(|a| em.arg(a)).collect();
            (em.call(name, &args), ATOM)
        }
        Expr::Select(c, a, b) => (em.select(expr(em, c), expr(em, a), expr(em, b)), SELECT),
    }
}

fn wrapped(em: &dyn Emitter, e: &Expr, min: u8) -> String {
    let (text, p) = printed(em, e);
    if p < min { format!("({text})") } else { text }
}

/// The statements C and Rust spell alike but for their loop and `if`
/// headers (`for_header`, `if_header`): blocks in braces, `;` after each.
pub fn braced_stmt(
    em: &dyn Emitter,
    s: &Stmt,
    indent: usize,
    function: &Function,
    for_header: impl Fn(&str, String, String) -> String,
    if_header: impl Fn(String) -> String,
) -> String {
    let at = pad(indent);
    let inner = |body: &[Stmt]| block(em, body, indent + 1, function);
    match s {
        Stmt::For {
            var,
            from,
            to,
            body,
        } => format!(
            "{at}{} {{\n{}{at}}}\n",
            for_header(var, expr(em, from), expr(em, to)),
            inner(body)
        ),
        Stmt::If {
            cond,
            then,
            otherwise,
        } => {
            let mut text = format!(
                "{at}{} {{\n{}{at}}}",
                if_header(expr(em, cond)),
                inner(then)
            );
            if !otherwise.is_empty() {
                text += &format!(" else {{\n{}{at}}}", inner(otherwise));
            }
            text + "\n"
        }
        Stmt::Set { target, value } => {
            format!("{at}{} = {};\n", expr(em, target), expr(em, value))
        }
        Stmt::Return(Some(value)) => format!("{at}return {};\n", expr(em, value)),
        Stmt::Return(None) => format!("{at}return;\n"),
        Stmt::Comment(text) => format!("{at}{}", em.comment(text)),
        // Declarations, calls and copies are each language's own.
        Stmt::Let { .. } | Stmt::Local { .. } | Stmt::Fill { .. } | Stmt::Copy { .. } => {
            em.stmt(s, indent, function)
        }
    }
}

/// Statements one level deeper.
pub fn block(em: &dyn Emitter, body: &[Stmt], indent: usize, function: &Function) -> String {
    body.iter().map(|s| em.stmt(s, indent, function)).collect()
}

pub fn pad(indent: usize) -> String {
    " ".repeat(4 * indent)
}

/// A table's values as literals, `row` to a line.
pub fn table_rows(em: &dyn Emitter, table: &Table, indent: &str) -> String {
    let literal = |v: f64| match table.ty {
        Ty::Real => em.num(v),
        Ty::Index => format!("{}", v as usize),
        Ty::Bool => em.boolean(v != 0.0),
    };
    table
        .values
        .chunks(table.row.max(1))
        .map(|row| {
            let items: Vec<String> = row.iter().map(|v| literal(*v)).collect();
            format!("{indent}{},", items.join(", "))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Text on one line (names come from users' files).
pub fn one_line(text: &str) -> String {
    text.replace(['\n', '\r'], " ")
}
