//! The nominal chain in exported code: its tables, the frame product and
//! joint motion, the points along the chain at joints `q`, and from them the
//! gravity torques and the tool point's position Jacobian, computed as
//! `MassModel::gravity_torques` and `Robot::jacobian` compute them.
//!
//! Frames are 3x4 row-major `[R | t]`, 12 reals.

use glam::DAffine3;
use gpcal_kinematics::JointKind;
use gpcal_vm::export::ir::build::*;
use gpcal_vm::export::ir::{
    Arg, BinOp, Expr, Function, Item, MathFn, Output, ParamKind, Stmt, Table, Ty,
};

use crate::features::Features;
use crate::gravity::GRAVITY;

pub const FRAME_MUL: &str = "gp_frame_mul";
pub const MOTION: &str = "gp_motion";
pub const CHAIN: &str = "gp_chain_points";
pub const TORQUES: &str = "gpcal_gravity_torques";
pub const JACOBIAN: &str = "gpcal_tool_jacobian";

/// `[R | t]` row-major, as the exported frame product reads it.
pub fn affine_values(t: &DAffine3) -> [f64; 12] {
    let m = t.matrix3;
    let p = t.translation;
    [
        m.x_axis.x, m.y_axis.x, m.z_axis.x, p.x, m.x_axis.y, m.y_axis.y, m.z_axis.y, p.y,
        m.x_axis.z, m.y_axis.z, m.z_axis.z, p.z,
    ]
}

fn table(name: &str, doc: &str, ty: Ty, values: Vec<f64>, row: usize) -> Item {
    Item::Table(Table {
        name: name.into(),
        doc: doc.into(),
        ty,
        values,
        row,
    })
}

fn function(
    name: &str,
    doc: &str,
    params: &[(&str, ParamKind)],
    len: usize,
    body: Vec<Stmt>,
) -> Function {
    Function {
        name: name.into(),
        doc: doc.into(),
        public: name.starts_with("gpcal_"),
        params: params.iter().map(|(n, k)| param(n, *k)).collect(),
        output: Output::Array(len),
        body,
    }
}

/// The identity frame.
pub fn identity() -> Vec<Expr> {
    affine_values(&DAffine3::IDENTITY).map(num).to_vec()
}

/// `t = t * frame` through the scratch frame `tmp`.
pub fn compose(frame: Arg) -> [Stmt; 2] {
    [
        fill(FRAME_MUL, vec![array("t"), frame], "tmp"),
        Stmt::Copy {
            from: "tmp".into(),
            to: "t".into(),
        },
    ]
}

/// Row `r` of frame `t` times the vector `v`, plus `w` times its translation.
fn row_times(r: Expr, v: [Expr; 3], translation: bool) -> Expr {
    let t = |c: usize| at("t", add(mul(int(4), r.clone()), int(c)));
    let [x, y, z] = v;
    let rotated = add(add(mul(t(0), x), mul(t(1), y)), mul(t(2), z));
    if translation {
        add(rotated, t(3))
    } else {
        rotated
    }
}

/// `row * width + col`, folded where `row` is a number (so generated
/// indices read `jp[6 + j]`, not `jp[1 * 6 + j]`).
pub fn offset(row: Expr, width: usize, col: Expr) -> Expr {
    match (row, col) {
        (Expr::Int(r), Expr::Int(c)) => int(r * width + c),
        (Expr::Int(0), col) => col,
        (Expr::Int(r), col) => add(int(r * width), col),
        (row, Expr::Int(0)) => mul(int(width), row),
        (row, col) => add(mul(int(width), row), col),
    }
}

/// Element `k` of a flat table row `row` of width `width`.
pub fn cell(name: &str, row: Expr, width: usize, k: usize) -> Expr {
    at(name, offset(row, width, int(k)))
}

/// The chain's tables, the frame product, the motion and the chain, torque
/// and Jacobian functions.
pub fn items(features: &Features) -> Vec<Item> {
    let robot = &features.robot;
    let n = robot.dof();
    let splits: Vec<_> = robot.joints.iter().map(|j| j.motion_split()).collect();
    let masses = &features.masses;
    let coms: Vec<f64> = (0..n)
        .flat_map(|i| masses.links.get(i).map_or([0.0; 3], |l| l.com_m))
        .collect();
    let weights: Vec<f64> = (0..=n)
        .map(|j| {
            let mass = match masses.links.get(j) {
                _ if j == n => masses.payload_kg,
                Some(l) => l.mass_kg,
                None => 0.0,
            };
            -GRAVITY * mass
        })
        .collect();
    vec![
        table(
            "GP_BEFORE",
            "Per joint: the fixed frame before its motion.",
            Ty::Real,
            splits.iter().flat_map(|s| affine_values(&s.0)).collect(),
            12,
        ),
        table(
            "GP_AFTER",
            "Per joint: the fixed frame after its motion.",
            Ty::Real,
            splits.iter().flat_map(|s| affine_values(&s.2)).collect(),
            12,
        ),
        table(
            "GP_AXIS",
            "Per joint: the unit axis it turns about or slides along.",
            Ty::Real,
            splits.iter().flat_map(|s| [s.1.x, s.1.y, s.1.z]).collect(),
            3,
        ),
        table(
            "GP_DIRECTION",
            "Per joint: the sign of its motion.",
            Ty::Real,
            robot.joints.iter().map(|j| j.direction).collect(),
            n,
        ),
        table(
            "GP_OFFSET",
            "Per joint: the offset added to its motion.",
            Ty::Real,
            robot.joints.iter().map(|j| j.offset).collect(),
            n,
        ),
        table(
            "GP_PRISMATIC",
            "Per joint: whether it slides.",
            Ty::Bool,
            robot
                .joints
                .iter()
                .map(|j| f64::from(u8::from(j.kind == JointKind::Prismatic)))
                .collect(),
            n,
        ),
        table(
            "GP_TOOL",
            "The tool frame on the flange.",
            Ty::Real,
            affine_values(&robot.tool).to_vec(),
            12,
        ),
        table(
            "GP_COM",
            "Per link: its centre of mass in the link's frame (m).",
            Ty::Real,
            coms,
            3,
        ),
        table(
            "GP_WEIGHT",
            "Per link, then the payload: weight along the base's z (N).",
            Ty::Real,
            weights,
            n + 1,
        ),
        Item::Function(frame_mul()),
        Item::Function(motion()),
        Item::Function(chain(n)),
        Item::Function(torques(n)),
        Item::Function(jacobian(n)),
    ]
}

fn frame_mul() -> Function {
    let a = |k: Expr| at("a", k);
    let b = |k: Expr| at("b", k);
    let (r, c) = (|| var("r"), || var("c"));
    let row = |k: usize| add(mul(int(4), r()), int(k));
    let value = add(
        add(
            add(mul(a(row(0)), b(c())), mul(a(row(1)), b(add(int(4), c())))),
            mul(a(row(2)), b(add(int(8), c()))),
        ),
        select(bin(BinOp::Eq, c(), int(3)), a(row(3)), num(0.0)),
    );
    let body = vec![for_in(
        "r",
        int(0),
        int(3),
        vec![for_in(
            "c",
            int(0),
            int(4),
            vec![set(at("out", add(mul(int(4), r()), c())), value)],
        )],
    )];
    function(
        FRAME_MUL,
        "out = a * b for frames [R | t].",
        &[("a", ParamKind::Array), ("b", ParamKind::Array)],
        12,
        body,
    )
}

fn motion() -> Function {
    let (ux, uy, uz, v) = (|| var("ux"), || var("uy"), || var("uz"), || var("v"));
    let sets = |values: Vec<Expr>| -> Vec<Stmt> {
        values
            .into_iter()
            .enumerate()
            .map(|(k, e)| set(at("out", int(k)), e))
            .collect()
    };
    let slide = sets(vec![
        num(1.0),
        num(0.0),
        num(0.0),
        mul(ux(), v()),
        num(0.0),
        num(1.0),
        num(0.0),
        mul(uy(), v()),
        num(0.0),
        num(0.0),
        num(1.0),
        mul(uz(), v()),
    ]);
    let (s, c, w) = (|| var("s"), || var("c"), || var("w"));
    let prod = |a: Expr, b: Expr| mul(mul(a, b), w());
    let mut turn = vec![
        real("s", math(MathFn::Sin, v())),
        real("c", math(MathFn::Cos, v())),
        real("w", sub(num(1.0), c())),
    ];
    turn.extend(sets(vec![
        add(c(), prod(ux(), ux())),
        sub(prod(ux(), uy()), mul(uz(), s())),
        add(prod(ux(), uz()), mul(uy(), s())),
        num(0.0),
        add(prod(uy(), ux()), mul(uz(), s())),
        add(c(), prod(uy(), uy())),
        sub(prod(uy(), uz()), mul(ux(), s())),
        num(0.0),
        sub(prod(uz(), ux()), mul(uy(), s())),
        add(prod(uz(), uy()), mul(ux(), s())),
        add(c(), prod(uz(), uz())),
        num(0.0),
    ]));
    let body = vec![Stmt::If {
        cond: var("prismatic"),
        then: slide,
        otherwise: turn,
    }];
    function(
        MOTION,
        "Rotation about (or, when prismatic, translation along) the unit axis u by v.",
        &[
            ("ux", ParamKind::Real),
            ("uy", ParamKind::Real),
            ("uz", ParamKind::Real),
            ("v", ParamKind::Real),
            ("prismatic", ParamKind::Bool),
        ],
        12,
        body,
    )
}

/// Joint `i`'s motion frame into `m`, with `offset` its motion offset.
pub fn joint_motion(i: Expr, offset: Expr) -> Stmt {
    let axis = |k| cell("GP_AXIS", i.clone(), 3, k);
    let value = add(
        mul(at("GP_DIRECTION", i.clone()), at("q", i.clone())),
        offset,
    );
    fill(
        MOTION,
        vec![
            Arg::Value(axis(0)),
            Arg::Value(axis(1)),
            Arg::Value(axis(2)),
            Arg::Value(value),
            Arg::Value(at("GP_PRISMATIC", i)),
        ],
        "m",
    )
}

/// Where the chain is at joints q: per joint its axis point (3n) and axis
/// direction (3n), per link its centre of mass and last the tool point (3(n+1)).
fn chain(n: usize) -> Function {
    let i = || var("i");
    let r = || var("r");
    let axis = |k| cell("GP_AXIS", i(), 3, k);
    let com = |k| cell("GP_COM", i(), 3, k);
    let mut joint = Vec::new();
    joint.extend(compose(part("GP_BEFORE", mul(int(12), i()), int(12))));
    joint.push(for_in(
        "r",
        int(0),
        int(3),
        vec![
            set(
                at("out", add(mul(int(3), i()), r())),
                at("t", add(mul(int(4), r()), int(3))),
            ),
            set(
                at("out", add(add(int(3 * n), mul(int(3), i())), r())),
                row_times(r(), [axis(0), axis(1), axis(2)], false),
            ),
        ],
    ));
    joint.push(joint_motion(i(), at("GP_OFFSET", i())));
    joint.extend(compose(array("m")));
    joint.extend(compose(part("GP_AFTER", mul(int(12), i()), int(12))));
    joint.push(for_in(
        "r",
        int(0),
        int(3),
        vec![set(
            at("out", add(add(int(6 * n), mul(int(3), i())), r())),
            row_times(r(), [com(0), com(1), com(2)], true),
        )],
    ));
    let mut body = vec![
        local_init("t", identity()),
        local("tmp", 12),
        local("m", 12),
    ];
    body.push(for_in("i", int(0), int(n), joint));
    body.extend(compose(array("GP_TOOL")));
    body.push(for_in(
        "r",
        int(0),
        int(3),
        vec![set(
            at("out", add(int(9 * n), r())),
            at("t", add(mul(int(4), r()), int(3))),
        )],
    ));
    function(
        CHAIN,
        "Axis points, axis directions, centres of mass and the tool point at joints q (robot base frame).",
        &[("q", ParamKind::Array)],
        9 * n + 3,
        body,
    )
}

/// Gravity torque on each joint: the weights of every link beyond it, about
/// its axis (force along it when prismatic).
fn torques(n: usize) -> Function {
    let (i, j) = (|| var("i"), || var("j"));
    let p = |k: Expr| at("p", k);
    let axis_p = |a: usize| p(add(mul(int(3), i()), int(a)));
    let axis_z = |a: usize| p(add(add(int(3 * n), mul(int(3), i())), int(a)));
    let com = |a: usize| p(add(add(int(6 * n), mul(int(3), j())), int(a)));
    let weight = || at("GP_WEIGHT", j());
    // (d x w) . z with w = (0, 0, weight).
    let turning = sub(
        mul(mul(var("dy"), weight()), axis_z(0)),
        mul(mul(var("dx"), weight()), axis_z(1)),
    );
    let term = select(at("GP_PRISMATIC", i()), mul(weight(), axis_z(2)), turning);
    let inner = vec![
        real("dx", sub(com(0), axis_p(0))),
        real("dy", sub(com(1), axis_p(1))),
        set(var("total"), add(var("total"), term)),
    ];
    let body = vec![
        local("p", 9 * n + 3),
        fill(CHAIN, vec![array("q")], "p"),
        for_in(
            "i",
            int(0),
            int(n),
            vec![
                Stmt::Let {
                    name: "total".into(),
                    ty: Ty::Real,
                    value: num(0.0),
                    mutable: true,
                },
                for_in("j", i(), int(n + 1), inner),
                set(at("out", i()), mul(var("total"), at("GP_DIRECTION", i()))),
            ],
        ),
    ];
    function(
        TORQUES,
        "Gravity torque on each joint (N m; N for prismatic), gravity along the base's -z.",
        &[("q", ParamKind::Array)],
        n,
        body,
    )
}

fn jacobian(n: usize) -> Function {
    let j = || var("j");
    let p = |k: Expr| at("p", k);
    let z = |a: usize| p(add(add(int(3 * n), mul(int(3), j())), int(a)));
    let d = |a: usize| sub(p(int(9 * n + a)), p(add(mul(int(3), j()), int(a))));
    let (dx, dy, dz) = (|| var("dx"), || var("dy"), || var("dz"));
    let cross = [
        sub(mul(z(1), dz()), mul(z(2), dy())),
        sub(mul(z(2), dx()), mul(z(0), dz())),
        sub(mul(z(0), dy()), mul(z(1), dx())),
    ];
    let mut column = vec![real("dx", d(0)), real("dy", d(1)), real("dz", d(2))];
    for (a, c) in cross.into_iter().enumerate() {
        column.push(set(
            at("out", add(int(a * n), j())),
            mul(
                select(at("GP_PRISMATIC", j()), z(a), c),
                at("GP_DIRECTION", j()),
            ),
        ));
    }
    let body = vec![
        local("p", 9 * n + 3),
        fill(CHAIN, vec![array("q")], "p"),
        for_in("j", int(0), int(n), column),
    ];
    function(
        JACOBIAN,
        "Position Jacobian of the tool point (row-major 3 x n), robot base frame.",
        &[("q", ParamKind::Array)],
        3 * n,
        body,
    )
}
