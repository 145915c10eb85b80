//! A model's evolved layer as standalone source (C, Rust or Python, or its
//! formulas as SymPy), with no dependency on gpcal, for a robot controller
//! or an offline programming system: the programs, the features they read
//! (joint angles, sines and cosines, the nominal model's gravity torques,
//! extra inputs, geometric sensitivities) and the clamps.
//!
//! Inverse form: `gpcal_correction(q, extra, out)` gives per joint the
//! correction (rad) to add to the base model's IK output `q`. Forward form: it
//! gives the position error (m, robot base frame) to add to the base model's
//! FK at the commanded joints `q`.

use std::fmt::Write;

use gpcal_kinematics::JointKind;
use gpcal_vm::export::{Language, function, helpers, identifier};

use crate::error::CalibrateError;
use crate::features::Features;
use crate::gravity::GRAVITY;
use crate::model_file::CalibrationModel;

mod sensitivity;

/// Source text for the model's correction layer.
pub fn export(
    model: &CalibrationModel,
    language: Language,
    path: &str,
) -> Result<String, CalibrateError> {
    let Some(record) = &model.correction else {
        return Err(CalibrateError::Options(format!(
            "{path}: the {} model has no evolved layer to export (its calibrated robot is `gpcal robot show`-able from --robot-out)",
            model.method
        )));
    };
    let features = model.correction_features(record, path)?;
    let (spec, nominal) = (features.spec, &features.robot);
    let names = &record.inputs;
    let dof = nominal.dof();
    let mut programs = Vec::new();
    for p in &record.programs {
        let program =
            gpcal_vm::encoding::program_from_hex(&p.bytecode_hex, names.len()).map_err(|e| {
                CalibrateError::BadFile {
                    path: path.into(),
                    message: format!("{}: bytecode_hex: {e}", p.output),
                }
            })?;
        programs.push((p, program));
    }
    let own = features.sensitivities.as_ref().map_or(0, |s| s.len());
    if language == Language::Sympy {
        let out = sympy_layer(model, record, &programs, own);
        refuse_non_finite(&out, path)?;
        return Ok(out);
    }
    let mut out = String::new();
    // Names come from users' files: on one line, and never closing a C comment.
    let comment = |text: &str| {
        let text = text.replace(['\n', '\r'], " ");
        match language {
            Language::C => format!("/* {} */\n", text.replace("*/", "* /")),
            Language::Rust => format!("// {text}\n"),
            _ => format!("# {text}\n"),
        }
    };
    out += &comment(&format!(
        "gpcal {} correction layer ({} form) for {}; written by `gpcal export`.",
        model.method, record.form, nominal.name
    ));
    out += &comment(&match record.form.as_str() {
        "inverse" => format!("gpcal_correction(q, extra, out): out[j] (rad) is added to the base model's IK joint j (q: those IK joints, {dof} values)."),
        _ => "gpcal_correction(q, extra, out): out = position error (m, robot base frame) added to the base model's FK at commanded joints q.".into(),
    });
    out += &comment(&format!(
        "Extra inputs, in order: [{}]. Program inputs x: [{}].",
        record.extra_names.join(", "),
        names.join(", ")
    ));
    out += helpers(language);
    out.push('\n');
    if spec.torque || spec.deflection || features.per_joint() {
        out += &torque_code(&features, language);
    }
    out += &sensitivity::sensitivity_code(&features, language);
    out += &features_code(&features, language);
    for (p, program) in &programs {
        let name = format!("gpcal_{}", identifier(&p.output));
        out += &function(program, names, language, &name, (p.slope, p.intercept));
        out.push('\n');
    }
    out += &correction_code(record, language, names.len(), own);
    refuse_non_finite(&out, path)?;
    Ok(out)
}

/// The layer as SymPy: one assignment per output, its right-hand side an
/// expression `sympy.sympify` reads, over the program inputs (the features
/// gpcal computes; no feature code), clamped as gpcal clamps it.
fn sympy_layer(
    model: &CalibrationModel,
    record: &crate::model_file::CorrectionRecord,
    programs: &[(&crate::model_file::ProgramRecord, gpcal_vm::Program)],
    own: usize,
) -> String {
    let names = &record.inputs;
    let line = |text: String| format!("# {}\n", text.replace(['\n', '\r'], " "));
    let mut out = line(format!(
        "gpcal {} correction layer ({} form); written by `gpcal export --lang sympy`.",
        model.method, record.form
    ));
    out += &line(format!(
        "One expression per output over the program inputs [{}]{}.",
        names.join(", "),
        if own > 0 {
            format!("; for output k the last {own} are output k's own sensitivities")
        } else {
            String::new()
        }
    ));
    for (p, program) in programs {
        let [lo, hi] = p.clamp;
        let body = function(program, names, Language::Sympy, "", (p.slope, p.intercept));
        out += &format!(
            "correction_{} = Min(Max({body}, {lo:?}), {hi:?})\n",
            identifier(&p.output)
        );
    }
    out
}

/// Source holding a `NaN` or an infinity would not compute (or compile): the
/// model's numbers overflowed somewhere on the way, so say so instead.
fn refuse_non_finite(source: &str, path: &str) -> Result<(), CalibrateError> {
    let word = |w: &str| {
        source.match_indices(w).any(|(i, _)| {
            let before = source[..i].chars().next_back();
            let after = source[i + w.len()..].chars().next();
            let part = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
            !part(before) && !part(after)
        })
    };
    if word("NaN") || word("inf") {
        return Err(CalibrateError::BadFile {
            path: path.into(),
            message: "the exported code would hold a number that is not finite: the model's values overflow".into(),
        });
    }
    Ok(())
}

/// `gpcal_correction`: every program on the shared features, each joint's
/// program with its own `own` sensitivities appended (the last inputs).
fn correction_code(
    record: &crate::model_file::CorrectionRecord,
    language: Language,
    inputs: usize,
    own: usize,
) -> String {
    let shared = inputs - own;
    let mut s = String::new();
    let clamp = |k: usize, call: String| {
        let [lo, hi] = record.programs[k].clamp;
        match language {
            Language::C => format!(
                "    {{ double v = {call}; out[{k}] = v < {lo:?} ? {lo:?} : (v > {hi:?} ? {hi:?} : v); }}\n"
            ),
            Language::Rust => format!("    out[{k}] = {call}.clamp({lo:?}, {hi:?});\n"),
            _ => format!("    out[{k}] = max({lo:?}, min({hi:?}, {call}))\n"),
        }
    };
    match language {
        Language::C => {
            let _ = writeln!(
                s,
                "void gpcal_correction(const double *q, const double *extra, double *out) {{\n    double x[{}];\n    gpcal_features(q, extra, x);",
                inputs.max(1)
            );
            if own > 0 {
                let _ = writeln!(
                    s,
                    "    double s[{}];\n    gpcal_sensitivities(q, s);",
                    own * record.programs.len()
                );
            }
        }
        Language::Rust => {
            if own > 0 {
                let _ = writeln!(
                    s,
                    "pub fn gpcal_correction(q: &[f64], extra: &[f64], out: &mut [f64]) {{\n    let mut x = [0.0f64; {inputs}];\n    x[..{shared}].copy_from_slice(&gpcal_features(q, extra));\n    let s = gpcal_sensitivities(q);"
                );
            } else {
                let _ = writeln!(
                    s,
                    "pub fn gpcal_correction(q: &[f64], extra: &[f64], out: &mut [f64]) {{\n    let x = gpcal_features(q, extra);"
                );
            }
        }
        _ => {
            let _ = writeln!(
                s,
                "def gpcal_correction(q, extra):\n    x = gpcal_features(q, extra)\n    out = [0.0] * {}",
                record.programs.len()
            );
            if own > 0 {
                s += "    shared = x\n    s = gpcal_sensitivities(q)\n";
            }
        }
    }
    for (k, p) in record.programs.iter().enumerate() {
        // Joint k's program reads joint k's sensitivities after the shared inputs.
        if own > 0 {
            s += &match language {
                Language::C => format!(
                    "    for (int i = 0; i < {own}; i++) x[{shared} + i] = s[{} + i];\n",
                    k * own
                ),
                Language::Rust => format!(
                    "    x[{shared}..].copy_from_slice(&s[{}..{}]);\n",
                    k * own,
                    (k + 1) * own
                ),
                _ => format!("    x = shared + s[{k}]\n"),
            };
        }
        let name = format!("gpcal_{}", identifier(&p.output));
        let call = match language {
            Language::C => format!("{name}(x)"),
            Language::Rust => format!("{name}(&x)"),
            _ => format!("{name}(x)"),
        };
        s += &clamp(k, call);
    }
    match language {
        Language::Python => s += "    return out\n",
        _ => s += "}\n",
    }
    s
}

fn features_code(features: &Features, language: Language) -> String {
    let spec = features.spec;
    let n = features.dof;
    let mut lines: Vec<String> = Vec::new();
    if spec.joints {
        lines.extend((0..n).map(|i| format!("q[{i}]")));
    }
    if spec.trig {
        for i in 0..n {
            let (s, c) = match language {
                Language::Rust => (format!("q[{i}].sin()"), format!("q[{i}].cos()")),
                Language::C => (format!("sin(q[{i}])"), format!("cos(q[{i}])")),
                _ => (format!("math.sin(q[{i}])"), format!("math.cos(q[{i}])")),
            };
            lines.push(s);
            lines.push(c);
        }
    }
    if spec.torque {
        lines.extend((0..n).map(|i| format!("tau[{i}]")));
    }
    if spec.deflection {
        for axis in 0..3 {
            lines.extend((0..n).map(|j| format!("jp[{}] * tau[{j}]", axis * n + j)));
        }
    }
    lines.extend((0..features.extra_names.len()).map(|i| format!("extra[{i}]")));
    let width = lines.len();
    let mut s = String::new();
    match language {
        Language::C => {
            s += "void gpcal_features(const double *q, const double *extra, double *x) {\n    (void)q; (void)extra;\n";
            if spec.torque || spec.deflection {
                let _ = writeln!(
                    s,
                    "    double tau[{n}];\n    gpcal_gravity_torques(q, tau);"
                );
            }
            if spec.deflection {
                let _ = writeln!(
                    s,
                    "    double jp[{}];\n    gpcal_tool_jacobian(q, jp);",
                    3 * n
                );
            }
            for (k, l) in lines.iter().enumerate() {
                let _ = writeln!(s, "    x[{k}] = {l};");
            }
            s += "}\n\n";
        }
        Language::Rust => {
            let _ = writeln!(
                s,
                "#[allow(unused_variables)]\npub fn gpcal_features(q: &[f64], extra: &[f64]) -> [f64; {width}] {{"
            );
            if spec.torque || spec.deflection {
                s += "    let tau = gpcal_gravity_torques(q);\n";
            }
            if spec.deflection {
                s += "    let jp = gpcal_tool_jacobian(q);\n";
            }
            let _ = writeln!(s, "    [{}]\n}}\n", lines.join(", "));
        }
        _ => {
            s += "def gpcal_features(q, extra):\n";
            if spec.torque || spec.deflection {
                s += "    tau = gpcal_gravity_torques(q)\n";
            }
            if spec.deflection {
                s += "    jp = gpcal_tool_jacobian(q)\n";
            }
            let _ = writeln!(s, "    return [{}]\n", lines.join(", "));
        }
    }
    s
}

/// Frame product and joint motion for the exported C torque routine.
const C_KINEMATICS: &str = "#include <string.h>\n\nstatic inline void gp_frame_mul(const double *a, const double *b, double *out) {\n    for (int r = 0; r < 3; r++) {\n        for (int c = 0; c < 4; c++) {\n            out[4 * r + c] = a[4 * r] * b[c] + a[4 * r + 1] * b[4 + c] + a[4 * r + 2] * b[8 + c] + (c == 3 ? a[4 * r + 3] : 0.0);\n        }\n    }\n}\n\n/* Rotation about (or, when prismatic, translation along) the unit axis u by v. */\nstatic inline void gp_motion(double ux, double uy, double uz, double v, int prismatic, double *m) {\n    if (prismatic) {\n        const double k[12] = {1, 0, 0, ux * v, 0, 1, 0, uy * v, 0, 0, 1, uz * v};\n        memcpy(m, k, sizeof k);\n        return;\n    }\n    double s = sin(v), c = cos(v), w = 1.0 - c;\n    const double k[12] = {c + ux * ux * w, ux * uy * w - uz * s, ux * uz * w + uy * s, 0,\n                          uy * ux * w + uz * s, c + uy * uy * w, uy * uz * w - ux * s, 0,\n                          uz * ux * w - uy * s, uz * uy * w + ux * s, c + uz * uz * w, 0};\n    memcpy(m, k, sizeof k);\n}\n\n/* Gravity torque on each joint (N m; N for prismatic), gravity along the base's -z. */\nvoid gpcal_gravity_torques(const double *q, double *tau) {\n";

/// Gravity torques of the nominal chain with the layer's link masses, unrolled
/// joint by joint with the geometry baked in (the same computation as
/// `MassModel::gravity_torques`).
fn torque_code(features: &Features, language: Language) -> String {
    let robot = &features.robot;
    let n = robot.dof();
    let masses = &features.masses;
    // Frames as 3x4 row-major [R | t]; helpers per language.
    let mut body = String::new();
    let f = |v: f64| format!("{v:?}");
    let affine = |t: &glam::DAffine3| -> String {
        let m = t.matrix3;
        let p = t.translation;
        [
            m.x_axis.x, m.y_axis.x, m.z_axis.x, p.x, m.x_axis.y, m.y_axis.y, m.z_axis.y, p.y,
            m.x_axis.z, m.y_axis.z, m.z_axis.z, p.z,
        ]
        .iter()
        .map(|v| f(*v))
        .collect::<Vec<_>>()
        .join(", ")
    };
    let (mul, motion) = match language {
        Language::C => ("gp_frame_mul", "gp_motion"),
        _ => ("frame_mul", "motion"),
    };
    let stmt = |text: String| -> String {
        match language {
            Language::Python => format!("    {text}\n"),
            _ => format!("    {text};\n"),
        }
    };
    body += &stmt(match language {
        Language::C => "double t[12] = {1,0,0,0, 0,1,0,0, 0,0,1,0}, tmp[12], m[12]".into(),
        Language::Rust => {
            "let mut t: [f64; 12] = [1.0,0.0,0.0,0.0, 0.0,1.0,0.0,0.0, 0.0,0.0,1.0,0.0]".into()
        }
        _ => "t = [1.0,0.0,0.0,0.0, 0.0,1.0,0.0,0.0, 0.0,0.0,1.0,0.0]".into(),
    });
    let set = |name: &str, value: String| -> String {
        match language {
            Language::C => format!(
                "    {{ const double k[12] = {{{value}}}; memcpy({name}, k, sizeof k); }}\n"
            ),
            Language::Rust => format!("    {name} = [{value}];\n"),
            _ => format!("    {name} = [{value}]\n"),
        }
    };
    let compose = |right: &str| -> String {
        match language {
            Language::C => format!("    {mul}(t, {right}, tmp); memcpy(t, tmp, sizeof tmp);\n"),
            Language::Rust => format!("    t = {mul}(&t, &{right});\n"),
            _ => format!("    t = {mul}(t, {right})\n"),
        }
    };
    match language {
        Language::C => {
            body += &format!(
                "    double axis_p[{n}][3], axis_z[{n}][3], com[{}][3];\n",
                n + 1
            )
        }
        Language::Rust => {
            body += &format!(
                "    let mut m: [f64; 12];\n    let mut axis_p = [[0.0f64; 3]; {n}];\n    let mut axis_z = [[0.0f64; 3]; {n}];\n    let mut com = [[0.0f64; 3]; {}];\n",
                n + 1
            )
        }
        _ => {
            body += &format!(
                "    axis_p = [None] * {n}\n    axis_z = [None] * {n}\n    com = [None] * {}\n",
                n + 1
            )
        }
    }
    for (i, joint) in robot.joints.iter().enumerate() {
        let (before, axis, after) = joint.motion_split();
        body += &set("m", affine(&before));
        body += &compose("m");
        let record = match language {
            Language::C => format!(
                "    for (int r = 0; r < 3; r++) {{ axis_p[{i}][r] = t[4 * r + 3]; axis_z[{i}][r] = t[4 * r] * {} + t[4 * r + 1] * {} + t[4 * r + 2] * {}; }}\n",
                f(axis.x),
                f(axis.y),
                f(axis.z)
            ),
            Language::Rust => format!(
                "    for r in 0..3 {{ axis_p[{i}][r] = t[4 * r + 3]; axis_z[{i}][r] = t[4 * r] * {} + t[4 * r + 1] * {} + t[4 * r + 2] * {}; }}\n",
                f(axis.x),
                f(axis.y),
                f(axis.z)
            ),
            _ => format!(
                "    axis_p[{i}] = [t[4 * r + 3] for r in range(3)]\n    axis_z[{i}] = [t[4 * r] * {} + t[4 * r + 1] * {} + t[4 * r + 2] * {} for r in range(3)]\n",
                f(axis.x),
                f(axis.y),
                f(axis.z)
            ),
        };
        body += &record;
        let prismatic = joint.kind == JointKind::Prismatic;
        let value = format!("{} * q[{i}] + {}", f(joint.direction), f(joint.offset));
        body += &match language {
            Language::C => format!(
                "    {motion}({}, {}, {}, {value}, {}, m);\n",
                f(axis.x),
                f(axis.y),
                f(axis.z),
                if prismatic { 1 } else { 0 }
            ),
            Language::Rust => format!(
                "    m = {motion}({}, {}, {}, {value}, {});\n",
                f(axis.x),
                f(axis.y),
                f(axis.z),
                prismatic
            ),
            _ => format!(
                "    m = {motion}({}, {}, {}, {value}, {})\n",
                f(axis.x),
                f(axis.y),
                f(axis.z),
                if prismatic { "True" } else { "False" }
            ),
        };
        body += &compose("m");
        body += &set("m", affine(&after));
        body += &compose("m");
        let c = masses.links.get(i).map_or([0.0; 3], |l| l.com_m);
        body += &match language {
            Language::Python => format!(
                "    com[{i}] = [t[4 * r] * {} + t[4 * r + 1] * {} + t[4 * r + 2] * {} + t[4 * r + 3] for r in range(3)]\n",
                f(c[0]),
                f(c[1]),
                f(c[2])
            ),
            Language::C => format!(
                "    for (int r = 0; r < 3; r++) com[{i}][r] = t[4 * r] * {} + t[4 * r + 1] * {} + t[4 * r + 2] * {} + t[4 * r + 3];\n",
                f(c[0]),
                f(c[1]),
                f(c[2])
            ),
            Language::Rust => format!(
                "    for r in 0..3 {{ com[{i}][r] = t[4 * r] * {} + t[4 * r + 1] * {} + t[4 * r + 2] * {} + t[4 * r + 3]; }}\n",
                f(c[0]),
                f(c[1]),
                f(c[2])
            ),
            Language::Sympy => String::new(),
        };
    }
    body += &set("m", affine(&robot.tool));
    body += &compose("m");
    body += &match language {
        Language::Python => format!("    com[{n}] = [t[3], t[7], t[11]]\n"),
        Language::C => {
            format!("    com[{n}][0] = t[3]; com[{n}][1] = t[7]; com[{n}][2] = t[11];\n")
        }
        _ => format!("    com[{n}] = [t[3], t[7], t[11]];\n"),
    };
    let weights: Vec<String> = (0..=n)
        .map(|j| {
            let mass = if j < n {
                masses.links.get(j).map_or(0.0, |l| l.mass_kg)
            } else {
                masses.payload_kg
            };
            f(-GRAVITY * mass)
        })
        .collect();
    let kinds: Vec<&str> = robot
        .joints
        .iter()
        .map(|j| {
            if j.kind == JointKind::Prismatic {
                "1"
            } else {
                "0"
            }
        })
        .collect();
    let directions: Vec<String> = robot.joints.iter().map(|j| f(j.direction)).collect();
    let (head, tail) = match language {
        Language::C => (
            C_KINEMATICS.to_string(),
            format!(
                "    const double weight[{}] = {{{}}};\n    const int prismatic[{n}] = {{{}}};\n    const double direction[{n}] = {{{}}};\n    for (int i = 0; i < {n}; i++) {{\n        double sum = 0.0;\n        for (int j = i; j <= {n}; j++) {{\n            double d[3] = {{com[j][0] - axis_p[i][0], com[j][1] - axis_p[i][1], com[j][2] - axis_p[i][2]}};\n            /* (d x w) . z with w = (0, 0, weight); force . z when prismatic */\n            sum += prismatic[i] ? weight[j] * axis_z[i][2] : (d[1] * weight[j]) * axis_z[i][0] - (d[0] * weight[j]) * axis_z[i][1];\n        }}\n        tau[i] = sum * direction[i];\n    }}\n}}\n\n",
                n + 1,
                weights.join(", "),
                kinds.join(", "),
                directions.join(", ")
            ),
        ),
        Language::Rust => (
            "fn frame_mul(a: &[f64; 12], b: &[f64; 12]) -> [f64; 12] {\n    let mut out = [0.0; 12];\n    for r in 0..3 {\n        for c in 0..4 {\n            out[4 * r + c] = a[4 * r] * b[c] + a[4 * r + 1] * b[4 + c] + a[4 * r + 2] * b[8 + c] + if c == 3 { a[4 * r + 3] } else { 0.0 };\n        }\n    }\n    out\n}\n\n/// Rotation about (or, when prismatic, translation along) the unit axis u by v.\nfn motion(ux: f64, uy: f64, uz: f64, v: f64, prismatic: bool) -> [f64; 12] {\n    if prismatic {\n        return [1.0, 0.0, 0.0, ux * v, 0.0, 1.0, 0.0, uy * v, 0.0, 0.0, 1.0, uz * v];\n    }\n    let (s, c) = v.sin_cos();\n    let w = 1.0 - c;\n    [c + ux * ux * w, ux * uy * w - uz * s, ux * uz * w + uy * s, 0.0,\n     uy * ux * w + uz * s, c + uy * uy * w, uy * uz * w - ux * s, 0.0,\n     uz * ux * w - uy * s, uz * uy * w + ux * s, c + uz * uz * w, 0.0]\n}\n\n/// Gravity torque on each joint (N m; N for prismatic), gravity along the base's -z.\n#[allow(unused_assignments, clippy::all)]\npub fn gpcal_gravity_torques(q: &[f64]) -> Vec<f64> {\n".to_string(),
            format!(
                "    let weight = [{}];\n    let prismatic = [{}];\n    let direction = [{}];\n    (0..{n}).map(|i| {{\n        let mut sum = 0.0;\n        for j in i..={n} {{\n            let d = [com[j][0] - axis_p[i][0], com[j][1] - axis_p[i][1]];\n            sum += if prismatic[i] {{ weight[j] * axis_z[i][2] }} else {{ d[1] * weight[j] * axis_z[i][0] - d[0] * weight[j] * axis_z[i][1] }};\n        }}\n        sum * direction[i]\n    }}).collect()\n}}\n\n",
                weights.join(", "),
                kinds.iter().map(|k| if *k == "1" { "true" } else { "false" }).collect::<Vec<_>>().join(", "),
                directions.join(", ")
            ),
        ),
        _ => (
            "def frame_mul(a, b):\n    return [a[4 * r] * b[c] + a[4 * r + 1] * b[4 + c] + a[4 * r + 2] * b[8 + c] + (a[4 * r + 3] if c == 3 else 0.0) for r in range(3) for c in range(4)]\n\n\ndef motion(ux, uy, uz, v, prismatic):\n    \"\"\"Rotation about (or, when prismatic, translation along) the unit axis u by v.\"\"\"\n    if prismatic:\n        return [1.0, 0.0, 0.0, ux * v, 0.0, 1.0, 0.0, uy * v, 0.0, 0.0, 1.0, uz * v]\n    s, c = math.sin(v), math.cos(v)\n    w = 1.0 - c\n    return [c + ux * ux * w, ux * uy * w - uz * s, ux * uz * w + uy * s, 0.0,\n            uy * ux * w + uz * s, c + uy * uy * w, uy * uz * w - ux * s, 0.0,\n            uz * ux * w - uy * s, uz * uy * w + ux * s, c + uz * uz * w, 0.0]\n\n\ndef gpcal_gravity_torques(q):\n    \"\"\"Gravity torque on each joint (N m; N for prismatic), gravity along the base's -z.\"\"\"\n".to_string(),
            format!(
                "    weight = [{}]\n    prismatic = [{}]\n    direction = [{}]\n    tau = []\n    for i in range({n}):\n        total = 0.0\n        for j in range(i, {}):\n            d = [com[j][0] - axis_p[i][0], com[j][1] - axis_p[i][1]]\n            total += weight[j] * axis_z[i][2] if prismatic[i] else d[1] * weight[j] * axis_z[i][0] - d[0] * weight[j] * axis_z[i][1]\n        tau.append(total * direction[i])\n    return tau\n\n\n",
                weights.join(", "),
                kinds.iter().map(|k| if *k == "1" { "True" } else { "False" }).collect::<Vec<_>>().join(", "),
                directions.join(", "),
                n + 1
            ),
        ),
    };
    let prismatic_list = |t: &str, f: &str| -> String {
        robot
            .joints
            .iter()
            .map(|j| if j.kind == JointKind::Prismatic { t } else { f })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (jacobian_head, jacobian_tail) = match language {
        Language::C => (
            "/* Position Jacobian of the tool point (row-major 3 x n), robot base frame. */\nvoid gpcal_tool_jacobian(const double *q, double *jp) {\n".to_string(),
            format!(
                "    const int prismatic[{n}] = {{{}}};\n    const double direction[{n}] = {{{}}};\n    for (int j = 0; j < {n}; j++) {{\n        const double *z = axis_z[j];\n        double d[3] = {{com[{n}][0] - axis_p[j][0], com[{n}][1] - axis_p[j][1], com[{n}][2] - axis_p[j][2]}};\n        double c[3] = {{z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0]}};\n        for (int a = 0; a < 3; a++) jp[a * {n} + j] = (prismatic[j] ? z[a] : c[a]) * direction[j];\n    }}\n}}\n\n",
                prismatic_list("1", "0"),
                directions.join(", ")
            ),
        ),
        Language::Rust => (
            "/// Position Jacobian of the tool point (row-major 3 x n), robot base frame.\n#[allow(unused_assignments, clippy::all)]\npub fn gpcal_tool_jacobian(q: &[f64]) -> Vec<f64> {\n".to_string(),
            format!(
                "    let prismatic = [{}];\n    let direction = [{}];\n    let mut jp = vec![0.0; {}];\n    for j in 0..{n} {{\n        let z = axis_z[j];\n        let d = [com[{n}][0] - axis_p[j][0], com[{n}][1] - axis_p[j][1], com[{n}][2] - axis_p[j][2]];\n        let c = [z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0]];\n        for a in 0..3 {{\n            jp[a * {n} + j] = if prismatic[j] {{ z[a] }} else {{ c[a] }} * direction[j];\n        }}\n    }}\n    jp\n}}\n\n",
                prismatic_list("true", "false"),
                directions.join(", "),
                3 * n
            ),
        ),
        _ => (
            "def gpcal_tool_jacobian(q):\n    \"\"\"Position Jacobian of the tool point (row-major 3 x n), robot base frame.\"\"\"\n".to_string(),
            format!(
                "    prismatic = [{}]\n    direction = [{}]\n    jp = [0.0] * {}\n    for j in range({n}):\n        z = axis_z[j]\n        d = [com[{n}][k] - axis_p[j][k] for k in range(3)]\n        c = [z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0]]\n        for a in range(3):\n            jp[a * {n} + j] = (z[a] if prismatic[j] else c[a]) * direction[j]\n    return jp\n\n\n",
                prismatic_list("True", "False"),
                directions.join(", "),
                3 * n
            ),
        ),
    };
    format!("{head}{body}{tail}{jacobian_head}{body}{jacobian_tail}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn source_with_a_non_finite_number_is_refused() {
        assert!(refuse_non_finite("x = gp_mul(NaN, y);", "m.json").is_err());
        assert!(refuse_non_finite("x = -inf;", "m.json").is_err());
        // Words that merely hold the letters are fine.
        assert!(refuse_non_finite("/* information */ let infix = NaNa;", "m.json").is_ok());
    }
}
