//! What every calibrated model is to the rest of the crate: something that
//! predicts where the robot goes and chooses the joints to reach a target.
//! Plain robots are models; the evolved layers implement it over them.

use glam::DAffine3;
use gpcal_kinematics::Robot;
use gpcal_kinematics::ik::numeric::{Options, solve};

use crate::measurement::Measurement;

/// A model of the real robot that predicts where it goes and chooses joints to reach a target.
pub trait PoseModel: Sync {
    /// Predicted tool pose in the measurement frame when `m.q` is commanded
    /// (with `m`'s extra inputs).
    fn predict(&self, m: &Measurement) -> Option<DAffine3>;
    /// The joints this model commands to reach `target`, starting from `m.q`.
    fn command(&self, target: &DAffine3, m: &Measurement) -> Option<Vec<f64>>;
    /// [`command`](Self::command) for many targets, in parallel. Evolved
    /// layers override it to run each program once over the whole batch.
    fn commands(&self, jobs: &[(DAffine3, Measurement)]) -> Vec<Option<Vec<f64>>> {
        use rayon::prelude::*;
        jobs.par_iter().map(|(t, m)| self.command(t, m)).collect()
    }
}

/// A plain kinematic model (nominal or parametric): fk to predict, numeric IK to command.
impl PoseModel for Robot {
    fn predict(&self, m: &Measurement) -> Option<DAffine3> {
        self.fk(&m.q).ok()
    }

    fn command(&self, target: &DAffine3, m: &Measurement) -> Option<Vec<f64>> {
        solve(self, target, &m.q, &Options::default()).ok()
    }
}

/// A borrowed model is a model (so a fitted method lends its layers out).
impl<M: PoseModel + ?Sized> PoseModel for &M {
    fn predict(&self, m: &Measurement) -> Option<DAffine3> {
        (**self).predict(m)
    }

    fn command(&self, target: &DAffine3, m: &Measurement) -> Option<Vec<f64>> {
        (**self).command(target, m)
    }

    fn commands(&self, jobs: &[(DAffine3, Measurement)]) -> Vec<Option<Vec<f64>>> {
        (**self).commands(jobs)
    }
}

/// A robot lent as a model.
pub struct RobotModel<'a> {
    pub robot: &'a Robot,
}

impl PoseModel for RobotModel<'_> {
    fn predict(&self, m: &Measurement) -> Option<DAffine3> {
        self.robot.predict(m)
    }

    fn command(&self, target: &DAffine3, m: &Measurement) -> Option<Vec<f64>> {
        self.robot.command(target, m)
    }
}
