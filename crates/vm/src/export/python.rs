//! Python with `math`, and SymPy: the same statements, SymPy spelling the
//! VM's protected operations as `Piecewise` for symbolic work (saturation and
//! the `exp` clamp left out, as they never bind on the data a model was
//! fitted to).

use super::Language;
use super::emitter::{Emitter, bin_token, block, expr, one_line, pad, table_rows};
use super::ir::{Arg, BinOp, Expr, Function, MathFn, Output, Stmt, Table};
use crate::op::Op;

pub struct Python {
    /// SymPy expressions instead of the VM's helper functions.
    pub symbolic: bool,
}

impl Emitter for Python {
    fn language(&self) -> Language {
        if self.symbolic {
            Language::Sympy
        } else {
            Language::Python
        }
    }
    fn num(&self, v: f64) -> String {
        match self.symbolic {
            true if v < 0.0 => format!("({v:?})"),
            _ => format!("{v:?}"),
        }
    }
    fn boolean(&self, v: bool) -> String {
        if v { "True" } else { "False" }.into()
    }
    fn bin_token(&self, op: BinOp) -> &'static str {
        match op {
            BinOp::Mul if self.symbolic => "*",
            BinOp::And => " and ",
            BinOp::Or => " or ",
            op => bin_token(op),
        }
    }
    fn not_token(&self) -> &'static str {
        "not "
    }
    fn math(&self, f: MathFn, a: String) -> String {
        match (f, self.symbolic) {
            (MathFn::Abs, false) => format!("abs({a})"),
            (MathFn::Abs, true) => format!("Abs({a})"),
            (f, false) => format!("math.{}({a})", f.name()),
            (f, true) => format!("{}({a})", f.name()),
        }
    }
    fn op(&self, op: Op, args: &[String]) -> String {
        if !self.symbolic {
            return format!("gp_{}({})", op.name(), args.join(", "));
        }
        match (op, args) {
            (Op::Add, [a, b]) => format!("({a} + {b})"),
            (Op::Sub, [a, b]) => format!("({a} - {b})"),
            (Op::Mul, [a, b]) => format!("({a}*{b})"),
            (Op::Div, [a, b]) => format!("Piecewise(({a}/{b}, Abs({b}) > 0.001), (1, True))"),
            (Op::Aq, [a, b]) => format!("({a}/sqrt(1 + ({b})**2))"),
            (Op::Neg, [a]) => format!("(-{a})"),
            (Op::Square, [a]) => format!("({a})**2"),
            (Op::Abs, [a]) => format!("Abs({a})"),
            (Op::Sin, [a]) => format!("sin({a})"),
            (Op::Cos, [a]) => format!("cos({a})"),
            (Op::Tanh, [a]) => format!("tanh({a})"),
            (Op::Exp, [a]) => format!("exp({a})"),
            (Op::Log, [a]) => format!("Piecewise((log(Abs({a})), Abs({a}) > 0.001), (0, True))"),
            (Op::Sqrt, [a]) => format!("sqrt(Abs({a}))"),
            // Leaves and wrong arities never reach here (programs are valid).
            (op, args) => format!("{}({})", op.name(), args.join(", ")),
        }
    }
    fn select(&self, cond: String, then: String, otherwise: String) -> String {
        format!("{then} if {cond} else {otherwise}")
    }
    fn arg(&self, arg: &Arg) -> String {
        match arg {
            Arg::Value(e) => expr(self, e),
            Arg::Array(name) => name.clone(),
            Arg::Part { array, start, len } => {
                let start = expr(self, start);
                format!("{array}[{start}:{start} + {}]", expr(self, len))
            }
        }
    }
    fn comment(&self, text: &str) -> String {
        format!("# {}\n", one_line(text))
    }
    fn prelude(&self) -> &'static str {
        if self.symbolic { "" } else { "import math\n\n" }
    }
    fn helpers(&self) -> &'static str {
        if self.symbolic { "" } else { PYTHON_HELPERS }
    }
    fn table(&self, t: &Table) -> String {
        format!(
            "{}{} = [\n{}\n]\n",
            self.comment(&t.doc),
            t.name,
            table_rows(self, t, "    ")
        )
    }
    fn function(&self, f: &Function) -> String {
        let params: Vec<&str> = f.params.iter().map(|p| p.name.as_str()).collect();
        let mut text = format!(
            "def {}({}):\n    \"\"\"{}\"\"\"\n",
            f.name,
            params.join(", "),
            one_line(&f.doc)
                .replace('\\', "\\\\")
                .replace("\"\"\"", "'''")
        );
        if let Output::Array(len) = f.output {
            text += &format!("    out = [0.0] * {len}\n");
        }
        text += &block(self, &f.body, 1, f);
        if let Output::Array(_) = f.output {
            text += "    return out\n";
        }
        text + "\n"
    }
    fn stmt(&self, s: &Stmt, indent: usize, f: &Function) -> String {
        let at = pad(indent);
        let body = |b: &[Stmt]| {
            if b.is_empty() {
                format!("{at}    pass\n")
            } else {
                block(self, b, indent + 1, f)
            }
        };
        match s {
            Stmt::Let { name, value, .. } => format!("{at}{name} = {}\n", expr(self, value)),
            Stmt::Local { name, len, init } if init.is_empty() => {
                format!("{at}{name} = [0.0] * {len}\n")
            }
            Stmt::Local { name, init, .. } => {
                let values: Vec<String> = init.iter().map(|e| expr(self, e)).collect();
                format!("{at}{name} = [{}]\n", values.join(", "))
            }
            Stmt::Set { target, value } => {
                format!("{at}{} = {}\n", expr(self, target), expr(self, value))
            }
            Stmt::Fill {
                function,
                args,
                into,
            } => {
                let args: Vec<String> = args.iter().map(|a| self.arg(a)).collect();
                format!("{at}{into}[:] = {function}({})\n", args.join(", "))
            }
            Stmt::Copy { from, to } => format!("{at}{to}[:] = {from}\n"),
            Stmt::For {
                var,
                from,
                to,
                body: b,
            } => {
                let range = match from {
                    Expr::Int(0) => expr(self, to),
                    _ => format!("{}, {}", expr(self, from), expr(self, to)),
                };
                format!("{at}for {var} in range({range}):\n{}", body(b))
            }
            Stmt::If {
                cond,
                then,
                otherwise,
            } => {
                let mut text = format!("{at}if {}:\n{}", expr(self, cond), body(then));
                if !otherwise.is_empty() {
                    text += &format!("{at}else:\n{}", body(otherwise));
                }
                text
            }
            Stmt::Return(Some(value)) => format!("{at}return {}\n", expr(self, value)),
            Stmt::Return(None) => match f.output {
                Output::Array(_) => format!("{at}return out\n"),
                Output::Real => format!("{at}return\n"),
            },
            Stmt::Comment(text) => format!("{at}{}", self.comment(text)),
        }
    }
}

const PYTHON_HELPERS: &str = r#"# The VM's operations (gpcal crates/vm/src/op.rs): total on finite inputs.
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
