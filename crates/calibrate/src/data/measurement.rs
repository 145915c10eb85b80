//! A measurement set: what the robot was commanded and where it was measured.

use glam::{DAffine3, DMat3, DVec3};

/// One measured pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// Commanded joint values (rad for revolute, m for prismatic joints).
    pub q: Vec<f64>,
    /// Measured position of the tool point (marker), in the measurement frame (m).
    pub position: DVec3,
    /// Measured orientation of the tool frame in the measurement frame, when the device gives it.
    pub orientation: Option<DMat3>,
    /// Per-axis standard deviation of `position` (m), when the device reports it.
    pub position_std: Option<DVec3>,
    /// Extra inputs (temperature, payload, ...), in the order of [`MeasurementSet::extra_names`].
    pub extra: Vec<f64>,
    /// The marker measured, an index into [`MeasurementSet::markers`] (0
    /// when the file names none).
    pub marker: usize,
    /// The first marker's frame <- this pose's marker, as the model being
    /// fitted or scored places them: models predict the first marker, and
    /// this carries a prediction to the marker measured. The identity for
    /// the first marker and before a calibration placed the others.
    pub marker_offset: DAffine3,
}

impl Measurement {
    /// A pose measured with the first (or only) marker.
    pub fn new(
        q: Vec<f64>,
        position: DVec3,
        orientation: Option<DMat3>,
        position_std: Option<DVec3>,
        extra: Vec<f64>,
    ) -> Measurement {
        Measurement {
            q,
            position,
            orientation,
            position_std,
            extra,
            marker: 0,
            marker_offset: DAffine3::IDENTITY,
        }
    }

    /// The position of this pose's marker when the first marker is at `pose`.
    pub fn marker_position(&self, pose: &DAffine3) -> DVec3 {
        (*pose * self.marker_offset).translation
    }

    /// `robot` (whose tool is the first marker) with this pose's marker as its
    /// tool: for Jacobians at the point measured, with its own lever arm.
    pub fn robot_at_marker(&self, robot: &gpcal_kinematics::Robot) -> gpcal_kinematics::Robot {
        let mut at_marker = robot.clone();
        at_marker.tool = robot.tool * self.marker_offset;
        at_marker
    }

    /// The first marker's pose that puts this pose's marker at `target`.
    pub fn first_marker_target(&self, target: &DAffine3) -> DAffine3 {
        *target * self.marker_offset.inverse()
    }
}

/// Fewest distinct joint configurations a calibration accepts: fewer cannot
/// separate the base, the marker and the joints' errors.
pub const MIN_DISTINCT_POSES: usize = 10;

/// The extra input the simulator reads as the robot's temperature (deg C).
pub const TEMPERATURE_COLUMN: &str = "temperature_c";

/// Measurements of one robot in one measurement frame.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasurementSet {
    /// Names of the extra input columns, with their units (e.g. `temperature_c`).
    pub extra_names: Vec<String>,
    /// Columns of the file that could not be extra inputs (text, empty or
    /// non-finite cells), with the reason: said if a model asks for one.
    pub unreadable: Vec<(String, String)>,
    pub measurements: Vec<Measurement>,
    /// The markers' names in order of first appearance (the file's `marker`
    /// column); empty when it has none (one marker).
    pub markers: Vec<String>,
}

impl MeasurementSet {
    pub fn len(&self) -> usize {
        self.measurements.len()
    }

    pub fn is_empty(&self) -> bool {
        self.measurements.is_empty()
    }

    /// How many markers the poses were measured with.
    pub fn marker_count(&self) -> usize {
        self.markers.len().max(1)
    }

    /// Marker `k`'s name (`marker` when the file names none).
    pub fn marker_name(&self, k: usize) -> &str {
        self.markers.get(k).map_or("marker", String::as_str)
    }

    /// This set with `offsets[k]` (first marker <- marker `k`) on every pose of marker `k`.
    pub fn with_marker_offsets(&self, offsets: &[DAffine3]) -> MeasurementSet {
        let mut set = self.clone();
        for m in &mut set.measurements {
            m.marker_offset = offsets.get(m.marker).copied().unwrap_or(DAffine3::IDENTITY);
        }
        set
    }

    /// Joint count (every measurement has the same).
    pub fn dof(&self) -> usize {
        self.measurements.first().map_or(0, |m| m.q.len())
    }

    /// Whether every pose carries a measured orientation.
    pub fn has_orientation(&self) -> bool {
        !self.is_empty() && self.measurements.iter().all(|m| m.orientation.is_some())
    }

    /// This set with `sigma_m` (per axis, m) as the standard deviation of
    /// every position that carries none: the device's stated accuracy, for
    /// files that do not say it per pose. `sigma_m` must be positive and
    /// finite, and at most the 1 m a std column may hold.
    pub fn with_position_std(&self, sigma_m: f64) -> Result<MeasurementSet, String> {
        if !(sigma_m.is_finite() && sigma_m > 0.0 && sigma_m <= 1.0) {
            return Err(format!(
                "{} mm is not a device's standard deviation (above 0, at most 1000)",
                sigma_m * 1e3
            ));
        }
        let mut set = self.clone();
        for m in &mut set.measurements {
            m.position_std.get_or_insert(DVec3::splat(sigma_m));
        }
        Ok(set)
    }

    /// Whether every pose carries position standard deviations.
    pub fn has_std(&self) -> bool {
        !self.is_empty() && self.measurements.iter().all(|m| m.position_std.is_some())
    }

    /// How many different commanded joint vectors the set holds.
    pub fn distinct_configurations(&self) -> usize {
        let mut joints: Vec<&[f64]> = self.measurements.iter().map(|m| m.q.as_slice()).collect();
        joints.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        joints.dedup();
        joints.len()
    }

    /// Refuse a set no calibration can learn from: fewer than
    /// [`MIN_DISTINCT_POSES`] distinct joint configurations. `what` names it.
    pub fn check_calibratable(&self, what: &str) -> Result<(), String> {
        let distinct = self.distinct_configurations();
        if distinct < MIN_DISTINCT_POSES {
            return Err(format!(
                "{what}: {distinct} distinct joint configuration(s) among {} poses; a calibration needs at least {MIN_DISTINCT_POSES}",
                self.len()
            ));
        }
        Ok(())
    }

    /// Index of an extra input column by name.
    pub fn extra_index(&self, name: &str) -> Option<usize> {
        self.extra_names.iter().position(|n| n == name)
    }

    /// The measurements at `indices`, in that order.
    pub fn select(&self, indices: &[usize]) -> MeasurementSet {
        MeasurementSet {
            extra_names: self.extra_names.clone(),
            unreadable: self.unreadable.clone(),
            measurements: indices
                .iter()
                .map(|&i| self.measurements[i].clone())
                .collect(),
            markers: self.markers.clone(),
        }
    }
}

impl MeasurementSet {
    /// The set with its extra inputs reordered to `names` (what a model reads);
    /// columns it does not need are dropped.
    pub fn with_extras(&self, names: &[String]) -> Result<MeasurementSet, String> {
        let positions: std::collections::HashMap<&str, usize> = self
            .extra_names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let indices: Vec<usize> = names
            .iter()
            .map(|n| {
                positions.get(n.as_str()).copied().ok_or_else(|| {
                    match self.unreadable.iter().find(|(name, _)| name == n) {
                        Some((_, reason)) => {
                            format!("the model reads column `{n}`, which is unreadable: {reason}")
                        }
                        None => {
                            format!("the model reads column `{n}`, which the measurements lack")
                        }
                    }
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(MeasurementSet {
            extra_names: names.to_vec(),
            unreadable: self.unreadable.clone(),
            markers: self.markers.clone(),
            measurements: self
                .measurements
                .iter()
                .map(|m| Measurement {
                    extra: indices.iter().map(|&i| m.extra[i]).collect(),
                    ..m.clone()
                })
                .collect(),
        })
    }
}
