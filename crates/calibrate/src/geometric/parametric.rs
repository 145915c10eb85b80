//! Conventional parametric calibration, the baseline every GP result must beat:
//! register the measurement frame, then identify deviations of the geometric
//! parameters by Levenberg-Marquardt on the measured positions (and
//! orientations), fixing what the pose set cannot tell apart.

use glam::{DAffine3, DVec3};
use gpcal_kinematics::Robot;
use gpcal_kinematics::ik::numeric::rotation_vector;
use nalgebra::DMatrix;

use crate::error::CalibrateError;
use crate::identifiability::{Identifiability, analyse};
use crate::joint_errors::{self, JointErrorBasis, TERMS};
use crate::lm::{LmOptions, central_difference_jacobian, levenberg_marquardt};
use crate::measurement::MeasurementSet;
use crate::params::{self, Parameter, Part};
use crate::registration::register;

/// Position error that counts as one unit of residual when the file gives no
/// standard deviations (a laser tracker's typical 0.01 mm).
const DEFAULT_STD_M: f64 = 1e-5;

/// What to identify.
#[derive(Clone, Debug)]
pub struct ParametricOptions {
    /// Identify the chain's geometry; `false` fits only base and tool (the
    /// registered nominal model).
    pub geometry: bool,
    /// Use measured orientations when the file has them.
    pub use_orientation: bool,
    /// Marker position on the flange (m) to start registration from.
    pub tool_guess: DVec3,
    /// A known registration (base pose in the measurement frame, each marker
    /// on the flange) to start from instead of the closed-form one.
    pub registration: Option<(DAffine3, Vec<DVec3>)>,
    /// An orientation error weighs like the displacement it causes at this lever arm (m).
    pub orientation_lever_m: f64,
    /// Standard deviation of a weak prior on each length deviation (m) and angle
    /// deviation (rad), centred on the registered nominal: parameters the poses
    /// barely see stay near nominal instead of wandering along the flat valleys
    /// that real data (with errors no geometric model has) leave. Far wider than
    /// the errors of any real arm, so identified parameters are not pulled.
    pub prior_length_m: f64,
    pub prior_angle_rad: f64,
    /// Identify a joint-space error model (gear harmonics, compliance) with
    /// the geometry, so the geometry does not bend to absorb those errors.
    /// The model's coefficients are reported; the calibrated robot is the
    /// geometry alone (a layer above it models the joint errors).
    pub joint_errors: bool,
    /// Standard deviation of the prior on each joint error coefficient (rad):
    /// gear and compliance errors of industrial arms are arcseconds to about
    /// an arcminute, and on real data the model otherwise trades its terms
    /// against the geometry along flat valleys.
    pub prior_joint_error_rad: f64,
    pub lm: LmOptions,
}

impl Default for ParametricOptions {
    fn default() -> Self {
        ParametricOptions {
            geometry: true,
            use_orientation: true,
            tool_guess: DVec3::ZERO,
            registration: None,
            orientation_lever_m: 0.5,
            prior_length_m: 0.01,
            prior_angle_rad: 1f64.to_radians(),
            joint_errors: false,
            prior_joint_error_rad: joint_errors::PRIOR_RAD,
            lm: LmOptions::default(),
        }
    }
}

/// One identified (or fixed) parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub parameter: Parameter,
    /// Value on the registered nominal robot (0 for base and tool deviations).
    pub nominal: f64,
    /// Identified deviation (m or rad); 0 when fixed.
    pub delta: f64,
    /// One standard deviation of `delta` from the fit's covariance; 0 when fixed.
    pub sigma: f64,
    pub fixed: bool,
}

/// The calibrated model and how it was found.
#[derive(Clone, Debug)]
pub struct ParametricCalibration {
    /// The calibrated chain as the device sees it: its base is link 0 in the
    /// device's frame, its tool the marker (see [`Cell`](crate::cell::Cell)
    /// for the robot with the user's base and tool).
    pub robot: Robot,
    /// The registered nominal robot the deviations apply to.
    pub registered: Robot,
    /// The registration it started from: base pose in the measurement frame,
    /// each marker on the flange.
    pub registration: (DAffine3, Vec<DVec3>),
    /// Flange <- each marker, identified (the first is `robot`'s tool).
    pub markers: Vec<DAffine3>,
    /// The markers' names as the measurements give them (empty for one).
    pub marker_names: Vec<String>,
    pub estimates: Vec<Estimate>,
    pub identifiability: Identifiability,
    pub iterations: usize,
    pub converged: bool,
    /// RMS of the position residuals on the fitting poses (m).
    pub rms_position_m: f64,
    /// With `joint_errors`: the identified coefficients (rad; joint-major,
    /// [`joint_errors::TERMS`] per joint, 0 where fixed) of the joint-space
    /// error model.
    pub joint_error_coefficients: Option<Vec<f64>>,
}

impl ParametricCalibration {
    /// The first marker's frame <- each marker: what carries a prediction of
    /// the first marker to the one a pose measured
    /// ([`MeasurementSet::with_marker_offsets`]).
    pub fn marker_offsets(&self) -> Vec<DAffine3> {
        offsets_of(&self.markers)
    }

    /// Names of the parameters fixed as unidentifiable.
    pub fn fixed_names(&self) -> Vec<String> {
        self.estimates
            .iter()
            .filter(|e| e.fixed)
            .map(|e| e.parameter.to_string())
            .collect()
    }
}

/// Calibrates `nominal` on `set`.
pub fn calibrate(
    nominal: &Robot,
    set: &MeasurementSet,
    options: &ParametricOptions,
) -> Result<ParametricCalibration, CalibrateError> {
    if set.dof() != nominal.dof() {
        return Err(CalibrateError::Measurements(format!(
            "the measurements have {} joints but robot `{}` has {}",
            set.dof(),
            nominal.name,
            nominal.dof()
        )));
    }
    let (base, tools) = match &options.registration {
        Some(known) => known.clone(),
        None => register(nominal, set, options.tool_guess)?,
    };
    if tools.len() != set.marker_count() {
        return Err(CalibrateError::Measurements(format!(
            "the registration places {} marker(s); the poses name {}",
            tools.len(),
            set.marker_count()
        )));
    }
    let markers: Vec<DAffine3> = tools
        .iter()
        .map(|t| DAffine3::from_translation(*t))
        .collect();
    // The registration is of the bare chain (flange to link 0): its base is
    // the device's view of link 0, its tool the marker on the flange. The
    // description's own base and tool are not what the device saw.
    let mut registered = nominal.clone();
    registered.base = base;
    registered.tool = markers[0];
    let mut problem = Problem::new(nominal, &registered, &markers, set, options)?;
    let rows = problem.measurement_rows;

    // Identifiability is a property of the poses alone: leave the prior rows out.
    let all: Vec<usize> = (0..problem.columns).collect();
    let start = problem
        .jacobian(&all, &vec![0.0; problem.columns], 1.0)
        .rows(0, rows)
        .into_owned();
    let identifiability = analyse(&start, set.len());
    let active = identifiability.active.clone();
    check_markers_placed(&problem, &active, set)?;
    // Measurement standard deviations describe the device, not what the model
    // cannot explain. A short first fit measures the actual residual level; the
    // prior is then weighed against that level, so on real data (misfit well above
    // the device noise) it still holds barely-seen parameters near nominal.
    let first = levenberg_marquardt(
        |x| problem.residuals(&active, x, 1.0),
        |x| problem.jacobian(&active, x, 1.0),
        &vec![0.0; active.len()],
        &LmOptions {
            max_iterations: options.lm.max_iterations.min(10),
            ..options.lm.clone()
        },
    );
    // Each pose then weighs by its device noise and the misfit together: with
    // the tracker's own per-pose uncertainties (microns, spread a hundredfold)
    // under a model misfit of tenths of a millimetre, weights from the device
    // alone would let the few best-measured poses decide the fit.
    problem.add_model_error(&active, &first.x);
    let misfit: f64 = problem.residuals(&active, &first.x, 0.0)[..rows]
        .iter()
        .map(|r| r * r)
        .sum();
    let degrees_of_freedom = rows.saturating_sub(active.len()).max(1) as f64;
    let prior_scale = (misfit / degrees_of_freedom).sqrt().max(1.0);
    let mut result = levenberg_marquardt(
        |x| problem.residuals(&active, x, prior_scale),
        |x| problem.jacobian(&active, x, prior_scale),
        &first.x,
        &options.lm,
    );
    result.iterations += first.iterations;
    let sigmas = standard_errors(&result.jacobian, result.cost, rows);
    let (chosen, deltas, coefficients) = problem.split(&active, &result.x);
    let mut robot = params::apply(&registered, &chosen, &deltas);
    let identified_markers = params::apply_markers(&markers, &chosen, &deltas);
    robot.source = format!(
        "gpcal parametric calibration of {} on {} poses",
        nominal.name,
        set.len()
    );
    let estimates = problem
        .parameters
        .iter()
        .enumerate()
        .map(|(k, &parameter)| {
            let found = active.iter().position(|&a| a == k);
            Estimate {
                parameter,
                nominal: params::current_value(&registered, parameter),
                delta: found.map_or(0.0, |k| result.x[k]),
                sigma: found.map_or(0.0, |k| sigmas[k]),
                fixed: found.is_none(),
            }
        })
        .collect();
    let offsets = offsets_of(&identified_markers);
    let rms_position_m = rms_position(&robot, &set.with_marker_offsets(&offsets));
    let joint_error_coefficients = problem.joint_basis.is_some().then_some(coefficients);
    Ok(ParametricCalibration {
        robot,
        registered,
        registration: (base, tools),
        markers: identified_markers,
        marker_names: set.markers.clone(),
        estimates,
        identifiability,
        iterations: result.iterations,
        converged: result.converged,
        rms_position_m,
        joint_error_coefficients,
    })
}

/// The measurement Jacobian of `set`'s poses (3 rows each: position only)
/// with respect to `robot`'s geometric parameters at their nominal values,
/// in [`ParametricCalibration::estimates`]' column order; for choosing which
/// poses to measure ([`super::planning`]). The measured positions do not enter.
pub(crate) fn parameter_jacobian(robot: &Robot, set: &MeasurementSet) -> DMatrix<f64> {
    // Orientation rows where the set carries orientations (a 6D probe's plan).
    let options = ParametricOptions {
        use_orientation: set.has_orientation(),
        joint_errors: false,
        ..ParametricOptions::default()
    };
    let markers = [robot.tool];
    let problem = Problem::new(robot, robot, &markers, set, &options)
        .expect("planning sets have more rows than parameters");
    let all: Vec<usize> = (0..problem.columns).collect();
    problem
        .jacobian(&all, &vec![0.0; problem.columns], 1.0)
        .rows(0, problem.measurement_rows)
        .into_owned()
}

/// The least-squares problem of one calibration: the registered robot's
/// parameters (then the joint error model's terms, when it is identified
/// beside them) against the weighted position (and orientation) residuals
/// of every pose, plus a prior row per parameter.
struct Problem<'a> {
    registered: &'a Robot,
    /// Flange <- each marker as registered (the first is `registered`'s tool).
    markers: &'a [DAffine3],
    set: &'a MeasurementSet,
    options: &'a ParametricOptions,
    parameters: Vec<Parameter>,
    /// Columns: the geometric parameters first, then the joint error terms.
    geometric: usize,
    columns: usize,
    joint_basis: Option<JointErrorBasis>,
    basis_values: Vec<Vec<[f64; TERMS]>>,
    weights: Vec<DVec3>,
    orientation: bool,
    rows_per_pose: usize,
    measurement_rows: usize,
    steps: Vec<f64>,
}

impl<'a> Problem<'a> {
    fn new(
        nominal: &Robot,
        registered: &'a Robot,
        markers: &'a [DAffine3],
        set: &'a MeasurementSet,
        options: &'a ParametricOptions,
    ) -> Result<Problem<'a>, CalibrateError> {
        let orientation = options.use_orientation && set.has_orientation();
        let parameters: Vec<Parameter> = params::layout(registered, markers.len(), orientation)
            .into_iter()
            .filter(|p| options.geometry || matches!(p.part, Part::Base | Part::Tool(_)))
            .collect();
        let rows_per_pose = if orientation { 6 } else { 3 };
        let measurement_rows = rows_per_pose * set.len();
        if measurement_rows <= parameters.len() {
            return Err(CalibrateError::Measurements(format!(
                "{} poses give {measurement_rows} equations for {} parameters: measure more poses",
                set.len(),
                parameters.len()
            )));
        }
        let weights: Vec<DVec3> = set
            .measurements
            .iter()
            .map(|m| {
                m.position_std
                    .unwrap_or(DVec3::splat(DEFAULT_STD_M))
                    .recip()
            })
            .collect();
        let joint_basis = (options.joint_errors && options.geometry)
            .then(|| JointErrorBasis::new(nominal, set.measurements.iter().map(|m| &m.q[..])));
        let basis_values: Vec<Vec<[f64; TERMS]>> = joint_basis.as_ref().map_or(Vec::new(), |b| {
            set.measurements.iter().map(|m| b.values(&m.q)).collect()
        });
        let geometric = parameters.len();
        let columns = geometric + joint_basis.as_ref().map_or(0, |b| b.dof() * TERMS);
        Ok(Problem {
            registered,
            markers,
            set,
            options,
            parameters,
            geometric,
            columns,
            joint_basis,
            basis_values,
            weights,
            orientation,
            rows_per_pose,
            measurement_rows,
            steps: vec![1e-6; columns],
        })
    }

    /// Weights from each pose's device standard deviation and, in
    /// quadrature, the model error per axis: the mean square residual at `x`
    /// beyond the device's variance (zero when the device noise explains it).
    fn add_model_error(&mut self, active: &[usize], x: &[f64]) {
        let residuals = self.residuals(active, x, 0.0);
        let (mut excess, mut poses) = (DVec3::ZERO, 0.0);
        for (i, w) in self.weights.iter().enumerate() {
            let at = i * self.rows_per_pose;
            let r = DVec3::from_slice(&residuals[at..at + 3]) / *w;
            if r.is_finite() {
                let std = w.recip();
                excess += r * r - std * std;
                poses += 1.0;
            }
        }
        if poses == 0.0 {
            return;
        }
        let model = (excess / poses).max(DVec3::ZERO);
        for w in &mut self.weights {
            let std = w.recip();
            *w = (std * std + model).powf(-0.5);
        }
    }

    /// The prior's standard deviation of column `k`.
    fn prior_of(&self, k: usize) -> f64 {
        let options = self.options;
        if k >= self.geometric {
            options.prior_joint_error_rad
        } else if self.parameters[k].quantity.is_length() {
            options.prior_length_m
        } else {
            options.prior_angle_rad
        }
    }

    /// The `active` columns' values `x` as geometric parameters with their
    /// deviations, and the joint error coefficients (zero where inactive).
    fn split(&self, active: &[usize], x: &[f64]) -> (Vec<Parameter>, Vec<f64>, Vec<f64>) {
        let mut chosen = Vec::new();
        let mut deltas = Vec::new();
        let mut coefficients = vec![0.0; self.columns - self.geometric];
        for (&k, &v) in active.iter().zip(x) {
            if k < self.geometric {
                chosen.push(self.parameters[k]);
                deltas.push(v);
            } else {
                coefficients[k - self.geometric] = v;
            }
        }
        (chosen, deltas, coefficients)
    }

    /// Weighted residuals of every pose, then the prior rows scaled by `prior_scale`.
    fn residuals(&self, active: &[usize], x: &[f64], prior_scale: f64) -> Vec<f64> {
        let (chosen, deltas, coefficients) = self.split(active, x);
        let robot = params::apply(self.registered, &chosen, &deltas);
        // Each pose's marker, from the first (the robot's tool).
        let offsets = offsets_of(&params::apply_markers(self.markers, &chosen, &deltas));
        let mut out = Vec::with_capacity(self.measurement_rows + x.len());
        for (i, (m, w)) in self.set.measurements.iter().zip(&self.weights).enumerate() {
            let pose = if self.basis_values.is_empty() {
                robot.fk(&m.q)
            } else {
                let deviation = JointErrorBasis::deviation(&self.basis_values[i], &coefficients);
                let q: Vec<f64> = m.q.iter().zip(deviation).map(|(a, b)| a + b).collect();
                robot.fk(&q)
            };
            let Ok(pose) = pose else {
                out.extend(std::iter::repeat_n(f64::INFINITY, self.rows_per_pose));
                continue;
            };
            let pose = pose * offsets[m.marker];
            out.extend(((pose.translation - m.position) * *w).to_array());
            if self.orientation
                && let Some(measured) = m.orientation
            {
                let turn = rotation_vector(measured * pose.matrix3.transpose());
                let scale = self.options.orientation_lever_m * w.element_sum() / 3.0;
                out.extend((turn * scale).to_array());
            }
        }
        // The prior as extra residuals: deviation over its standard deviation.
        out.extend(
            active
                .iter()
                .zip(x)
                .map(|(&k, v)| prior_scale * v / self.prior_of(k)),
        );
        out
    }

    fn jacobian(&self, active: &[usize], x: &[f64], prior_scale: f64) -> DMatrix<f64> {
        let f = |x: &[f64]| self.residuals(active, x, prior_scale);
        let rows = self.measurement_rows + x.len();
        central_difference_jacobian(&f, x, &self.steps[..x.len()], rows)
    }
}

/// Standard errors from `s^2 (JᵀJ)^-1`, with `s^2` the residual variance over
/// the measurement rows (`rows`).
fn standard_errors(jacobian: &DMatrix<f64>, cost: f64, rows: usize) -> Vec<f64> {
    let p = jacobian.ncols();
    let variance = cost / (rows.saturating_sub(p).max(1)) as f64;
    let normal = jacobian.transpose() * jacobian;
    match normal.try_inverse() {
        Some(inverse) => (0..p)
            .map(|k| (inverse[(k, k)].max(0.0) * variance).sqrt())
            .collect(),
        None => vec![f64::INFINITY; p],
    }
}

/// The first marker's frame <- each of `markers` (flange <- marker).
fn offsets_of(markers: &[DAffine3]) -> Vec<DAffine3> {
    let first = markers[0].inverse();
    markers.iter().map(|m| first * *m).collect()
}

/// Fewest poses each of several markers must be measured in.
pub const MIN_POSES_PER_MARKER: usize = 3;

/// Refuse a fit that cannot place every marker: a marker whose offset the
/// poses cannot tell from the others' and the chain's (too few poses, or
/// poses that do not turn the flange) would be fixed at its first guess.
fn check_markers_placed(
    problem: &Problem,
    active: &[usize],
    set: &MeasurementSet,
) -> Result<(), CalibrateError> {
    if set.marker_count() < 2 {
        return Ok(());
    }
    // Fewer poses than three leave a marker's offset free to fit them exactly:
    // it would say nothing, and its poses would look perfect.
    for k in 0..set.marker_count() {
        let poses = set.measurements.iter().filter(|m| m.marker == k).count();
        if poses < MIN_POSES_PER_MARKER {
            return Err(CalibrateError::Measurements(format!(
                "marker `{}` is measured in {poses} pose(s): a marker needs at least {MIN_POSES_PER_MARKER} to be placed on the flange",
                set.marker_name(k)
            )));
        }
    }
    for (k, p) in problem.parameters.iter().enumerate() {
        if let Part::Tool(marker) = p.part
            && !active.contains(&k)
        {
            let poses = set
                .measurements
                .iter()
                .filter(|m| m.marker == marker)
                .count();
            return Err(CalibrateError::Measurements(format!(
                "marker `{}`: its {poses} pose(s) cannot place it on the flange ({p} is not identifiable); measure it in more poses that turn the wrist",
                set.marker_name(marker)
            )));
        }
    }
    Ok(())
}

fn rms_position(robot: &Robot, set: &MeasurementSet) -> f64 {
    let sum: f64 = set
        .measurements
        .iter()
        .map(|m| {
            robot.fk(&m.q).map_or(f64::INFINITY, |p| {
                (m.marker_position(&p) - m.position).length_squared()
            })
        })
        .sum();
    (sum / set.len().max(1) as f64).sqrt()
}
