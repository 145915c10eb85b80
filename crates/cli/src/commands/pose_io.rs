//! Units and CSV for joint vectors and poses at the command line.

use anyhow::{Result, bail};
use clap::Args;
use glam::{DAffine3, DVec3};
use gpcal_kinematics::{rotation_from_rpy, rpy_from_rotation};

/// `--degrees` and `--mm`, shared by `fk` and `ik`.
#[derive(Args, Clone, Copy)]
pub struct Units {
    /// Angles (joints and roll/pitch/yaw) in degrees instead of radians.
    #[arg(long)]
    pub degrees: bool,
    /// Lengths in millimetres instead of metres.
    #[arg(long)]
    pub mm: bool,
}

impl Units {
    pub fn angle_to_rad(&self, v: f64) -> f64 {
        if self.degrees { v.to_radians() } else { v }
    }
    pub fn angle_from_rad(&self, v: f64) -> f64 {
        if self.degrees { v.to_degrees() } else { v }
    }
    pub fn length_to_m(&self, v: f64) -> f64 {
        if self.mm { v / 1000.0 } else { v }
    }
    pub fn length_from_m(&self, v: f64) -> f64 {
        if self.mm { v * 1000.0 } else { v }
    }
    pub fn angle_unit(&self) -> &'static str {
        if self.degrees { "deg" } else { "rad" }
    }
    pub fn length_unit(&self) -> &'static str {
        if self.mm { "mm" } else { "m" }
    }

    /// Header for joint columns: `q1_rad,...`.
    pub fn joint_header(&self, dof: usize) -> String {
        (1..=dof)
            .map(|i| format!("q{i}_{}", self.angle_unit()))
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Header for pose columns: `x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad`.
    pub fn pose_header(&self) -> String {
        let (l, a) = (self.length_unit(), self.angle_unit());
        format!("x_{l},y_{l},z_{l},roll_{a},pitch_{a},yaw_{a}")
    }

    /// A pose from `x, y, z, roll, pitch, yaw` in these units.
    pub fn pose(&self, v: &[f64]) -> DAffine3 {
        let rpy = [
            self.angle_to_rad(v[3]),
            self.angle_to_rad(v[4]),
            self.angle_to_rad(v[5]),
        ];
        DAffine3 {
            matrix3: rotation_from_rpy(rpy),
            translation: DVec3::new(
                self.length_to_m(v[0]),
                self.length_to_m(v[1]),
                self.length_to_m(v[2]),
            ),
        }
    }

    /// `x, y, z, roll, pitch, yaw` of a pose in these units.
    pub fn pose_values(&self, t: &DAffine3) -> [f64; 6] {
        let rpy = rpy_from_rotation(&t.matrix3);
        [
            self.length_from_m(t.translation.x),
            self.length_from_m(t.translation.y),
            self.length_from_m(t.translation.z),
            self.angle_from_rad(rpy[0]),
            self.angle_from_rad(rpy[1]),
            self.angle_from_rad(rpy[2]),
        ]
    }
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
            _ => bail!("{what}: value {} (`{v}`) is not a finite number", i + 1),
        })
        .collect()
}

/// One CSV line of numbers.
pub fn csv_line(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}
