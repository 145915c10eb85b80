//! The robot cell around a calibration. The measurement device sees a
//! marker on the flange, in its own frame; the programs a robot runs are
//! written for its tool (TCP), in the robot's frame. A [`Cell`] keeps the
//! three apart: the calibrated robot as its description has it (own base,
//! the user's tool), where the device's frame is, and where the marker is.
//!
//! ```text
//! device <-measurement_from_robot- robot frame <-base- joints(q) -> flange -tool-> TCP
//!                                                                       \-marker-> marker
//! ```

use glam::DAffine3;
use gpcal_kinematics::Robot;

use crate::measurement::MeasurementSet;

/// The frame targets are given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum TargetFrame {
    /// The robot's frame (its description's, where `gpcal fk` answers and
    /// offline programs live).
    Robot,
    /// The measurement device's frame the model was calibrated in.
    Measurement,
}

/// The point on the robot a target is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum TargetPoint {
    /// The tool (TCP) of the robot description.
    Tool,
    /// The marker the measurements were taken with.
    Marker,
}

/// A calibrated robot in its cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The calibrated robot in its own frame: the description's base and tool
    /// (the calibration cannot see the world, and never measured the tool).
    pub robot: Robot,
    /// Device frame <- robot frame: everything the calibration found about
    /// where the robot stands.
    pub measurement_from_robot: DAffine3,
    /// Flange <- marker: the point (and, with orientation, frame) measured
    /// (the first, when the device measured several).
    pub marker: DAffine3,
    /// Every marker by name when the device measured several (the first is
    /// `marker`); empty for one.
    pub markers: Vec<(String, DAffine3)>,
}

impl Cell {
    /// The cell of a chain identified in the device's frame (`measured`: its
    /// base places the robot in the device's frame, its tool is the marker),
    /// with `nominal`'s base and tool.
    pub fn from_measured(nominal: &Robot, measured: &Robot) -> Cell {
        let mut robot = measured.clone();
        robot.base = nominal.base;
        robot.tool = nominal.tool;
        Cell {
            measurement_from_robot: measured.base * nominal.base.inverse(),
            marker: measured.tool,
            markers: Vec::new(),
            robot,
        }
    }

    /// This cell with several markers: `names[k]` at `frames[k]` (flange <-
    /// marker; the first is the measured chain's tool). One name or none
    /// leaves the cell as it was.
    pub fn with_markers(mut self, names: &[String], frames: &[DAffine3]) -> Cell {
        if names.len() > 1 {
            self.markers = names.iter().cloned().zip(frames.iter().copied()).collect();
        }
        self
    }

    /// The first marker's frame <- each marker a pose of `set` names, by name
    /// (what [`MeasurementSet::with_marker_offsets`] takes). Refused when the
    /// data and the cell do not name the same markers.
    ///
    /// [`MeasurementSet::with_marker_offsets`]: crate::measurement::MeasurementSet::with_marker_offsets
    pub fn marker_offsets_for(&self, set: &MeasurementSet) -> Result<Vec<DAffine3>, String> {
        let known: Vec<&str> = self.markers.iter().map(|(n, _)| n.as_str()).collect();
        match (set.markers.is_empty(), self.markers.is_empty()) {
            (true, true) => return Ok(vec![DAffine3::IDENTITY]),
            (true, false) => {
                return Err(format!(
                    "the model was calibrated with markers {}: the data needs a `marker` column naming which",
                    known.join(", ")
                ));
            }
            _ => {}
        }
        set.markers
            .iter()
            .map(|name| {
                if self.markers.is_empty() {
                    // One marker calibrated: a file naming it by one name still fits.
                    return if set.markers.len() == 1 {
                        Ok(DAffine3::IDENTITY)
                    } else {
                        Err(format!(
                            "the data names markers {} but the model was calibrated with one",
                            set.markers.join(", ")
                        ))
                    };
                }
                self.marker_offset(name)
            })
            .collect()
    }

    /// The first marker's frame <- the marker named `name`.
    pub fn marker_offset(&self, name: &str) -> Result<DAffine3, String> {
        let known: Vec<&str> = self.markers.iter().map(|(n, _)| n.as_str()).collect();
        if known.is_empty() {
            return Err(format!(
                "marker `{name}`: the model was calibrated with one unnamed marker"
            ));
        }
        self.markers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, frame)| self.marker.inverse() * *frame)
            .ok_or_else(|| {
                format!(
                    "marker `{name}` is not one the model was calibrated with ({})",
                    known.join(", ")
                )
            })
    }

    /// The chain as the device sees it: based in its frame, the marker as tool.
    pub fn measured_robot(&self) -> Robot {
        self.as_measured(&self.robot)
    }

    /// `robot` (another model of the same arm, e.g. the nominal one) seen as
    /// this cell's device sees it.
    pub fn as_measured(&self, robot: &Robot) -> Robot {
        let mut seen = robot.clone();
        seen.base = self.measurement_from_robot * robot.base;
        seen.tool = self.marker;
        seen
    }

    /// The marker pose in the device's frame that puts `point` at `target`
    /// (given in `frame`): the flange is rigid, so a tool pose fixes the
    /// marker's.
    pub fn marker_target(
        &self,
        target: &DAffine3,
        frame: TargetFrame,
        point: TargetPoint,
    ) -> DAffine3 {
        let in_device = match frame {
            TargetFrame::Robot => self.measurement_from_robot * *target,
            TargetFrame::Measurement => *target,
        };
        match point {
            TargetPoint::Tool => in_device * self.robot.tool.inverse() * self.marker,
            TargetPoint::Marker => in_device,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DVec3};
    use gpcal_kinematics::builtin;

    fn frame(x: f64, y: f64, z: f64, turn: f64) -> DAffine3 {
        DAffine3 {
            matrix3: DMat3::from_euler(glam::EulerRot::ZYX, turn, 0.3 * turn, -0.5 * turn),
            translation: DVec3::new(x, y, z),
        }
    }

    #[test]
    fn the_measured_chain_round_trips_and_tool_targets_put_the_tool_there() {
        let mut nominal = builtin("irb140").unwrap();
        nominal.base = frame(0.2, -0.1, 0.4, 0.7);
        nominal.tool = frame(0.0, 0.03, 0.12, 0.4);
        let mut measured = nominal.clone();
        measured.base = frame(2.1, -1.3, 0.2, -1.1) * nominal.base;
        measured.tool = frame(0.05, -0.02, 0.04, 0.0);
        let cell = Cell::from_measured(&nominal, &measured);
        assert_eq!(cell.robot.tool, nominal.tool);
        assert_eq!(cell.robot.base, nominal.base);
        let back = cell.measured_robot();
        assert!(back.base.abs_diff_eq(measured.base, 1e-12));
        assert_eq!(back.tool, measured.tool);

        let q = [0.3, -0.4, 0.5, 0.2, -0.7, 1.1];
        let tcp = cell.robot.fk(&q).unwrap();
        let marker = back.fk(&q).unwrap();
        for (target, frame) in [
            (tcp, TargetFrame::Robot),
            (cell.measurement_from_robot * tcp, TargetFrame::Measurement),
        ] {
            let got = cell.marker_target(&target, frame, TargetPoint::Tool);
            assert!(got.abs_diff_eq(marker, 1e-12), "{frame:?}");
        }
        let got = cell.marker_target(&marker, TargetFrame::Measurement, TargetPoint::Marker);
        assert_eq!(got, marker);
    }
}
