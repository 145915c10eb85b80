//! Exported geometric sensitivities (`crate::sensitivity`): each parameter's
//! changed link at `+STEP` and `-STEP` as tables, and
//! `gpcal_sensitivities(q, out)`, which fills `out[j * K + k]` with joint
//! `j`'s share of undoing a unit error of parameter `k`, as gpcal computes it.
//!
//! Walks the chain tables of [`kinematics`](super::kinematics), so it is
//! written after them.

use gpcal_vm::export::ir::build::*;
use gpcal_vm::export::ir::{
    Arg, BinOp, Expr, Function, Item, MathFn, Output, ParamKind, Stmt, Table, Ty,
};

use super::kinematics::{JACOBIAN, affine_values, compose, identity, joint_motion, offset};
use crate::features::Features;
use crate::sensitivity::{STEP, Sensitivities};

const TIP: &str = "gp_sens_tip";

fn table(name: &str, doc: String, ty: Ty, values: Vec<f64>, row: usize) -> Item {
    Item::Table(Table {
        name: name.into(),
        doc,
        ty,
        values,
        row,
    })
}

/// The perturbation tables and the two functions (none without sensitivities).
pub fn items(features: &Features) -> Vec<Item> {
    let Some(sensitivities) = &features.sensitivities else {
        return Vec::new();
    };
    let n = features.dof;
    let mut link = Vec::new();
    let (mut before, mut after, mut offset) = (Vec::new(), Vec::new(), Vec::new());
    for (changed, sides) in sensitivities.perturbations() {
        link.push(changed.unwrap_or(n) as f64);
        for (b, a, o) in sides {
            before.extend(affine_values(&b));
            after.extend(affine_values(&a));
            offset.push(o);
        }
    }
    let side_doc =
        |what: &str| format!("Per parameter, at +{STEP:?} then -{STEP:?}: its link's {what}.");
    vec![
        table(
            "GP_SENS_LINK",
            format!("Per geometric parameter: the link it changes ({n}: the tool)."),
            Ty::Index,
            link,
            16,
        ),
        table(
            "GP_SENS_BEFORE",
            side_doc("frame before the motion (the tool frame for the tool)"),
            Ty::Real,
            before,
            12,
        ),
        table(
            "GP_SENS_AFTER",
            side_doc("frame after the motion"),
            Ty::Real,
            after,
            12,
        ),
        table(
            "GP_SENS_OFFSET",
            side_doc("motion offset"),
            Ty::Real,
            offset,
            2,
        ),
        Item::Function(tip(n)),
        Item::Function(sensitivities_function(n, sensitivities)),
    ]
}

/// Table row `(2 p + side)` of 12 values.
fn side_frame(name: &str) -> Arg {
    let row = add(mul(int(2), var("p")), var("side"));
    part(name, mul(int(12), row), int(12))
}

/// The tool point with parameter p's link at `side` (0: +step, 1: -step).
fn tip(n: usize) -> Function {
    let i = || var("i");
    let alt = || var("alt");
    let either = |alt_frame: &str, frame: &str| Stmt::If {
        cond: alt(),
        then: compose(side_frame(alt_frame)).to_vec(),
        otherwise: compose(part(frame, mul(int(12), i()), int(12))).to_vec(),
    };
    let side_offset = at("GP_SENS_OFFSET", add(mul(int(2), var("p")), var("side")));
    let joint = vec![
        Stmt::Let {
            name: "alt".into(),
            ty: Ty::Bool,
            value: bin(BinOp::Eq, i(), var("link")),
            mutable: false,
        },
        either("GP_SENS_BEFORE", "GP_BEFORE"),
        joint_motion(i(), select(alt(), side_offset, at("GP_OFFSET", i()))),
        compose(array("m"))[0].clone(),
        compose(array("m"))[1].clone(),
        either("GP_SENS_AFTER", "GP_AFTER"),
    ];
    let mut body = vec![
        local_init("t", identity()),
        local("tmp", 12),
        local("m", 12),
        index("link", at("GP_SENS_LINK", var("p"))),
        for_in("i", int(0), int(n), joint),
    ];
    body.push(Stmt::If {
        cond: bin(BinOp::Eq, var("link"), int(n)),
        then: compose(side_frame("GP_SENS_BEFORE")).to_vec(),
        otherwise: compose(array("GP_TOOL")).to_vec(),
    });
    for (k, c) in [3, 7, 11].into_iter().enumerate() {
        body.push(set(at("out", int(k)), at("t", int(c))));
    }
    Function {
        name: TIP.into(),
        doc: "Tool point with parameter p's link at side (0: +step, 1: -step).".into(),
        public: false,
        params: vec![
            param("q", ParamKind::Array),
            param("p", ParamKind::Index),
            param("side", ParamKind::Index),
        ],
        output: Output::Array(3),
        body,
    }
}

fn sensitivities_function(n: usize, sensitivities: &Sensitivities) -> Function {
    let k = sensitivities.len();
    let mut body = inverse_normal_matrix(n, k);
    body.push(local("plus", 3));
    body.push(local("minus", 3));
    body.push(for_in("p", int(0), int(k), shares(n, k)));
    Function {
        name: "gpcal_sensitivities".into(),
        doc: format!(
            "out[j * {k} + p]: joint j's share of undoing a unit error of parameter p (zeros near a singularity)."
        ),
        public: true,
        params: vec![param("q", ParamKind::Array)],
        output: Output::Array(n * k),
        body,
    }
}

/// `inv = (Jp Jp^T)^-1` at q, or `out` all zeros and return when singular.
fn inverse_normal_matrix(n: usize, k: usize) -> Vec<Stmt> {
    let (r, c, j) = (|| var("r"), || var("c"), || var("j"));
    let jp = |row: Expr, col: Expr| at("jp", offset(row, n, col));
    let a = |row: usize, col: usize| at("a", int(3 * row + col));
    let cell = |name: &str, row: Expr, col: Expr| at(name, offset(row, 3, col));
    // Cofactor entries of a 3x3: indices (r + s) % 3.
    let shifted = |v: Expr, s: usize| bin(BinOp::Rem, add(v, int(s)), int(3));
    let a_at = |row: Expr, col: Expr| cell("a", row, col);
    // a00 (a11 a22 - a12 a21) - a01 (a10 a22 - a12 a20) + a02 (a10 a21 - a11 a20)
    let det = add(
        sub(
            mul(a(0, 0), sub(mul(a(1, 1), a(2, 2)), mul(a(1, 2), a(2, 1)))),
            mul(a(0, 1), sub(mul(a(1, 0), a(2, 2)), mul(a(1, 2), a(2, 0)))),
        ),
        mul(a(0, 2), sub(mul(a(1, 0), a(2, 1)), mul(a(1, 1), a(2, 0)))),
    );
    let cofactor = div(
        sub(
            mul(
                a_at(shifted(c(), 1), shifted(r(), 1)),
                a_at(shifted(c(), 2), shifted(r(), 2)),
            ),
            mul(
                a_at(shifted(c(), 1), shifted(r(), 2)),
                a_at(shifted(c(), 2), shifted(r(), 1)),
            ),
        ),
        var("det"),
    );
    let per_cell =
        |body: Vec<Stmt>| for_in("r", int(0), int(3), vec![for_in("c", int(0), int(3), body)]);
    let accumulate = set(
        a_at(r(), c()),
        add(a_at(r(), c()), mul(jp(r(), j()), jp(c(), j()))),
    );
    let singular = Expr::Not(Box::new(bin(
        BinOp::Gt,
        math(MathFn::Abs, var("det")),
        num(1e-18),
    )));
    vec![
        local("jp", 3 * n),
        fill(JACOBIAN, vec![array("q")], "jp"),
        local("a", 9),
        per_cell(vec![for_in("j", int(0), int(n), vec![accumulate])]),
        real("det", det),
        for_in(
            "i",
            int(0),
            int(n * k),
            vec![set(at("out", var("i")), num(0.0))],
        ),
        Stmt::If {
            cond: singular,
            then: vec![Stmt::Return(None)],
            otherwise: Vec::new(),
        },
        local("inv", 9),
        per_cell(vec![set(cell("inv", r(), c()), cofactor)]),
    ]
}

/// For parameter p: its tool-point change by central differences, through
/// `inv`, onto every joint.
fn shares(n: usize, k: usize) -> Vec<Stmt> {
    let tip_at = |side: usize, into: &str| {
        fill(
            TIP,
            vec![array("q"), Arg::Value(var("p")), Arg::Value(int(side))],
            into,
        )
    };
    let mut body = vec![tip_at(0, "plus"), tip_at(1, "minus")];
    let scale = 0.5 / STEP;
    for row in 0..3 {
        let d = mul(sub(at("plus", int(row)), at("minus", int(row))), num(scale));
        body.push(real(&format!("d{row}"), d));
    }
    for row in 0..3 {
        let y = sum((0..3).map(|col| mul(at("inv", int(3 * row + col)), var(&format!("d{col}")))));
        body.push(real(&format!("y{row}"), y));
    }
    let j = || var("j");
    let share =
        sum((0..3).map(|row| mul(at("jp", offset(int(row), n, j())), var(&format!("y{row}")))));
    body.push(for_in(
        "j",
        int(0),
        int(n),
        vec![set(at("out", add(mul(j(), int(k)), var("p"))), share)],
    ));
    body
}
