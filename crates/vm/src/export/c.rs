//! C99: `double` everywhere, arrays as pointers, helpers as `static inline`.

use super::Language;
use super::emitter::{Emitter, block, braced_stmt, expr, one_line, pad, table_rows};
use super::ir::{Arg, Function, MathFn, Output, ParamKind, Stmt, Table, Ty};
use crate::op::Op;

pub struct C;

fn ty(t: Ty) -> &'static str {
    match t {
        Ty::Real => "double",
        Ty::Index | Ty::Bool => "int",
    }
}

impl Emitter for C {
    fn language(&self) -> Language {
        Language::C
    }
    fn boolean(&self, v: bool) -> String {
        if v { "1" } else { "0" }.into()
    }
    fn math(&self, f: MathFn, a: String) -> String {
        let name = if f == MathFn::Abs { "fabs" } else { f.name() };
        format!("{name}({a})")
    }
    fn op(&self, op: Op, args: &[String]) -> String {
        format!("gp_{}({})", op.name(), args.join(", "))
    }
    fn select(&self, cond: String, then: String, otherwise: String) -> String {
        format!("{cond} ? {then} : {otherwise}")
    }
    fn arg(&self, arg: &Arg) -> String {
        match arg {
            Arg::Value(e) => expr(self, e),
            Arg::Array(name) => name.clone(),
            Arg::Part { array, start, .. } => format!("&{array}[{}]", expr(self, start)),
        }
    }
    fn comment(&self, text: &str) -> String {
        format!("/* {} */\n", one_line(text).replace("*/", "* /"))
    }
    fn prelude(&self) -> &'static str {
        "#include <float.h>\n#include <math.h>\n#include <string.h>\n\n"
    }
    fn helpers(&self) -> &'static str {
        C_HELPERS
    }
    fn table(&self, t: &Table) -> String {
        format!(
            "{}static const {} {}[{}] = {{\n{}\n}};\n",
            self.comment(&t.doc),
            ty(t.ty),
            t.name,
            t.values.len(),
            table_rows(self, t, "    ")
        )
    }
    fn function(&self, f: &Function) -> String {
        let mut params: Vec<String> = f
            .params
            .iter()
            .map(|p| match p.kind {
                ParamKind::Array => format!("const double *{}", p.name),
                ParamKind::Real => format!("double {}", p.name),
                ParamKind::Index | ParamKind::Bool => format!("int {}", p.name),
            })
            .collect();
        let returns = match f.output {
            Output::Real => "double",
            Output::Array(_) => {
                params.push("double *out".into());
                "void"
            }
        };
        // Helpers are `static inline`: no warning when a file leaves one unused.
        let storage = if f.public { "" } else { "static inline " };
        let unused: Vec<String> = f
            .params
            .iter()
            .map(|p| format!("(void){};", p.name))
            .collect();
        let unused = if unused.is_empty() {
            String::new()
        } else {
            format!("    {}\n", unused.join(" "))
        };
        format!(
            "{}{storage}{returns} {}({}) {{\n{unused}{}}}\n",
            self.comment(&f.doc),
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
            } => {
                let constness = if *mutable { "" } else { "const " };
                format!(
                    "{at}{constness}{} {name} = {};\n",
                    ty(*t),
                    expr(self, value)
                )
            }
            Stmt::Local { name, len, init } if init.is_empty() => {
                format!("{at}double {name}[{len}] = {{0}};\n")
            }
            Stmt::Local { name, len, init } => {
                let values: Vec<String> = init.iter().map(|e| expr(self, e)).collect();
                format!("{at}double {name}[{len}] = {{{}}};\n", values.join(", "))
            }
            Stmt::Fill {
                function,
                args,
                into,
            } => {
                let mut args: Vec<String> = args.iter().map(|a| self.arg(a)).collect();
                args.push(into.clone());
                format!("{at}{function}({});\n", args.join(", "))
            }
            Stmt::Copy { from, to } => {
                format!("{at}memcpy({to}, {from}, sizeof {from});\n")
            }
            _ => braced_stmt(
                self,
                s,
                indent,
                f,
                |var, from, to| format!("for (int {var} = {from}; {var} < {to}; {var}++)"),
                |cond| format!("if ({cond})"),
            ),
        }
    }
}

const C_HELPERS: &str = r#"/* The VM's operations (gpcal crates/vm/src/op.rs): total on finite inputs. */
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
