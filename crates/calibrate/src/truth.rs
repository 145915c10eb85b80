//! The hidden errors of a simulated robot, saved so tests and users can check
//! what a calibration recovered (`gpcal simulate --save-truth`).

use std::collections::BTreeMap;

use glam::{DAffine3, DVec3};
use gpcal_kinematics::{Robot, rotation_from_rpy, rpy_from_rotation};
use serde::{Deserialize, Serialize};

use crate::error::CalibrateError;
use crate::gravity::MassModel;

pub const TRUTH_FORMAT: &str = "gpcal-truth";
pub const TRUTH_VERSION: u32 = 1;

/// A rigid transform as position (m) and fixed-axis roll, pitch, yaw (rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
}

impl Frame {
    pub fn from_affine(t: &DAffine3) -> Frame {
        Frame {
            xyz: t.translation.to_array(),
            rpy: rpy_from_rotation(&t.matrix3),
        }
    }

    pub fn to_affine(&self) -> DAffine3 {
        DAffine3 {
            matrix3: rotation_from_rpy(self.rpy),
            translation: DVec3::from_array(self.xyz),
        }
    }
}

/// Joint compliance: each joint deflects by its gravity torque over its stiffness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compliance {
    pub stiffness_nm_per_rad: Vec<f64>,
    pub masses: MassModel,
}

/// One harmonic of a joint's transmission error: `amplitude * sin(order * q + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Harmonic {
    /// Joint number, from 1.
    pub joint: usize,
    pub order: f64,
    pub amplitude_rad: f64,
    pub phase_rad: f64,
}

/// Link lengths grow by `expansion_per_k * (T - reference_c)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Thermal {
    pub expansion_per_k: f64,
    pub reference_c: f64,
}

/// Laser-tracker-like measurement noise (standard deviations per axis).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    pub position_m: f64,
    pub orientation_rad: f64,
}

/// Everything that makes the simulated robot differ from its nominal model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    pub format: String,
    pub version: u32,
    pub seed: u64,
    /// The nominal robot, as a robot description (TOML).
    pub nominal: String,
    /// True pose of the robot base in the measurement frame.
    pub base: Frame,
    /// Nominal flange-to-marker transform (what the user would assume).
    pub nominal_tool: Frame,
    /// Deviations of geometric parameters (names as in [`crate::params`]; m, rad),
    /// tool deviations relative to `nominal_tool`.
    pub geometric: BTreeMap<String, f64>,
    pub compliance: Option<Compliance>,
    pub gear: Vec<Harmonic>,
    pub thermal: Option<Thermal>,
    pub noise: Noise,
    /// Whether measurements include orientation.
    pub orientation: bool,
}

impl Truth {
    pub fn to_toml(&self) -> String {
        // Every field is plain data: serialisation cannot fail.
        toml::to_string(self).expect("truth serialises")
    }

    pub fn from_toml(text: &str, path: &str) -> Result<Truth, CalibrateError> {
        let bad = |message: String| CalibrateError::BadFile {
            path: path.into(),
            message,
        };
        let truth: Truth = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        if truth.format != TRUTH_FORMAT {
            return Err(bad(format!(
                "format is `{}`, expected `{TRUTH_FORMAT}`",
                truth.format
            )));
        }
        if truth.version != TRUTH_VERSION {
            return Err(bad(format!(
                "version {} is not supported (this gpcal reads version {TRUTH_VERSION})",
                truth.version
            )));
        }
        Ok(truth)
    }

    pub fn nominal_robot(&self, path: &str) -> Result<Robot, CalibrateError> {
        Ok(Robot::from_toml(&self.nominal, path)?)
    }
}
