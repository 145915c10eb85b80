//! Units flags and number lists at the command line.

use anyhow::{Result, bail};
use clap::Args;
use gpcal_calibrate::units::Units;

/// `--degrees` and `--mm`: the units of values without a unit of their own
/// (flags, columns named `q1` or `x`) and of what the command writes.
#[derive(Args, Clone, Copy)]
pub struct UnitFlags {
    /// Angles (revolute joints, roll/pitch/yaw) in degrees instead of radians.
    #[arg(long)]
    pub degrees: bool,
    /// Lengths (positions, prismatic joints) in millimetres instead of metres.
    #[arg(long)]
    pub mm: bool,
}

impl UnitFlags {
    pub fn units(&self) -> Units {
        Units {
            degrees: self.degrees,
            mm: self.mm,
        }
    }
}

/// A marker position on the flange, "x,y,z" in mm, as metres; within 10 m.
pub fn parse_marker_mm(text: &str, flag: &str) -> Result<glam::DVec3> {
    let marker = parse_list(text, 3, flag)?;
    if let Some(v) = marker.iter().find(|v| v.abs() > 10_000.0) {
        bail!("{flag}: {v} mm is beyond 10 m from the flange");
    }
    Ok(glam::DVec3::from_slice(&marker) * 1e-3)
}

/// Parse `"a,b,c"` into exactly `n` finite numbers; `what` names the flag in errors.
pub fn parse_list(text: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let values: Vec<&str> = text.split(',').map(str::trim).collect();
    if values.len() != n {
        bail!(
            "{what} needs {n} comma-separated numbers, got {}",
            values.len()
        );
    }
    values
        .iter()
        .enumerate()
        .map(|(i, v)| match v.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => bail!(
                "{what}: value {} ({}) is not a finite number",
                i + 1,
                gpcal_table::error::shown(v)
            ),
        })
        .collect()
}

/// The six numbers of a pose flag, in `units`.
pub fn parse_pose(text: &str, what: &str) -> Result<[f64; 6]> {
    let v = parse_list(text, 6, what)?;
    Ok([v[0], v[1], v[2], v[3], v[4], v[5]])
}
