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

use gpcal_vm::export::ir::Item;
use gpcal_vm::export::{Language, emit, emitter, function, identifier, program_function};

use crate::error::CalibrateError;
use crate::model_file::CalibrationModel;

mod kinematics;
mod layer;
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
    let form = match record.form.as_str() {
        "inverse" => format!("gpcal_correction(q, extra, out): out[j] (rad) is added to joint j of the calibrated robot's IK (q: those IK joints, {dof} values), for tool targets as for marker targets: the corrections are the joints' own."),
        _ => "gpcal_correction(q, extra, out): out = position error of the measurement marker (m, robot base frame) added to the base model's FK at commanded joints q.".into(),
    };
    // Python returns `out` where C and Rust fill it.
    let form = match language {
        Language::Python => form.replacen("(q, extra, out): out", "(q, extra) returns out:", 1),
        _ => form,
    };
    let mut items = vec![
        Item::Comment(format!(
            "gpcal {} correction layer ({} form) for {}; written by `gpcal export`.",
            model.method, record.form, nominal.name
        )),
        Item::Comment(form),
        Item::Comment(format!(
            "Extra inputs, in order: [{}]. Program inputs x: [{}].",
            record.extra_names.join(", "),
            names.join(", ")
        )),
        Item::Helpers,
    ];
    if spec.torque || spec.deflection || features.per_joint() {
        items.extend(kinematics::items(&features));
    }
    items.extend(sensitivity::items(&features));
    items.push(Item::Function(layer::features_function(&features)));
    for (p, program) in &programs {
        let name = format!("gpcal_{}", identifier(&p.output));
        items.push(Item::Function(program_function(
            program,
            names,
            language,
            &name,
            (p.slope, p.intercept),
        )));
    }
    items.push(Item::Function(layer::correction_function(
        record,
        names.len() - own,
        own,
    )));
    let out = emit(emitter(language), &items);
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
