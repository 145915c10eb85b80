//! The inputs an evolved correction may read: joint angles, their sines and
//! cosines, the nominal model's gravity torque on each joint (the signature of
//! compliance, so a correction can read as stiffness times torque), and the
//! measurement set's extra inputs (temperature, payload).

use gpcal_kinematics::Robot;

use crate::error::CalibrateError;
use crate::gravity::MassModel;

/// Which inputs to offer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FeatureSpec {
    pub joints: bool,
    pub trig: bool,
    pub torque: bool,
    /// Per joint j and axis, the tool displacement `J_p[axis][j] * tau_j` the
    /// joint's gravity torque causes per unit compliance (robot base frame): a
    /// forward correction reads compliance as a sum of these over stiffnesses.
    pub deflection: bool,
    pub extra: bool,
}

impl Default for FeatureSpec {
    fn default() -> Self {
        FeatureSpec {
            joints: true,
            trig: true,
            torque: true,
            deflection: true,
            extra: true,
        }
    }
}

impl FeatureSpec {
    /// Parses `joints,trig,torque,extra` (any non-empty subset).
    pub fn parse(text: &str) -> Result<FeatureSpec, CalibrateError> {
        let mut spec = FeatureSpec {
            joints: false,
            trig: false,
            torque: false,
            deflection: false,
            extra: false,
        };
        for word in text.split(',').map(str::trim).filter(|w| !w.is_empty()) {
            match word {
                "joints" => spec.joints = true,
                "trig" => spec.trig = true,
                "torque" => spec.torque = true,
                "deflection" => spec.deflection = true,
                "extra" => spec.extra = true,
                other => {
                    return Err(CalibrateError::Options(format!(
                        "unknown GP input `{other}` (choose from joints, trig, torque, deflection, extra)"
                    )));
                }
            }
        }
        if !(spec.joints || spec.trig || spec.torque || spec.deflection || spec.extra) {
            return Err(CalibrateError::Options("no GP inputs chosen".into()));
        }
        Ok(spec)
    }

    pub fn describe(&self) -> String {
        let mut words = Vec::new();
        for (on, word) in [
            (self.joints, "joints"),
            (self.trig, "trig"),
            (self.torque, "torque"),
            (self.deflection, "deflection"),
            (self.extra, "extra"),
        ] {
            if on {
                words.push(word);
            }
        }
        words.join(",")
    }
}

/// The joints a correction is evaluated at, and the pose's extra inputs.
pub type PoseInputs = (Vec<f64>, Vec<f64>);

/// Builds feature rows for one robot and measurement layout.
#[derive(Clone, Debug)]
pub struct Features {
    pub spec: FeatureSpec,
    pub dof: usize,
    pub extra_names: Vec<String>,
    /// The nominal chain and masses the torques are computed on.
    pub robot: Robot,
    pub masses: MassModel,
}

impl Features {
    pub fn new(spec: FeatureSpec, robot: &Robot, extra_names: &[String]) -> Features {
        Features {
            spec,
            dof: robot.dof(),
            extra_names: if spec.extra {
                extra_names.to_vec()
            } else {
                Vec::new()
            },
            robot: robot.clone(),
            masses: MassModel::for_robot(robot),
        }
    }

    /// Column names (variables of the evolved programs): `q1, sin_q1, cos_q1, tau1, temperature_c, ...`.
    pub fn names(&self) -> Vec<String> {
        let mut names = Vec::new();
        let n = self.dof;
        if self.spec.joints {
            names.extend((1..=n).map(|i| format!("q{i}")));
        }
        if self.spec.trig {
            for i in 1..=n {
                names.push(format!("sin_q{i}"));
                names.push(format!("cos_q{i}"));
            }
        }
        if self.spec.torque {
            names.extend((1..=n).map(|i| format!("tau{i}")));
        }
        if self.spec.deflection {
            for axis in ["x", "y", "z"] {
                names.extend((1..=n).map(|i| format!("defl{axis}{i}")));
            }
        }
        names.extend(self.extra_names.iter().cloned());
        names
    }

    /// One row at joints `q` with the pose's extra inputs (in the set's order).
    pub fn row(&self, q: &[f64], extra: &[f64], out: &mut Vec<f64>) {
        out.clear();
        if self.spec.joints {
            out.extend_from_slice(q);
        }
        if self.spec.trig {
            for v in q {
                let (s, c) = v.sin_cos();
                out.push(s);
                out.push(c);
            }
        }
        if self.spec.torque || self.spec.deflection {
            let torques = self.masses.gravity_torques(&self.robot, q);
            if self.spec.torque {
                out.extend(&torques);
            }
            if self.spec.deflection {
                let jacobian = self.robot.jacobian(q).ok();
                for axis in 0..3 {
                    out.extend(
                        torques.iter().enumerate().map(|(j, t)| {
                            jacobian.as_ref().map_or(0.0, |m| m.columns[j][axis] * t)
                        }),
                    );
                }
            }
        }
        if self.spec.extra {
            out.extend(extra.iter().take(self.extra_names.len()));
        }
    }

    /// Column-major features for many poses.
    pub fn columns(&self, rows: &[PoseInputs]) -> Vec<Vec<f64>> {
        let width = self.names().len();
        let mut columns = vec![Vec::with_capacity(rows.len()); width];
        let mut row = Vec::with_capacity(width);
        for (q, extra) in rows {
            self.row(q, extra, &mut row);
            for (column, v) in columns.iter_mut().zip(&row) {
                column.push(*v);
            }
        }
        columns
    }
}
