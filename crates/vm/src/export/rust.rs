//! Rust: `f64` and `usize`, arrays as slices, the VM's operations in `mod gp`.

use super::Language;
use super::emitter::{Emitter, block, braced_stmt, expr, one_line, pad, table_rows};
use super::ir::{Arg, Function, MathFn, Output, ParamKind, Stmt, Table, Ty};
use crate::op::Op;

pub struct Rust;

fn ty(t: Ty) -> &'static str {
    match t {
        Ty::Real => "f64",
        Ty::Index => "usize",
        Ty::Bool => "bool",
    }
}

impl Emitter for Rust {
    fn language(&self) -> Language {
        Language::Rust
    }
    fn boolean(&self, v: bool) -> String {
        v.to_string()
    }
    fn math(&self, f: MathFn, a: String) -> String {
        // Path calls, so a literal or negative operand needs no parentheses.
        format!("f64::{}({a})", f.name())
    }
    fn op(&self, op: Op, args: &[String]) -> String {
        format!("gp::{}({})", op.name(), args.join(", "))
    }
    fn select(&self, cond: String, then: String, otherwise: String) -> String {
        format!("if {cond} {{ {then} }} else {{ {otherwise} }}")
    }
    fn arg(&self, arg: &Arg) -> String {
        match arg {
            Arg::Value(e) => expr(self, e),
            Arg::Array(name) => format!("&{name}[..]"),
            Arg::Part { array, start, len } => {
                let start = expr(self, start);
                format!("&{array}[{start}..{start} + {}]", expr(self, len))
            }
        }
    }
    fn comment(&self, text: &str) -> String {
        format!("// {}\n", one_line(text))
    }
    fn prelude(&self) -> &'static str {
        ""
    }
    fn helpers(&self) -> &'static str {
        RUST_HELPERS
    }
    fn table(&self, t: &Table) -> String {
        format!(
            "/// {}\n#[allow(dead_code)]\nconst {}: [{}; {}] = [\n{}\n];\n",
            one_line(&t.doc),
            t.name,
            ty(t.ty),
            t.values.len(),
            table_rows(self, t, "    ")
        )
    }
    fn function(&self, f: &Function) -> String {
        let mut params: Vec<String> = f
            .params
            .iter()
            .map(|p| {
                let t = match p.kind {
                    ParamKind::Array => "&[f64]",
                    ParamKind::Real => "f64",
                    ParamKind::Index => "usize",
                    ParamKind::Bool => "bool",
                };
                format!("{}: {t}", p.name)
            })
            .collect();
        let returns = match f.output {
            Output::Real => " -> f64",
            Output::Array(_) => {
                params.push("out: &mut [f64]".into());
                ""
            }
        };
        format!(
            "/// {}\n#[allow(dead_code, unused_variables, unused_mut, unused_assignments, clippy::all)]\n{}fn {}({}){returns} {{\n{}}}\n",
            one_line(&f.doc),
            if f.public { "pub " } else { "" },
            f.name,
            params.join(", "),
            block(self, &f.body, 1, f)
        )
    }
    fn stmt(&self, s: &Stmt, indent: usize, f: &Function) -> String {
        let at = pad(indent);
        match s {
            Stmt::Let {
                name,
                ty: t,
                value,
                mutable,
            } => format!(
                "{at}let {}{name}: {} = {};\n",
                if *mutable { "mut " } else { "" },
                ty(*t),
                expr(self, value)
            ),
            Stmt::Local { name, len, init } if init.is_empty() => {
                format!("{at}let mut {name} = [0.0f64; {len}];\n")
            }
            Stmt::Local { name, len, init } => {
                let values: Vec<String> = init.iter().map(|e| expr(self, e)).collect();
                format!(
                    "{at}let mut {name}: [f64; {len}] = [{}];\n",
                    values.join(", ")
                )
            }
            Stmt::Fill {
                function,
                args,
                into,
            } => {
                let mut args: Vec<String> = args.iter().map(|a| self.arg(a)).collect();
                args.push(format!("&mut {into}[..]"));
                format!("{at}{function}({});\n", args.join(", "))
            }
            Stmt::Copy { from, to } => format!("{at}{to}.copy_from_slice(&{from});\n"),
            _ => braced_stmt(
                self,
                s,
                indent,
                f,
                |var, from, to| format!("for {var} in {from}..{to}"),
                |cond| format!("if {cond}"),
            ),
        }
    }
}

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
