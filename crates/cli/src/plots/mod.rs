//! The plots `calibrate --plots DIR` writes (SVG, plotters), and `index.html`,
//! the one page that shows them with the results table.
//!
//! What an engineer asks of a calibration, one plot each: how the error is
//! distributed before and after every method (`cdf.svg`), which poses are
//! bad (`per_pose.svg`), whether what is left depends on a joint
//! (`error_vs_joint.svg`) or an axis (`residuals.svg`), what the parametric
//! fit identified and how well (`parameters.svg`), and how each evolved
//! output converged, in its own unit (`convergence_METHOD.svg`).

mod convergence;
mod errors;
mod index_html;
mod joints;
mod parameters;
mod residuals;
mod style;

use std::path::{Path, PathBuf};

use anyhow::Result;
use glam::DVec3;
use gpcal_calibrate::parametric::Estimate;

use crate::output::Outputs;

/// One method's validation errors.
pub struct MethodErrors<'a> {
    pub name: &'a str,
    /// Position error of every validation pose (mm; infinite where the model
    /// predicts nothing).
    pub errors_mm: Vec<f64>,
    /// Measured minus predicted position per axis (mm).
    pub residuals_mm: Vec<Option<DVec3>>,
}

/// One evolved output's convergence.
pub struct Curve {
    pub output: String,
    /// `mrad` for a revolute joint's correction, `mm` for a length.
    pub unit: &'static str,
    /// Root of the best training MSE per generation, in `unit`.
    pub rms: Vec<f64>,
}

/// Everything the plots show.
pub struct PlotData<'a> {
    pub robot: &'a str,
    pub methods: Vec<MethodErrors<'a>>,
    /// The method saved as the model (the most accurate on validation).
    pub best: usize,
    /// Joint values of every validation pose (rad or m).
    pub joints: Vec<Vec<f64>>,
    pub prismatic: Vec<bool>,
    /// The parametric fit's estimates, when it ran.
    pub parameters: Option<&'a [Estimate]>,
    /// Each GP method's outputs.
    pub convergence: Vec<(&'a str, Vec<Curve>)>,
    /// The results table as printed: a header and one row per method.
    pub table: (Vec<String>, Vec<Vec<String>>),
    /// Lines under the table (compensation basis, gravity terms, units).
    pub notes: Vec<String>,
}

const FIXED_FILES: [&str; 6] = [
    "cdf.svg",
    "per_pose.svg",
    "error_vs_joint.svg",
    "residuals.svg",
    "parameters.svg",
    "index.html",
];

fn convergence_file(method: &str) -> String {
    format!("convergence_{method}.svg")
}

/// Every file the plots of `methods` may write into `dir`.
pub fn planned_files(dir: &Path, methods: &[&str]) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = FIXED_FILES.iter().map(|f| dir.join(f)).collect();
    files.extend(methods.iter().map(|m| dir.join(convergence_file(m))));
    files
}

/// Stage every plot and the page into `dir`.
pub fn write_all(outputs: &mut Outputs, dir: &Path, data: &PlotData) -> Result<()> {
    outputs.directory(dir);
    let mut figures: Vec<(String, String)> = Vec::new();
    let mut add = |outputs: &mut Outputs, name: String, caption: String, svg: String| {
        outputs.stage(&dir.join(&name), svg);
        figures.push((name, caption));
    };
    add(
        outputs,
        "cdf.svg".into(),
        "Share of validation poses within each error, every method (nominal = before calibration)."
            .into(),
        errors::cdf(data)?,
    );
    add(
        outputs,
        "per_pose.svg".into(),
        "Position error of each validation pose.".into(),
        errors::per_pose(data)?,
    );
    add(
        outputs,
        "error_vs_joint.svg".into(),
        format!(
            "Position error against each joint, before (nominal) and after ({}).",
            data.methods[data.best].name
        ),
        joints::error_vs_joint(data)?,
    );
    add(
        outputs,
        "residuals.svg".into(),
        format!(
            "Measured minus predicted position per axis of the device, {}.",
            data.methods[data.best].name
        ),
        residuals::residuals(data)?,
    );
    if let Some(estimates) = data.parameters {
        add(
            outputs,
            "parameters.svg".into(),
            "Identified deviations from the nominal geometry with one standard error.".into(),
            parameters::parameters(estimates)?,
        );
    }
    for (method, curves) in &data.convergence {
        add(
            outputs,
            convergence_file(method),
            format!("{method}: training error of each evolved output per generation."),
            convergence::convergence(method, curves)?,
        );
    }
    outputs.stage(&dir.join("index.html"), index_html::page(data, &figures));
    Ok(())
}
