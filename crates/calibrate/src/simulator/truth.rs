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

/// A marker the device measured, by the name the measurement file gives it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NamedMarker {
    pub name: String,
    /// Flange-to-marker transform.
    pub frame: Frame,
}

impl NamedMarker {
    /// Every `(name, flange <- marker)` of `markers`.
    pub fn all(markers: &[(String, DAffine3)]) -> Vec<NamedMarker> {
        markers
            .iter()
            .map(|(name, frame)| NamedMarker {
                name: name.clone(),
                frame: Frame::from_affine(frame),
            })
            .collect()
    }
}

/// Joint compliance: each joint deflects by its gravity torque over its stiffness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compliance {
    pub stiffness_nm_per_rad: Vec<f64>,
    pub masses: MassModel,
}

/// Gear backlash: each joint's output has `width_rad` of play in its gears.
/// Where gravity loads a joint the load holds it against one flank, half the
/// width to the side the torque pushes; an unloaded joint stands mid-play
/// (which flank a static pose ends on then depends on how it was approached,
/// which no static calibration can see). The side changes smoothly over
/// `transition_nm` of torque, as a real gear's flank contact does over its
/// stiffness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Backlash {
    pub width_rad: Vec<f64>,
    pub transition_nm: Vec<f64>,
    pub masses: MassModel,
}

impl Backlash {
    /// Each joint's offset at gravity torques `torques`: `width/2 tanh(t / transition)`.
    pub fn offsets(&self, torques: &[f64]) -> Vec<f64> {
        self.width_rad
            .iter()
            .zip(&self.transition_nm)
            .zip(torques)
            .map(|((w, t0), t)| 0.5 * w * (t / t0).tanh())
            .collect()
    }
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
    /// Files before the robot cell called it `nominal_tool`.
    #[serde(alias = "nominal_tool")]
    pub marker: Frame,
    /// Deviations of geometric parameters (names as in [`crate::params`]; m, rad),
    /// tool deviations relative to `marker`.
    pub geometric: BTreeMap<String, f64>,
    pub compliance: Option<Compliance>,
    /// Files before backlash was simulated have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash: Option<Backlash>,
    pub gear: Vec<Harmonic>,
    pub thermal: Option<Thermal>,
    pub noise: Noise,
    /// Whether measurements include orientation.
    pub orientation: bool,
    /// When the device measured several markers (every pose with each): their
    /// names and nominal frames, the first being `marker`; their deviations
    /// are `tool2.x`, `tool3.x`, ... in `geometric`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub markers: Vec<NamedMarker>,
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
        let tree: toml::Value = toml::from_str(text)
            .map_err(|e| bad(gpcal_kinematics::description::toml_message(text, &e)))?;
        if let Some(key) = first_non_finite(&tree, String::new()) {
            return Err(bad(format!("`{key}` is not a finite number")));
        }
        let truth: Truth = toml::from_str(text)
            .map_err(|e| bad(gpcal_kinematics::description::toml_message(text, &e)))?;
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
        truth.check_sizes().map_err(bad)?;
        truth.check_markers().map_err(bad)?;
        Ok(truth)
    }

    /// Refuse errors no real robot has: they are typos, and absurd sizes
    /// overflow the simulation (a 1e300 m noise spins any solver).
    pub fn check_sizes(&self) -> Result<(), String> {
        let within = |what: &str, v: f64, limit: f64, unit: &str| {
            if v.abs() > limit {
                Err(format!(
                    "`{what}` is {} {unit}, beyond {limit} {unit}",
                    gpcal_kinematics::validity::shown_number(v)
                ))
            } else {
                Ok(())
            }
        };
        let max_position = crate::measurement_csv::MAX_POSITION_M;
        for (what, frame) in [("base", &self.base), ("marker", &self.marker)] {
            for v in frame.xyz {
                within(&format!("{what}.xyz"), v, max_position, "m")?;
            }
        }
        for (name, &v) in &self.geometric {
            within(&format!("geometric.{name}"), v, 1.0, "(m or rad)")?;
        }
        if let Some(b) = &self.backlash {
            for &w in &b.width_rad {
                within("backlash.width_rad", w, 0.1, "rad")?;
            }
            if b.width_rad.iter().any(|w| *w < 0.0)
                || b.transition_nm.iter().any(|t| t.is_nan() || *t <= 0.0)
            {
                return Err(
                    "backlash widths must not be negative and its transitions must be positive"
                        .into(),
                );
            }
        }
        for h in &self.gear {
            within("gear.amplitude_rad", h.amplitude_rad, 0.5, "rad")?;
            within("gear.order", h.order, 1000.0, "")?;
        }
        if let Some(t) = &self.thermal {
            within("thermal.expansion_per_k", t.expansion_per_k, 1e-3, "per K")?;
            within("thermal.reference_c", t.reference_c, 1000.0, "C")?;
        }
        within("noise.position_m", self.noise.position_m, 0.1, "m")?;
        within(
            "noise.orientation_rad",
            self.noise.orientation_rad,
            0.1,
            "rad",
        )?;
        if self.noise.position_m < 0.0 || self.noise.orientation_rad < 0.0 {
            return Err("noise must not be negative".into());
        }
        Ok(())
    }

    /// Several markers: distinct non-empty names, the first at `marker`.
    fn check_markers(&self) -> Result<(), String> {
        let Some(first) = self.markers.first() else {
            return Ok(());
        };
        if first.frame != self.marker {
            return Err("`markers[0].frame` must be `marker` (the first marker)".into());
        }
        let mut seen = std::collections::HashSet::new();
        for m in &self.markers {
            if m.name.trim().is_empty() || !seen.insert(m.name.as_str()) {
                return Err(format!("marker name `{}` is empty or given twice", m.name));
            }
            for v in m.frame.xyz {
                if v.abs() > 10.0 {
                    return Err(format!("marker `{}` is {v} m from the flange", m.name));
                }
            }
        }
        Ok(())
    }

    /// How many markers the device measured.
    pub fn marker_count(&self) -> usize {
        self.markers.len().max(1)
    }

    pub fn nominal_robot(&self, path: &str) -> Result<Robot, CalibrateError> {
        Ok(Robot::from_toml(&self.nominal, path)?)
    }
}

/// The key path of the first NaN or infinite number in a TOML tree.
fn first_non_finite(value: &toml::Value, at: String) -> Option<String> {
    match value {
        toml::Value::Float(v) if !v.is_finite() => Some(at),
        toml::Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, v)| first_non_finite(v, format!("{at}[{i}]"))),
        toml::Value::Table(table) => table.iter().find_map(|(k, v)| {
            let key = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            first_non_finite(v, key)
        }),
        _ => None,
    }
}
