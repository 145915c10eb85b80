//! The code generator's intermediate form: a few statement and expression
//! kinds, enough for straight-line kinematics, loops over small arrays and
//! the VM's programs, printed per language by an [`Emitter`](super::Emitter).
//!
//! One calling convention for every language: a function reads arrays and
//! scalars and either returns one real ([`Output::Real`]) or fills an array
//! `out` ([`Output::Array`]: C and Rust take it as the last parameter,
//! Python returns it).

use crate::op::Op;

/// A scalar's type (locals, parameters and table elements).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Real,
    /// An array index or count (`int` in C, `usize` in Rust).
    Index,
    Bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    /// Remainder of indices.
    Rem,
    Lt,
    Gt,
    Eq,
    And,
    Or,
}

impl BinOp {
    /// Binding strength: higher binds tighter (the same order in C, Rust and Python).
    pub fn precedence(self) -> u8 {
        match self {
            BinOp::Or => 1,
            BinOp::And => 2,
            BinOp::Lt | BinOp::Gt | BinOp::Eq => 3,
            BinOp::Add | BinOp::Sub => 4,
            BinOp::Mul | BinOp::Div | BinOp::Rem => 5,
        }
    }
}

/// Math library functions on reals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MathFn {
    Sin,
    Cos,
    Sqrt,
    Abs,
}

impl MathFn {
    /// The name most languages give it (C spells `abs` of a double `fabs`).
    pub fn name(self) -> &'static str {
        match self {
            MathFn::Sin => "sin",
            MathFn::Cos => "cos",
            MathFn::Sqrt => "sqrt",
            MathFn::Abs => "abs",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Num(f64),
    Int(usize),
    Bool(bool),
    Var(String),
    /// `array[index]`.
    At(String, Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Neg(Box<Expr>),
    Not(Box<Expr>),
    Math(MathFn, Box<Expr>),
    /// A VM operation on its operands, with the VM's protected semantics.
    Op(Op, Vec<Expr>),
    /// A function with [`Output::Real`].
    Call(String, Vec<Arg>),
    /// `if cond { then } else { otherwise }` as an expression.
    Select(Box<Expr>, Box<Expr>, Box<Expr>),
}

/// An argument of a call.
#[derive(Clone, Debug, PartialEq)]
pub enum Arg {
    Value(Expr),
    /// A whole array (a local, a parameter or a table), read only.
    Array(String),
    /// `len` elements of an array from `start`, read only.
    Part {
        array: String,
        start: Expr,
        len: Expr,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// A scalar local.
    Let {
        name: String,
        ty: Ty,
        value: Expr,
        mutable: bool,
    },
    /// A local array of reals: `init`, or `len` zeros when `init` is empty.
    Local {
        name: String,
        len: usize,
        init: Vec<Expr>,
    },
    /// `target = value`; `target` is a [`Expr::Var`] or [`Expr::At`].
    Set {
        target: Expr,
        value: Expr,
    },
    /// A function with [`Output::Array`] filling the local array `into`
    /// (which must not be one of the arguments).
    Fill {
        function: String,
        args: Vec<Arg>,
        into: String,
    },
    /// `to[..] = from[..]`: `from` a local array, `to` one of its length (or `out`).
    Copy {
        from: String,
        to: String,
    },
    /// `for var in from..to` over indices.
    For {
        var: String,
        from: Expr,
        to: Expr,
        body: Vec<Stmt>,
    },
    If {
        cond: Expr,
        then: Vec<Stmt>,
        otherwise: Vec<Stmt>,
    },
    /// Leave the function: with the value of a [`Output::Real`] function, or
    /// (`None`) with `out` as filled so far.
    Return(Option<Expr>),
    Comment(String),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// An array of reals, read only.
    Array,
    Real,
    Index,
    Bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: String,
    pub kind: ParamKind,
}

/// What a function gives back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    /// One real, from [`Stmt::Return`].
    Real,
    /// An array of this many reals named `out`, zeroed on entry.
    Array(usize),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Function {
    pub name: String,
    /// One line on what it computes.
    pub doc: String,
    /// Part of the file's interface (C: not `static`; Rust: `pub`).
    pub public: bool,
    pub params: Vec<Param>,
    pub output: Output,
    pub body: Vec<Stmt>,
}

/// A constant table, stored flat and printed `row` values to a line.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub name: String,
    pub doc: String,
    pub ty: Ty,
    pub values: Vec<f64>,
    pub row: usize,
}

/// One top-level piece of a generated file.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Comment(String),
    /// The VM's operations as helper functions (`gp_add`, ...).
    Helpers,
    Table(Table),
    Function(Function),
}

/// Building blocks, so builders read close to the code they produce.
pub mod build {
    use super::*;

    pub fn num(v: f64) -> Expr {
        Expr::Num(v)
    }
    pub fn int(v: usize) -> Expr {
        Expr::Int(v)
    }
    pub fn var(name: &str) -> Expr {
        Expr::Var(name.into())
    }
    pub fn at(array: &str, index: Expr) -> Expr {
        Expr::At(array.into(), Box::new(index))
    }
    pub fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
        Expr::Bin(op, Box::new(a), Box::new(b))
    }
    pub fn add(a: Expr, b: Expr) -> Expr {
        bin(BinOp::Add, a, b)
    }
    pub fn sub(a: Expr, b: Expr) -> Expr {
        bin(BinOp::Sub, a, b)
    }
    pub fn mul(a: Expr, b: Expr) -> Expr {
        bin(BinOp::Mul, a, b)
    }
    pub fn div(a: Expr, b: Expr) -> Expr {
        bin(BinOp::Div, a, b)
    }
    /// The sum of `terms` (0 when there are none).
    pub fn sum(terms: impl IntoIterator<Item = Expr>) -> Expr {
        terms.into_iter().reduce(add).unwrap_or(num(0.0))
    }
    pub fn math(f: MathFn, a: Expr) -> Expr {
        Expr::Math(f, Box::new(a))
    }
    pub fn select(cond: Expr, then: Expr, otherwise: Expr) -> Expr {
        Expr::Select(Box::new(cond), Box::new(then), Box::new(otherwise))
    }
    pub fn real(name: &str, value: Expr) -> Stmt {
        Stmt::Let {
            name: name.into(),
            ty: Ty::Real,
            value,
            mutable: false,
        }
    }
    pub fn index(name: &str, value: Expr) -> Stmt {
        Stmt::Let {
            name: name.into(),
            ty: Ty::Index,
            value,
            mutable: false,
        }
    }
    pub fn local(name: &str, len: usize) -> Stmt {
        Stmt::Local {
            name: name.into(),
            len,
            init: Vec::new(),
        }
    }
    pub fn local_init(name: &str, init: Vec<Expr>) -> Stmt {
        Stmt::Local {
            name: name.into(),
            len: init.len(),
            init,
        }
    }
    pub fn set(target: Expr, value: Expr) -> Stmt {
        Stmt::Set { target, value }
    }
    pub fn fill(function: &str, args: Vec<Arg>, into: &str) -> Stmt {
        Stmt::Fill {
            function: function.into(),
            args,
            into: into.into(),
        }
    }
    pub fn for_in(var: &str, from: Expr, to: Expr, body: Vec<Stmt>) -> Stmt {
        Stmt::For {
            var: var.into(),
            from,
            to,
            body,
        }
    }
    pub fn array(name: &str) -> Arg {
        Arg::Array(name.into())
    }
    pub fn part(array: &str, start: Expr, len: Expr) -> Arg {
        Arg::Part {
            array: array.into(),
            start,
            len,
        }
    }
    pub fn param(name: &str, kind: ParamKind) -> Param {
        Param {
            name: name.into(),
            kind,
        }
    }
}
