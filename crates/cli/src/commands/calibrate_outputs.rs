//! What `calibrate` writes besides its model and report: the calibrated
//! robot (into the URDF the robot came from, when it came from one) and the
//! plots.

use std::path::{Path, PathBuf};

use anyhow::Result;
use gpcal_calibrate::comparison::Comparison;
use gpcal_kinematics::Robot;

use crate::output::Outputs;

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

/// Error histograms and per-pose errors of every method, and each GP
/// method's convergence per output.
pub(super) fn write_plots(
    outputs: &mut Outputs,
    dir: &Path,
    comparison: &Comparison,
) -> Result<()> {
    let series: Vec<(&str, &[f64])> = comparison
        .methods
        .iter()
        .map(|s| (s.fitted.method.name(), s.validation_errors_m.as_slice()))
        .collect();
    super::plots::write_plots(outputs, dir, &series)?;
    for s in &comparison.methods {
        if let Some(correction) = &s.fitted.correction {
            let curves: Vec<(&str, &[f64])> = correction
                .programs()
                .iter()
                .map(|p| (p.output.as_str(), p.convergence.as_slice()))
                .collect();
            let name = s.fitted.method.name();
            let file = dir.join(format!("convergence_{name}.svg"));
            super::plots::write_convergence(outputs, &file, name, &curves)?;
        }
    }
    Ok(())
}
