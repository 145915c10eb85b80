//! The inputs an evolved correction may read: joint angles, their sines and
//! cosines, the nominal model's gravity torque on each joint (the signature of
//! compliance, so a correction can read as stiffness times torque), per joint
//! the geometric sensitivities of [`crate::sensitivity`] (so a correction can
//! read as parameter errors), and the measurement set's extra inputs
//! (temperature, payload).
//!
//! Every input but the sensitivities is the same for each output's program;
//! with sensitivities on, joint `j`'s program reads joint `j`'s share.

use gpcal_kinematics::Robot;

use crate::error::CalibrateError;
use crate::gravity::MassModel;
use crate::sensitivity::Sensitivities;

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
    /// Per joint, the joint correction per unit error of each geometric
    /// parameter (inverse layers only; different for each joint's program).
    pub sensitivity: bool,
    pub extra: bool,
}

impl Default for FeatureSpec {
    fn default() -> Self {
        FeatureSpec {
            joints: true,
            trig: true,
            torque: true,
            deflection: true,
            sensitivity: true,
            extra: true,
        }
    }
}

impl FeatureSpec {
    /// Parses `joints,trig,torque,deflection,sensitivity,extra` (any non-empty subset).
    pub fn parse(text: &str) -> Result<FeatureSpec, CalibrateError> {
        let mut spec = FeatureSpec {
            joints: false,
            trig: false,
            torque: false,
            deflection: false,
            sensitivity: false,
            extra: false,
        };
        const KNOWN: [&str; 6] = [
            "joints",
            "trig",
            "torque",
            "deflection",
            "sensitivity",
            "extra",
        ];
        let chosen = gpcal_table::lists::choices(text, &KNOWN, "GP input")
            .map_err(CalibrateError::Options)?;
        for word in chosen {
            match word {
                "joints" => spec.joints = true,
                "trig" => spec.trig = true,
                "torque" => spec.torque = true,
                "deflection" => spec.deflection = true,
                "sensitivity" => spec.sensitivity = true,
                _ => spec.extra = true,
            }
        }
        if !(spec.joints
            || spec.trig
            || spec.torque
            || spec.deflection
            || spec.sensitivity
            || spec.extra)
        {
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
            (self.sensitivity, "sensitivity"),
            (self.extra, "extra"),
        ] {
            if on {
                words.push(word);
            }
        }
        words.join(",")
    }
}

/// The chain features are computed on: `nominal`'s links and masses with
/// `base`'s tool point (the registered or calibrated marker). Sensitivities
/// and deflections are those of the point that was measured: at the flange
/// they miss every rotation error's lever arm to the marker (measured on a
/// simulated Puma 560 with a 100 mm marker: a linear fit to the flange's
/// sensitivities left 0.17 mm of purely geometric error, to the marker's
/// 0.03). Torques are unaffected: the marker carries no mass, and the base
/// stays the nominal one, since gravity and forward corrections live in the
/// robot's base frame.
pub fn measured_chain(nominal: &Robot, base: &Robot) -> Robot {
    let mut chain = nominal.clone();
    chain.tool = base.tool;
    chain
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
    /// Present when `spec.sensitivity`.
    pub sensitivities: Option<Sensitivities>,
}

impl Features {
    pub fn new(spec: FeatureSpec, robot: &Robot, extra_names: &[String]) -> Features {
        let masses = MassModel::for_robot(robot);
        // Without masses the gravity inputs would be zeros: leave them out.
        let mut spec = spec;
        if !masses.any() {
            spec.torque = false;
            spec.deflection = false;
        }
        Features {
            spec,
            dof: robot.dof(),
            extra_names: if spec.extra {
                extra_names.to_vec()
            } else {
                Vec::new()
            },
            robot: robot.clone(),
            masses,
            sensitivities: spec.sensitivity.then(|| Sensitivities::new(robot)),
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
        if let Some(s) = &self.sensitivities {
            names.extend(s.names());
        }
        names
    }

    /// Whether each joint's program reads its own inputs (sensitivities on).
    pub fn per_joint(&self) -> bool {
        self.sensitivities.is_some()
    }

    /// The inputs every program shares at joints `q` with the pose's extra
    /// inputs (in the set's order): every column of [`names`](Self::names)
    /// but the sensitivities, which [`rows`](Self::rows) adds per joint.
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

    /// Every program's full row at joints `q`: one shared row, or with
    /// sensitivities one row per joint.
    pub fn rows(&self, q: &[f64], extra: &[f64]) -> Vec<Vec<f64>> {
        let mut shared = Vec::new();
        self.row(q, extra, &mut shared);
        let Some(s) = &self.sensitivities else {
            return vec![shared];
        };
        s.joint_shares(&self.robot, q)
            .into_iter()
            .map(|own| [&shared[..], &own[..]].concat())
            .collect()
    }

    /// Column-major features for many poses: one shared table, or with
    /// sensitivities one per joint (outer index).
    pub fn columns(&self, rows: &[PoseInputs]) -> Vec<Vec<Vec<f64>>> {
        let width = self.names().len();
        let tables = if self.per_joint() { self.dof } else { 1 };
        let mut columns = vec![vec![Vec::with_capacity(rows.len()); width]; tables];
        for (q, extra) in rows {
            for (table, row) in columns.iter_mut().zip(self.rows(q, extra)) {
                for (column, v) in table.iter_mut().zip(row) {
                    column.push(v);
                }
            }
        }
        columns
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn gravity_inputs_are_left_out_without_masses() {
        let mut robot = gpcal_kinematics::builtin("ur10").unwrap();
        let spec = FeatureSpec::parse("joints,torque,deflection").unwrap();
        assert!(Features::new(spec, &robot, &[]).spec.torque);
        robot.masses = Default::default();
        let bare = Features::new(spec, &robot, &[]);
        assert!(!bare.spec.torque && !bare.spec.deflection);
        assert_eq!(bare.names().len(), robot.dof());
    }

    use super::*;
    use glam::{DAffine3, DVec3};

    /// Residual marker error after each joint's shares undo a small geometric
    /// error of the marked robot, relative to the error before.
    fn left_after_shares(features: &Features, marked: &Robot) -> f64 {
        let s = features.sensitivities.as_ref().unwrap();
        let q = [0.3, -0.7, 0.4, 1.1, -0.5, 0.9];
        let deltas: Vec<f64> = (0..s.len())
            .map(|k| 1e-4 * (k as f64 * 1.7).sin())
            .collect();
        let wrong = crate::params::apply(marked, s.parameters(), &deltas);
        let own = s.len();
        let dq: Vec<f64> = features
            .rows(&q, &[])
            .iter()
            .map(|row| {
                -row[row.len() - own..]
                    .iter()
                    .zip(&deltas)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
            })
            .collect();
        let corrected: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
        let target = marked.fk(&q).unwrap().translation;
        let before = (wrong.fk(&q).unwrap().translation - target).length();
        (wrong.fk(&corrected).unwrap().translation - target).length() / before
    }

    #[test]
    fn sensitivities_are_those_of_the_marker() {
        let nominal = gpcal_kinematics::builtin("puma560").unwrap();
        let mut marked = nominal.clone();
        marked.tool = DAffine3::from_translation(DVec3::new(0.02, -0.03, 0.1));
        let spec = FeatureSpec::default();
        let at_marker = Features::new(spec, &measured_chain(&nominal, &marked), &[]);
        let at_flange = Features::new(spec, &nominal, &[]);
        let (marker, flange) = (
            left_after_shares(&at_marker, &marked),
            left_after_shares(&at_flange, &marked),
        );
        assert!(marker < 0.01, "marker shares leave {marker} of the error");
        assert!(flange > 0.1, "flange shares leave {flange} of the error");
    }
}
