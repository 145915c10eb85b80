//! `gpcal.Twin`: a deliberately imperfect twin of a robot (the library's
//! `Simulator`), drawn from the same spec as `gpcal simulate`'s flags or read
//! from its truth file; measured at commanded joints, or run noise-free to
//! see where commands really land.

use gpcal_calibrate::measurement_csv::write_measurements;
use gpcal_calibrate::simulate::{
    ErrorKinds, Simulator, TwinSpec, sample_joints, stream, temperature_profile,
};
use gpcal_calibrate::truth::Truth;
use gpcal_calibrate::units::Units;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::robot::{PyRobot, matrices};
use crate::value_error;

#[pyclass(module = "gpcal._native", name = "Twin", frozen)]
pub struct PyTwin {
    twin: Simulator,
}

/// The spec of `options` (keyword arguments by field name), the library's
/// defaults for the rest.
fn spec(options: Option<&Bound<'_, PyDict>>) -> PyResult<TwinSpec> {
    let mut spec = TwinSpec::default();
    let Some(options) = options else {
        return Ok(spec);
    };
    for (key, value) in options.iter() {
        let key: String = key.extract()?;
        let bad = |e: PyErr| value_error(format!("{key}: {e}"));
        match key.as_str() {
            "errors" => {
                let text: String = value.extract().map_err(bad)?;
                spec.errors = ErrorKinds::parse(&text).map_err(value_error)?;
            }
            "noise_mm" => spec.noise_mm = value.extract().map_err(bad)?,
            "noise_deg" => spec.noise_deg = value.extract().map_err(bad)?,
            "orientation" => spec.orientation = value.extract().map_err(bad)?,
            "length_sigma_mm" => spec.length_sigma_mm = value.extract().map_err(bad)?,
            "angle_sigma_deg" => spec.angle_sigma_deg = value.extract().map_err(bad)?,
            "compliance_mrad" => spec.compliance_mrad = value.extract().map_err(bad)?,
            "gear_deg" => spec.gear_deg = value.extract().map_err(bad)?,
            "compliance_spread" => spec.compliance_spread = value.extract().map_err(bad)?,
            "gear_max_order" => spec.gear_max_order = value.extract().map_err(bad)?,
            "backlash_deg" => spec.backlash_deg = value.extract().map_err(bad)?,
            "payload_kg" => spec.payload_kg = value.extract().map_err(bad)?,
            "marker_mm" => spec.marker_mm = value.extract().map_err(bad)?,
            "markers" => spec.markers = value.extract().map_err(bad)?,
            "seed" => spec.seed = value.extract().map_err(bad)?,
            other => {
                return Err(value_error(format!(
                    "{other}: not a twin setting (errors, noise_mm, noise_deg, orientation, length_sigma_mm, angle_sigma_deg, compliance_mrad, compliance_spread, gear_deg, gear_max_order, backlash_deg, payload_kg, marker_mm, markers, seed)"
                )));
            }
        }
    }
    Ok(spec)
}

/// Joint rows of `q` (N x dof), finite.
fn joint_rows(q: &PyReadonlyArray2<'_, f64>, dof: usize) -> PyResult<Vec<Vec<f64>>> {
    let view = q.as_array();
    if view.ncols() != dof {
        return Err(value_error(format!(
            "q must be (N, {dof}), got {:?}",
            view.shape()
        )));
    }
    if let Some(((r, c), v)) = view.indexed_iter().find(|(_, v)| !v.is_finite()) {
        return Err(value_error(format!(
            "q[{r}, {c}] is {v}, not a finite number"
        )));
    }
    Ok(view.rows().into_iter().map(|r| r.to_vec()).collect())
}

#[pymethods]
impl PyTwin {
    /// A twin of `robot` drawn from `options` (see `gpcal.Twin`).
    #[new]
    #[pyo3(signature = (robot, options=None))]
    fn new(robot: &PyRobot, options: Option<&Bound<'_, PyDict>>) -> PyResult<PyTwin> {
        let options = spec(options)?.options(&robot.robot).map_err(value_error)?;
        let twin = Simulator::new(&robot.robot, &options);
        twin.truth()
            .check_sizes()
            .map_err(|e| value_error(format!("the twin drawn from these settings: {e}")))?;
        Ok(PyTwin { twin })
    }

    /// The twin a truth file's text describes (`gpcal simulate --save-truth`).
    #[staticmethod]
    #[pyo3(signature = (text, label="the truth"))]
    fn from_truth(text: &str, label: &str) -> PyResult<PyTwin> {
        let truth = Truth::from_toml(text, label).map_err(value_error)?;
        let twin = Simulator::from_truth(truth, label).map_err(value_error)?;
        Ok(PyTwin { twin })
    }

    /// The hidden errors as the truth file's TOML.
    fn truth_toml(&self) -> String {
        self.twin.truth().to_toml()
    }

    /// The nominal robot the twin deviates from.
    #[getter]
    fn nominal(&self) -> PyRobot {
        PyRobot {
            robot: self.twin.nominal().clone(),
        }
    }

    /// The markers' names (empty for a single marker).
    #[getter]
    fn markers(&self) -> Vec<String> {
        self.twin
            .truth()
            .markers
            .iter()
            .map(|m| m.name.clone())
            .collect()
    }

    /// Whether the twin's links grow with temperature.
    #[getter]
    fn thermal(&self) -> bool {
        self.twin.truth().thermal.is_some()
    }

    /// `n` random commanded joint vectors, as `gpcal simulate --poses n
    /// --seed seed` draws them (within limits, tool above the base plane,
    /// away from singularities), and their temperatures (deg C).
    #[pyo3(signature = (n, seed=1))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        if n == 0 {
            return Err(value_error("poses must be at least 1"));
        }
        let nominal = self.twin.nominal();
        let joints = sample_joints(nominal, n, &mut stream(seed, 100)).map_err(value_error)?;
        let temperatures = self.temperatures(n, seed);
        let q = Array2::from_shape_fn((n, nominal.dof()), |(i, j)| joints[i][j]);
        Ok((
            q.into_pyarray(py).into_any(),
            temperatures.into_pyarray(py).into_any(),
        ))
    }

    /// The temperatures (deg C) of `n` poses measured one after another, as
    /// `gpcal simulate` has them: a warm-up drift with thermal errors, the
    /// reference temperature without.
    #[pyo3(signature = (n, seed=1))]
    fn temperatures(&self, n: usize, seed: u64) -> Vec<f64> {
        let thermal = self.twin.truth().thermal;
        temperature_profile(
            n,
            thermal.is_some(),
            thermal.map_or(20.0, |t| t.reference_c),
            seed,
        )
    }

    /// Measurements of the twin commanded `q` (N x dof) at `temperatures`
    /// (N, deg C), with the tracker's noise from `seed`: a dict of arrays
    /// (one row per pose and marker) and the measurement CSV's text as
    /// `gpcal simulate` writes it.
    #[pyo3(signature = (q, temperatures, seed=1))]
    fn measure<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        temperatures: PyReadonlyArray1<'py, f64>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let nominal = self.twin.nominal();
        let joints = joint_rows(&q, nominal.dof())?;
        let temperatures = temperatures.as_array().to_vec();
        if temperatures.len() != joints.len() || temperatures.iter().any(|t| !t.is_finite()) {
            return Err(value_error(format!(
                "temperatures must be {} finite numbers, one per row of q",
                joints.len()
            )));
        }
        let set = py
            .detach(|| self.twin.measure(&joints, &temperatures, seed))
            .map_err(value_error)?;
        let out = PyDict::new(py);
        let m = &set.measurements;
        let dof = nominal.dof();
        out.set_item(
            "q",
            Array2::from_shape_fn((m.len(), dof), |(i, j)| m[i].q[j]).into_pyarray(py),
        )?;
        out.set_item(
            "positions",
            Array2::from_shape_fn((m.len(), 3), |(i, k)| m[i].position[k]).into_pyarray(py),
        )?;
        let orientations = m.iter().all(|x| x.orientation.is_some()).then(|| {
            Array3::from_shape_fn((m.len(), 3, 3), |(i, r, c)| {
                m[i].orientation.expect("checked").col(c)[r]
            })
            .into_pyarray(py)
        });
        out.set_item("orientations", orientations)?;
        let std = m.iter().all(|x| x.position_std.is_some()).then(|| {
            Array2::from_shape_fn((m.len(), 3), |(i, k)| {
                m[i].position_std.expect("checked")[k]
            })
            .into_pyarray(py)
        });
        out.set_item("std", std)?;
        let markers: Option<Vec<String>> = (!set.markers.is_empty())
            .then(|| m.iter().map(|x| set.markers[x.marker].clone()).collect());
        out.set_item("markers", markers)?;
        let temperature: Vec<f64> = m.iter().map(|x| x.extra[0]).collect();
        out.set_item("temperatures", temperature.into_pyarray(py))?;
        out.set_item(
            "csv",
            write_measurements(&set, &nominal.joint_kinds(), Units::default()),
        )?;
        Ok(out)
    }

    /// Where the twin really takes its tool (`point="tool"`) or a marker
    /// (`point="marker"`, `marker` naming one of several) when commanded `q`
    /// (N x dof) at `temperature` (deg C): noise-free N x 4 x 4 poses in the
    /// measurement frame, gear, compliance and thermal errors included.
    #[pyo3(signature = (q, point="marker", marker=None, temperature=20.0))]
    fn reached<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        point: &str,
        marker: Option<&str>,
        temperature: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let joints = joint_rows(&q, self.twin.nominal().dof())?;
        let names = self.markers();
        let k = match (point, marker) {
            ("marker", None) => 0,
            ("marker", Some(name)) => names.iter().position(|n| n == name).ok_or_else(|| {
                value_error(format!(
                    "marker `{name}`: the twin's markers are {}",
                    if names.is_empty() {
                        "one, unnamed".to_string()
                    } else {
                        names.join(", ")
                    }
                ))
            })?,
            ("tool", None) => usize::MAX,
            ("tool", Some(_)) => return Err(value_error("marker: only with point=\"marker\"")),
            (other, _) => {
                return Err(value_error(format!(
                    "point: `{other}` is not tool or marker"
                )));
            }
        };
        if !temperature.is_finite() {
            return Err(value_error("temperature must be a finite number"));
        }
        let poses = py
            .detach(|| {
                joints
                    .iter()
                    .map(|q| match k {
                        usize::MAX => self.twin.reached_tool(q, temperature),
                        k => self.twin.reached_marker(q, temperature, k),
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .map_err(value_error)?;
        Ok(matrices(&poses).into_pyarray(py).into_any())
    }
}
