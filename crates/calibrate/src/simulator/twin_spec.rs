//! A twin as people describe it: error sizes in millimetres, degrees and
//! milliradians, markers in millimetres on the flange. `gpcal simulate`'s
//! flags and `gpcal.simulate`'s keywords are these fields (`noise_mm` is
//! `--noise-mm`), so both refuse the same values with the same words.

use glam::{DAffine3, DVec3};
use gpcal_kinematics::Robot;

use super::{ErrorKinds, SimulationOptions};

/// What to draw and how to measure it, in the units of the field names.
#[derive(Clone, Debug, PartialEq)]
pub struct TwinSpec {
    pub errors: ErrorKinds,
    /// Measurement noise, standard deviation per axis (mm).
    pub noise_mm: f64,
    /// Orientation noise, standard deviation per axis (degrees).
    pub noise_deg: f64,
    /// Whether the device also measures orientation (a 6D probe).
    pub orientation: bool,
    /// Spread of length errors (mm, one standard deviation).
    pub length_sigma_mm: f64,
    /// Spread of angle errors (degrees, one standard deviation).
    pub angle_sigma_deg: f64,
    /// Joint deflection under the largest gravity torque (mrad): sets the stiffnesses.
    pub compliance_mrad: f64,
    /// Each joint's stiffness off that by a factor up to this (log-uniform; 1: none).
    pub compliance_spread: f64,
    /// Largest gear harmonic amplitude (degrees).
    pub gear_deg: f64,
    /// Gear harmonics of random orders up to this (per joint, two); none: orders 1 and 2.
    pub gear_max_order: Option<u32>,
    /// Largest backlash, a joint's whole play (degrees).
    pub backlash_deg: f64,
    /// Payload at the tool point (kg), loading the compliant joints.
    pub payload_kg: f64,
    /// The marker's nominal position on the flange (mm).
    pub marker_mm: [f64; 3],
    /// Several named markers instead (mm on the flange): two or more.
    pub markers: Vec<(String, [f64; 3])>,
    pub seed: u64,
}

impl Default for TwinSpec {
    fn default() -> Self {
        TwinSpec {
            errors: ErrorKinds::GEOMETRIC,
            noise_mm: 0.01,
            noise_deg: 0.001,
            orientation: false,
            length_sigma_mm: 0.2,
            angle_sigma_deg: 0.02,
            compliance_mrad: 0.2,
            compliance_spread: 1.0,
            gear_deg: 0.0057,
            gear_max_order: None,
            backlash_deg: 1.0 / 60.0,
            payload_kg: 0.0,
            marker_mm: [0.0, 0.0, 100.0],
            markers: Vec::new(),
            seed: 1,
        }
    }
}

/// A field of [`TwinSpec`] that cannot describe a twin, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SpecError {
    /// The field's name (`noise_mm`; the CLI shows it as `--noise-mm`).
    pub field: &'static str,
    pub message: String,
}

fn refuse(field: &'static str, message: String) -> SpecError {
    SpecError { field, message }
}

/// Largest marker offset accepted (mm): a marker metres off the flange is a unit mistake.
const MAX_MARKER_MM: f64 = 10_000.0;

impl TwinSpec {
    /// The simulator's options for a twin of `robot`, once every field is
    /// within bounds far above any real robot's errors (beyond them a value
    /// is a typo, and the simulation or a calibration of it would overflow).
    pub fn options(&self, robot: &Robot) -> Result<SimulationOptions, SpecError> {
        for (field, value, most) in [
            ("noise_mm", self.noise_mm, 100.0),
            ("noise_deg", self.noise_deg, 5.0),
            ("length_sigma_mm", self.length_sigma_mm, 100.0),
            ("angle_sigma_deg", self.angle_sigma_deg, 5.0),
            ("compliance_mrad", self.compliance_mrad, 100.0),
            ("gear_deg", self.gear_deg, 5.0),
            ("backlash_deg", self.backlash_deg, 5.0),
            ("payload_kg", self.payload_kg, 10_000.0),
            ("compliance_spread", self.compliance_spread, 100.0),
        ] {
            if !(value.is_finite() && (0.0..=most).contains(&value)) {
                return Err(refuse(
                    field,
                    format!("must be a number from 0 to {most}, got {value}"),
                ));
            }
        }
        if self.compliance_spread < 1.0 {
            return Err(refuse(
                "compliance_spread",
                format!("is a factor of 1 or more, got {}", self.compliance_spread),
            ));
        }
        if let Some(n) = self.gear_max_order.filter(|n| !(1..=64).contains(n)) {
            return Err(refuse(
                "gear_max_order",
                format!("must be 1 to 64, got {n}"),
            ));
        }
        let marker = marker_frame(self.marker_mm, "marker_mm")?;
        let mut markers: Vec<(String, DAffine3)> = Vec::with_capacity(self.markers.len());
        for (name, xyz) in &self.markers {
            let name = name.trim();
            if name.is_empty() || name.contains(',') {
                return Err(refuse(
                    "markers",
                    format!("`{name}`: a marker needs a name without commas"),
                ));
            }
            if markers.iter().any(|(n, _)| n == name) {
                return Err(refuse("markers", format!("`{name}` is given twice")));
            }
            markers.push((name.to_string(), marker_frame(*xyz, "markers")?));
        }
        if markers.len() == 1 {
            return Err(refuse(
                "markers",
                "give two or more, or one unnamed marker".into(),
            ));
        }
        if !robot.masses.any() && self.payload_kg == 0.0 {
            for (loaded, kind, effect) in [
                (
                    self.errors.compliance,
                    "compliance",
                    "gravity would bend nothing",
                ),
                (
                    self.errors.backlash,
                    "backlash",
                    "gravity would take up no play",
                ),
            ] {
                if loaded {
                    return Err(refuse(
                        "errors",
                        format!(
                            "{kind}: {} has no link masses or payload in its description (mass_kg and com per joint) and there is no payload: {effect}",
                            robot.name
                        ),
                    ));
                }
            }
        }
        let mut options = SimulationOptions {
            errors: self.errors,
            length_sigma_m: self.length_sigma_mm * 1e-3,
            angle_sigma_rad: self.angle_sigma_deg.to_radians(),
            compliance_rad: self.compliance_mrad * 1e-3,
            compliance_spread: self.compliance_spread,
            gear_amplitude_rad: self.gear_deg.to_radians(),
            gear_max_order: self.gear_max_order,
            backlash_rad: self.backlash_deg.to_radians(),
            orientation: self.orientation,
            marker,
            markers,
            payload_kg: self.payload_kg,
            seed: self.seed,
            ..SimulationOptions::default()
        };
        options.noise.position_m = self.noise_mm * 1e-3;
        options.noise.orientation_rad = self.noise_deg.to_radians();
        Ok(options)
    }
}

/// A flange-to-marker translation from millimetres, finite and within reach.
fn marker_frame(xyz: [f64; 3], field: &'static str) -> Result<DAffine3, SpecError> {
    if let Some(v) = xyz
        .iter()
        .find(|v| !(v.is_finite() && v.abs() <= MAX_MARKER_MM))
    {
        return Err(refuse(
            field,
            format!("marker coordinates are mm within {MAX_MARKER_MM} of the flange, got {v}"),
        ));
    }
    Ok(DAffine3::from_translation(DVec3::from_array(xyz) * 1e-3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_simulators_and_units_are_converted() {
        let robot = gpcal_kinematics::builtin("ur10").unwrap();
        let options = TwinSpec::default().options(&robot).unwrap();
        let library = SimulationOptions::default();
        assert!((options.length_sigma_m - library.length_sigma_m).abs() < 1e-15);
        assert!((options.angle_sigma_rad - library.angle_sigma_rad).abs() < 1e-15);
        assert!((options.compliance_rad - library.compliance_rad).abs() < 1e-15);
        assert!((options.gear_amplitude_rad - library.gear_amplitude_rad).abs() < 1e-6);
        assert!((options.backlash_rad - library.backlash_rad).abs() < 1e-15);
        assert!((options.noise.position_m - library.noise.position_m).abs() < 1e-15);
        assert!(options.marker.abs_diff_eq(library.marker, 1e-15));
    }

    #[test]
    fn bad_fields_are_named() {
        let robot = gpcal_kinematics::builtin("ur10").unwrap();
        let field = |spec: TwinSpec| spec.options(&robot).unwrap_err().field;
        let spec = TwinSpec::default;
        assert_eq!(
            field(TwinSpec {
                noise_mm: -1.0,
                ..spec()
            }),
            "noise_mm"
        );
        assert_eq!(
            field(TwinSpec {
                gear_deg: f64::NAN,
                ..spec()
            }),
            "gear_deg"
        );
        assert_eq!(
            field(TwinSpec {
                marker_mm: [0.0, 1e9, 0.0],
                ..spec()
            }),
            "marker_mm"
        );
        let one = vec![("a".to_string(), [0.0; 3])];
        assert_eq!(
            field(TwinSpec {
                markers: one,
                ..spec()
            }),
            "markers"
        );
        let twice = vec![("a".to_string(), [0.0; 3]), ("a".to_string(), [1.0; 3])];
        assert_eq!(
            field(TwinSpec {
                markers: twice,
                ..spec()
            }),
            "markers"
        );
        assert_eq!(
            field(TwinSpec {
                backlash_deg: -0.1,
                ..spec()
            }),
            "backlash_deg"
        );
    }

    #[test]
    fn gravity_errors_need_masses() {
        let mut robot = gpcal_kinematics::builtin("ur10").unwrap();
        robot.masses = Default::default();
        for kind in ["compliance", "backlash"] {
            let spec = TwinSpec {
                errors: ErrorKinds::parse(kind).unwrap(),
                ..TwinSpec::default()
            };
            let refused = spec.options(&robot).unwrap_err();
            assert_eq!(refused.field, "errors");
            assert!(refused.message.starts_with(kind), "{}", refused.message);
            // A payload loads the joints instead.
            let loaded = TwinSpec {
                payload_kg: 5.0,
                ..spec
            };
            assert!(loaded.options(&robot).is_ok());
        }
    }
}
