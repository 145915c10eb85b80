//! What `calibrate` writes besides its model and report: the calibrated
//! robot (into the URDF the robot came from, when it came from one) and the
//! plots.

use std::path::{Path, PathBuf};

use anyhow::Result;
use gpcal_calibrate::comparison::{Comparison, Poses};
use gpcal_calibrate::methods::Method;
use gpcal_kinematics::{JointKind, Robot};

use crate::output::Outputs;
use crate::plots::{Curve, MethodErrors, PlotData};

/// `robot` as the text `path` asks for: URDF for `.urdf` (into `spec`'s URDF
/// when the robot was given as one: only calibrated numbers change), gpcal's
/// TOML otherwise.
pub(super) fn robot_text(robot: &Robot, spec: &str, path: &Path) -> Result<String> {
    let is_urdf = |p: &Path| {
        p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    };
    if !is_urdf(path) {
        return Ok(robot.to_toml());
    }
    let given = Path::new(spec);
    let source: Option<PathBuf> =
        (is_urdf(given) && gpcal_kinematics::builtin(spec).is_none() && given.exists())
            .then(|| given.to_path_buf());
    let Some(original) = source else {
        return Ok(robot.to_urdf());
    };
    let original_text = super::read_text(&original)?;
    for element in ["<transmission", "<gazebo"] {
        if original_text.contains(element) {
            note!(
                "{}: its {element}> elements are not carried into {}",
                original.display(),
                path.display()
            );
        }
    }
    Ok(robot.calibrated_urdf(&original_text, &original.display().to_string(), None)?)
}

/// Every plot (`crate::plots`) and the page showing them, for the
/// comparison of `nominal` on `poses`.
pub(super) fn write_plots(
    outputs: &mut Outputs,
    dir: &Path,
    comparison: &Comparison,
    nominal: &Robot,
    poses: &Poses,
) -> Result<()> {
    let best_name = comparison.best().fitted.method;
    let methods: Vec<MethodErrors> = comparison
        .methods
        .iter()
        .map(|s| MethodErrors {
            name: s.fitted.method.name(),
            errors_mm: s.validation_errors_m.iter().map(|e| e * 1e3).collect(),
            residuals_mm: s
                .validation_residuals_m
                .iter()
                .map(|r| r.map(|r| r * 1e3))
                .collect(),
        })
        .collect();
    let prismatic: Vec<bool> = nominal
        .joint_kinds()
        .iter()
        .map(|k| *k == JointKind::Prismatic)
        .collect();
    let convergence = comparison
        .methods
        .iter()
        .filter_map(|s| {
            let correction = s.fitted.correction.as_ref()?;
            let curves = correction
                .programs()
                .iter()
                .map(|p| {
                    // A joint correction `qJ` is in the joint's unit; a position in m.
                    let joint = p
                        .output
                        .strip_prefix('q')
                        .and_then(|j| j.parse::<usize>().ok());
                    let unit = match joint {
                        Some(j) if !prismatic.get(j - 1).copied().unwrap_or(false) => "mrad",
                        _ => "mm",
                    };
                    Curve {
                        output: p.output.clone(),
                        unit,
                        rms: p
                            .convergence
                            .iter()
                            .map(|mse| mse.max(0.0).sqrt() * 1e3)
                            .collect(),
                    }
                })
                .collect();
            Some((s.fitted.method.name(), curves))
        })
        .collect();
    let parameters = comparison
        .methods
        .iter()
        .find(|s| s.fitted.method == Method::Parametric)
        .map(|s| s.fitted.calibration.estimates.as_slice());
    let data = PlotData {
        robot: &nominal.name,
        best: comparison
            .methods
            .iter()
            .position(|s| s.fitted.method == best_name)
            .unwrap_or(0),
        methods,
        joints: poses.validation.measurements.iter().map(|m| m.q.clone()).collect(),
        prismatic,
        parameters,
        convergence,
        table: super::comparison_table::results_table(comparison),
        notes: vec![
            "Errors in mm; validation = forward accuracy on held-out poses; the saved model in bold.".into(),
            format!("compensation: {}", comparison.compensation_basis),
            format!("gravity terms: {}", comparison.gravity),
            format!("poses: {} fitting, {} validation ({})", poses.fit.len(), poses.validation.len(), poses.split),
        ],
    };
    crate::plots::write_all(outputs, dir, &data)
}
