//! The layer's own functions: `gpcal_features` (the shared program inputs at
//! joints `q` with the extra inputs) and `gpcal_correction` (every program on
//! them, clamped), calling the programs gpcal evolved.

use gpcal_vm::export::ir::build::*;
use gpcal_vm::export::ir::{Arg, BinOp, Expr, Function, MathFn, Output, ParamKind};

use super::kinematics::{JACOBIAN, TORQUES, offset};
use crate::features::Features;
use crate::model_file::CorrectionRecord;

pub const FEATURES: &str = "gpcal_features";
const SENSITIVITIES: &str = "gpcal_sensitivities";

/// The feature values in the order gpcal computes them (`Features::row`).
fn feature_values(features: &Features) -> Vec<Expr> {
    let spec = features.spec;
    let n = features.dof;
    let q = |i: usize| at("q", int(i));
    let mut values = Vec::new();
    if spec.joints {
        values.extend((0..n).map(q));
    }
    if spec.trig {
        for i in 0..n {
            values.push(math(MathFn::Sin, q(i)));
            values.push(math(MathFn::Cos, q(i)));
        }
    }
    if spec.torque {
        values.extend((0..n).map(|i| at("tau", int(i))));
    }
    if spec.deflection {
        for axis in 0..3 {
            values.extend((0..n).map(|j| mul(at("jp", int(axis * n + j)), at("tau", int(j)))));
        }
    }
    values.extend((0..features.extra_names.len()).map(|i| at("extra", int(i))));
    values
}

fn layer_params() -> Vec<gpcal_vm::export::ir::Param> {
    vec![
        param("q", ParamKind::Array),
        param("extra", ParamKind::Array),
    ]
}

pub fn features_function(features: &Features) -> Function {
    let spec = features.spec;
    let n = features.dof;
    let mut body = Vec::new();
    if spec.torque || spec.deflection {
        body.push(local("tau", n));
        body.push(fill(TORQUES, vec![array("q")], "tau"));
    }
    if spec.deflection {
        body.push(local("jp", 3 * n));
        body.push(fill(JACOBIAN, vec![array("q")], "jp"));
    }
    let values = feature_values(features);
    let width = values.len();
    body.extend(
        values
            .into_iter()
            .enumerate()
            .map(|(k, v)| set(at("out", int(k)), v)),
    );
    Function {
        name: FEATURES.into(),
        doc: "The inputs every program shares, at joints q with the extra inputs.".into(),
        public: true,
        params: layer_params(),
        output: Output::Array(width),
        body,
    }
}

/// `gpcal_correction`: every program on the shared features, each output's
/// program with its own `own` sensitivities after them (the last inputs).
pub fn correction_function(record: &CorrectionRecord, width: usize, own: usize) -> Function {
    let outputs = record.programs.len();
    let inputs = width + own;
    let mut body = Vec::new();
    if own == 0 {
        body.push(local("x", width.max(1)));
        body.push(fill(FEATURES, vec![array("q"), array("extra")], "x"));
    } else {
        body.push(local("shared", width.max(1)));
        body.push(fill(FEATURES, vec![array("q"), array("extra")], "shared"));
        body.push(local("s", own * outputs));
        body.push(fill(SENSITIVITIES, vec![array("q")], "s"));
        body.push(local("x", inputs));
        body.push(for_in(
            "i",
            int(0),
            int(width),
            vec![set(at("x", var("i")), at("shared", var("i")))],
        ));
    }
    for (k, p) in record.programs.iter().enumerate() {
        if own > 0 {
            // Output k's program reads output k's sensitivities after the shared inputs.
            body.push(for_in(
                "i",
                int(0),
                int(own),
                vec![set(
                    at("x", add(int(width), var("i"))),
                    at("s", offset(int(k), own, var("i"))),
                )],
            ));
        }
        let v = format!("v{k}");
        let name = format!("gpcal_{}", gpcal_vm::export::identifier(&p.output));
        let [lo, hi] = p.clamp;
        body.push(real(&v, Expr::Call(name, vec![Arg::Array("x".into())])));
        let clamped = select(
            bin(BinOp::Lt, var(&v), num(lo)),
            num(lo),
            select(bin(BinOp::Gt, var(&v), num(hi)), num(hi), var(&v)),
        );
        body.push(set(at("out", int(k)), clamped));
    }
    Function {
        name: "gpcal_correction".into(),
        doc: "Every output's correction at joints q with the extra inputs, clamped as gpcal clamps it.".into(),
        public: true,
        params: layer_params(),
        output: Output::Array(outputs),
        body,
    }
}
