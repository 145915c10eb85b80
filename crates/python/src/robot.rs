//! `gpcal.Robot`: a robot description (built-in, TOML or URDF) with forward
//! and inverse kinematics and Jacobians vectorised over NumPy arrays. Every
//! number comes from `gpcal_kinematics`, the functions the CLI calls.

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::Robot;
use numpy::ndarray::{Array2, Array3, ArrayView2};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::value_error;

#[pyclass(module = "gpcal._native", name = "Robot", frozen)]
#[derive(Clone)]
pub struct PyRobot {
    pub robot: Robot,
}

/// `rows x 4 x 4` homogeneous matrices of `poses`.
pub fn matrices(poses: &[DAffine3]) -> Array3<f64> {
    Array3::from_shape_fn((poses.len(), 4, 4), |(i, r, c)| {
        let p = &poses[i];
        match (r, c) {
            (3, 3) => 1.0,
            (3, _) => 0.0,
            (_, 3) => p.translation[r],
            _ => p.matrix3.col(c)[r],
        }
    })
}

/// One pose's array for one input (`single`), else the whole stack.
fn one_or_all<'py>(py: Python<'py>, stack: Array3<f64>, single: bool) -> Bound<'py, PyAny> {
    if single {
        stack
            .index_axis_move(numpy::ndarray::Axis(0), 0)
            .into_pyarray(py)
            .into_any()
    } else {
        stack.into_pyarray(py).into_any()
    }
}

/// Each `4 x 4` matrix of `m` (rows x 4 x 4) as a pose; the rotation must be one.
pub fn poses(m: &numpy::ndarray::ArrayView3<'_, f64>) -> PyResult<Vec<DAffine3>> {
    (0..m.shape()[0])
        .map(|i| {
            let at = |r: usize, c: usize| m[[i, r, c]];
            if let Some((r, c)) = (0..4)
                .flat_map(|r| (0..4).map(move |c| (r, c)))
                .find(|&(r, c)| !at(r, c).is_finite())
            {
                return Err(value_error(format!("pose {i}: [{r}, {c}] is not finite")));
            }
            let rotation = DMat3::from_cols(
                DVec3::new(at(0, 0), at(1, 0), at(2, 0)),
                DVec3::new(at(0, 1), at(1, 1), at(2, 1)),
                DVec3::new(at(0, 2), at(1, 2), at(2, 2)),
            );
            let orthonormal = (rotation.transpose() * rotation).abs_diff_eq(DMat3::IDENTITY, 1e-6)
                && (rotation.determinant() - 1.0).abs() < 1e-6;
            if !orthonormal {
                return Err(value_error(format!(
                    "pose {i}: the upper 3 x 3 is not a rotation"
                )));
            }
            Ok(DAffine3 {
                matrix3: rotation,
                translation: DVec3::new(at(0, 3), at(1, 3), at(2, 3)),
            })
        })
        .collect()
}

impl PyRobot {
    /// `q` as rows of joint vectors (one row for a 1-d array), checked.
    fn joint_rows(&self, q: &PyReadonlyArrayDyn<'_, f64>) -> PyResult<(Array2<f64>, bool)> {
        let dof = self.robot.dof();
        let single = q.ndim() == 1;
        let view = q.as_array();
        let rows = match (q.ndim(), view.shape()) {
            (1, [n]) if *n == dof => view.to_shape((1, dof)).map_err(value_error)?.to_owned(),
            (2, [_, n]) if *n == dof => view
                .to_shape((view.shape()[0], dof))
                .map_err(value_error)?
                .to_owned(),
            _ => {
                return Err(value_error(format!(
                    "q must be ({dof},) or (N, {dof}) for {}, got shape {:?}",
                    self.robot.name,
                    view.shape()
                )));
            }
        };
        if let Some(((r, c), v)) = rows.indexed_iter().find(|(_, v)| !v.is_finite()) {
            return Err(value_error(format!(
                "q[{r}, {c}] is {v}, not a finite number"
            )));
        }
        Ok((rows, single))
    }
}

/// Closed-form solutions as Python sees them: (q, configuration label).
fn labelled(solutions: Vec<gpcal_kinematics::ik::Solution>) -> Vec<(Vec<f64>, String)> {
    solutions
        .into_iter()
        .map(|s| (s.q.into_vec(), s.configuration.label()))
        .collect()
}

fn rows_of(a: &ArrayView2<'_, f64>) -> Vec<Vec<f64>> {
    a.rows().into_iter().map(|r| r.to_vec()).collect()
}

impl PyRobot {
    /// [`PyRobot::ik`]'s nearest solutions (see there).
    fn ik_nearest<'py>(
        &self,
        py: Python<'py>,
        pose: PyReadonlyArrayDyn<'py, f64>,
        near: Option<Vec<f64>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let dof = self.robot.dof();
        let near = near.unwrap_or_else(|| vec![0.0; dof]);
        if near.len() != dof {
            return Err(value_error(format!(
                "near has {} joints, the robot {dof}",
                near.len()
            )));
        }
        let view = pose.as_array();
        let single = pose.ndim() == 2;
        let stacked = match view.shape() {
            [4, 4] => view.to_shape((1, 4, 4)).map_err(value_error)?.to_owned(),
            [_, 4, 4] => view
                .to_shape((view.shape()[0], 4, 4))
                .map_err(value_error)?
                .to_owned(),
            other => {
                return Err(value_error(format!(
                    "pose must be (4, 4) or (N, 4, 4), got {other:?}"
                )));
            }
        };
        let targets = poses(&stacked.view())?;
        let robot = &self.robot;
        let solved: Vec<_> = py.detach(|| targets.par_iter().map(|t| robot.ik(t, &near)).collect());
        if single {
            let s = solved
                .into_iter()
                .next()
                .expect("one pose")
                .map_err(value_error)?;
            let q = s.q.into_vec().into_pyarray(py).into_any();
            return Ok((q, true.into_pyobject(py)?.to_owned().into_any()));
        }
        let mut q = Array2::from_elem((targets.len(), dof), f64::NAN);
        let mut reached = vec![false; targets.len()];
        for (i, s) in solved.into_iter().enumerate() {
            if let Ok(s) = s {
                for (j, v) in s.q.into_vec().into_iter().enumerate() {
                    q[[i, j]] = v;
                }
                reached[i] = true;
            }
        }
        Ok((
            q.into_pyarray(py).into_any(),
            reached.into_pyarray(py).into_any(),
        ))
    }
}

#[pymethods]
impl PyRobot {
    /// A built-in robot by name (`gpcal.Robot.builtins()`), or a description
    /// file (TOML, or URDF by its extension) by path.
    #[new]
    fn new(spec: &str) -> PyResult<PyRobot> {
        let robot = Robot::load(spec).map_err(value_error)?;
        Ok(PyRobot { robot })
    }

    /// A robot from TOML description text (as `gpcal robot show` prints).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<PyRobot> {
        let robot = Robot::from_toml(text, "<toml>").map_err(value_error)?;
        Ok(PyRobot { robot })
    }

    /// A robot from URDF text: the serial chain ending at `tip` (default:
    /// the only leaf).
    #[staticmethod]
    #[pyo3(signature = (text, tip=None))]
    fn from_urdf(text: &str, tip: Option<&str>) -> PyResult<PyRobot> {
        let robot = Robot::from_urdf(text, "<urdf>", tip).map_err(value_error)?;
        Ok(PyRobot { robot })
    }

    /// The built-in robots' names.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        gpcal_kinematics::BUILTIN_NAMES.to_vec()
    }

    fn to_toml(&self) -> String {
        self.robot.to_toml()
    }

    fn to_urdf(&self) -> String {
        self.robot.to_urdf()
    }

    #[getter]
    fn name(&self) -> &str {
        &self.robot.name
    }

    #[getter]
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// `revolute` or `prismatic`, per joint.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.robot
            .joint_kinds()
            .iter()
            .map(|k| match k {
                gpcal_kinematics::JointKind::Revolute => "revolute",
                gpcal_kinematics::JointKind::Prismatic => "prismatic",
            })
            .collect()
    }

    /// Joint limits as (dof, 2): lower and upper (rad or m).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let joints = &self.robot.joints;
        Array2::from_shape_fn((joints.len(), 2), |(j, k)| {
            if k == 0 {
                joints[j].limits.0
            } else {
                joints[j].limits.1
            }
        })
        .into_pyarray(py)
    }

    /// Tool poses (4 x 4, m) for joint vectors: `q` of shape (dof,) gives
    /// one pose, (N, dof) gives (N, 4, 4).
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (rows, single) = self.joint_rows(&q)?;
        let rows = rows_of(&rows.view());
        let robot = &self.robot;
        let poses: Vec<DAffine3> = py
            .detach(|| {
                rows.par_iter()
                    .map(|q| robot.fk(q))
                    .collect::<Result<_, _>>()
            })
            .map_err(value_error)?;
        let m = matrices(&poses);
        Ok(one_or_all(py, m, single))
    }

    /// Geometric Jacobians (6 x dof: linear velocity rows, then angular) at
    /// the tool point: (dof,) gives one, (N, dof) gives (N, 6, dof).
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (rows, single) = self.joint_rows(&q)?;
        let rows = rows_of(&rows.view());
        let robot = &self.robot;
        let dof = robot.dof();
        let jacobians = py
            .detach(|| {
                rows.par_iter()
                    .map(|q| robot.jacobian(q))
                    .collect::<Result<Vec<_>, _>>()
            })
            .map_err(value_error)?;
        let m = Array3::from_shape_fn((jacobians.len(), 6, dof), |(i, r, c)| {
            jacobians[i].get(r, c)
        });
        Ok(one_or_all(py, m, single))
    }

    /// Joint vectors for tool poses (4 x 4 or N x 4 x 4): per pose the
    /// solution nearest `near` (default zeros). Returns `(q, reached)`: q of
    /// shape (N, dof) (NaN where none) and a boolean mask; for one pose,
    /// `(q, True)` or a ValueError saying why none. With `all=True`, every
    /// closed-form solution instead: per pose a list of (q, configuration)
    /// (one list for one pose, a list of them for N).
    #[pyo3(signature = (pose, near=None, all=false))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        pose: PyReadonlyArrayDyn<'py, f64>,
        near: Option<Vec<f64>>,
        all: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        if all {
            let view = pose.as_array();
            return match view.shape() {
                [4, 4] => Ok(self.ik_all(pose)?.into_pyobject(py)?.into_any()),
                [n, 4, 4] => {
                    let stacked = view.to_shape((*n, 4, 4)).map_err(value_error)?.to_owned();
                    let robot = &self.robot;
                    let targets = poses(&stacked.view())?;
                    let solved: Vec<_> =
                        py.detach(|| targets.par_iter().map(|t| robot.ik_all(t)).collect());
                    let mut out = Vec::with_capacity(solved.len());
                    for (i, s) in solved.into_iter().enumerate() {
                        let s = s.map_err(|e| value_error(format!("pose {i}: {e}")))?;
                        out.push(labelled(s));
                    }
                    Ok(out.into_pyobject(py)?.into_any())
                }
                other => Err(value_error(format!(
                    "pose must be (4, 4) or (N, 4, 4), got {other:?}"
                ))),
            };
        }
        let (q, reached) = self.ik_nearest(py, pose, near)?;
        Ok((q, reached).into_pyobject(py)?.into_any())
    }

    /// Every closed-form solution for one pose: a list of (q, configuration).
    fn ik_all<'py>(&self, pose: PyReadonlyArrayDyn<'py, f64>) -> PyResult<Vec<(Vec<f64>, String)>> {
        let view = pose.as_array();
        if view.shape() != [4, 4] {
            return Err(value_error(format!(
                "pose must be (4, 4), got {:?}",
                view.shape()
            )));
        }
        let stacked = view.to_shape((1, 4, 4)).map_err(value_error)?.to_owned();
        let target = poses(&stacked.view())?.remove(0);
        Ok(labelled(self.robot.ik_all(&target).map_err(value_error)?))
    }

    fn __repr__(&self) -> String {
        format!(
            "gpcal.Robot({:?}, dof={})",
            self.robot.name,
            self.robot.dof()
        )
    }

    /// Pickles as its TOML description.
    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, (String,))> {
        let from_toml = py.get_type::<PyRobot>().getattr("from_toml")?.unbind();
        Ok((from_toml, (self.robot.to_toml(),)))
    }
}
