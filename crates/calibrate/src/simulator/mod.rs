//! A deliberately imperfect twin of a nominal robot: the test bench for every
//! calibration method.
//!
//! Commanded joints `q` become the joints the robot really takes through gear
//! transmission errors (harmonics of `q`), compliance (gravity torque over
//! stiffness) and backlash (the gears' play, taken up by gravity); a
//! geometrically perturbed, thermally grown chain turns those into the true
//! tool pose in the measurement frame; the tracker adds noise.

use std::collections::BTreeMap;

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::{Geometry, Robot};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;

pub mod truth;
mod twin_spec;

pub use twin_spec::{SpecError, TwinSpec};

use crate::error::CalibrateError;
use crate::gravity::MassModel;
use crate::measurement::{Measurement, MeasurementSet};
use crate::params::{self, Parameter};
use crate::singularity::conditioning;
use crate::truth::{
    Backlash, Compliance, Frame, Harmonic, NamedMarker, Noise, TRUTH_FORMAT, TRUTH_VERSION,
    Thermal, Truth,
};

/// Which error sources the twin has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ErrorKinds {
    pub geometric: bool,
    pub compliance: bool,
    pub gear: bool,
    pub thermal: bool,
    pub backlash: bool,
}

impl ErrorKinds {
    pub const ALL: ErrorKinds = ErrorKinds {
        geometric: true,
        compliance: true,
        gear: true,
        thermal: true,
        backlash: true,
    };

    /// Geometric errors alone (the simulator's default).
    pub const GEOMETRIC: ErrorKinds = ErrorKinds {
        geometric: true,
        compliance: false,
        gear: false,
        thermal: false,
        backlash: false,
    };

    /// Parses `geometric,compliance,gear,thermal,backlash` (any subset; `all`; `none`).
    pub fn parse(text: &str) -> Result<ErrorKinds, CalibrateError> {
        let mut kinds = ErrorKinds {
            geometric: false,
            ..ErrorKinds::GEOMETRIC
        };
        const KNOWN: [&str; 7] = [
            "geometric",
            "compliance",
            "gear",
            "thermal",
            "backlash",
            "all",
            "none",
        ];
        let chosen = gpcal_table::lists::choices(text, &KNOWN, "error kind")
            .map_err(CalibrateError::Options)?;
        for word in chosen {
            match word {
                "geometric" => kinds.geometric = true,
                "compliance" => kinds.compliance = true,
                "gear" => kinds.gear = true,
                "thermal" => kinds.thermal = true,
                "backlash" => kinds.backlash = true,
                "all" => kinds = ErrorKinds::ALL,
                _ => {}
            }
        }
        Ok(kinds)
    }
}

/// How large the hidden errors are and how the twin is measured.
#[derive(Clone, Debug)]
pub struct SimulationOptions {
    pub errors: ErrorKinds,
    /// Standard deviation of length parameter errors (m).
    pub length_sigma_m: f64,
    /// Standard deviation of angle parameter errors (rad).
    pub angle_sigma_rad: f64,
    /// Joint deflection at the largest gravity torque of a random pose set (rad):
    /// sets each joint's stiffness.
    pub compliance_rad: f64,
    /// How far each joint's stiffness strays from the one that gives
    /// `compliance_rad`: a factor drawn log-uniformly in [1/spread, spread]
    /// per joint (1: every joint deflects alike).
    pub compliance_spread: f64,
    /// Largest amplitude of a gear harmonic (rad); each is drawn in [half, full].
    pub gear_amplitude_rad: f64,
    /// Orders of the gear harmonics: `None` the first and second of every
    /// joint; `Some(n)` two per joint of orders drawn from 1 to `n`.
    pub gear_max_order: Option<u32>,
    /// Largest backlash (rad, a joint's whole play); each joint's is drawn
    /// in [half, full].
    pub backlash_rad: f64,
    pub expansion_per_k: f64,
    pub reference_c: f64,
    pub noise: Noise,
    /// Whether the device also measures orientation.
    pub orientation: bool,
    /// The flange-to-marker transform the user assumes.
    pub marker: DAffine3,
    /// Several markers instead (name, nominal flange-to-marker transform):
    /// every pose is measured with each, in this order. Empty: `marker` alone.
    pub markers: Vec<(String, DAffine3)>,
    pub payload_kg: f64,
    pub seed: u64,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            errors: ErrorKinds::GEOMETRIC,
            length_sigma_m: 2e-4,
            angle_sigma_rad: 0.02f64.to_radians(),
            compliance_rad: 2e-4,
            compliance_spread: 1.0,
            gear_amplitude_rad: 1e-4,
            gear_max_order: None,
            // One arcminute: the play industrial reducers are sold with.
            backlash_rad: (1.0f64 / 60.0).to_radians(),
            expansion_per_k: 1.2e-5,
            reference_c: 20.0,
            noise: Noise {
                position_m: 1e-5,
                orientation_rad: 0.001f64.to_radians(),
            },
            orientation: false,
            marker: DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.1)),
            markers: Vec::new(),
            payload_kg: 0.0,
            seed: 1,
        }
    }
}

/// The simulated real robot.
#[derive(Clone, Debug)]
pub struct Simulator {
    /// Where the truth came from (a file, or drawn), for messages.
    source: String,
    truth: Truth,
    nominal: Robot,
    /// Nominal robot, true base and geometry and tool, at the reference temperature.
    geometric: Robot,
    /// Flange <- each marker, true (the first is `geometric`'s tool).
    markers: Vec<DAffine3>,
}

pub use crate::streams::stream;

fn normal(rng: &mut impl Rng) -> f64 {
    rng.sample(StandardNormal)
}

impl Simulator {
    /// Whether this twin is of `nominal` (the same joints, base and tool):
    /// compensation judged on another robot's twin would mean nothing. The
    /// error names where the truth came from.
    pub fn check_twin_of(&self, nominal: &Robot) -> Result<(), CalibrateError> {
        let label = &self.source;
        let of = self.nominal();
        if of.joints != nominal.joints || of.base != nominal.base || of.tool != nominal.tool {
            return Err(CalibrateError::Options(format!(
                "{label} is a twin of `{}`, not of the robot given (`{}`): its compensation would mean nothing",
                of.name, nominal.name
            )));
        }
        Ok(())
    }
}

impl Simulator {
    /// Draws a twin of `nominal` with the errors `options` asks for.
    /// Compliance needs masses: without any (in the description or
    /// `options.payload_kg`) gravity bends nothing.
    pub fn new(nominal: &Robot, options: &SimulationOptions) -> Simulator {
        let mut rng = stream(options.seed, 1);
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let tilt = DVec3::new(normal(&mut rng), normal(&mut rng), 0.0) * 0.5f64.to_radians();
        let side = |rng: &mut Pcg64Mcg| {
            rng.random_range(1.5..3.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
        };
        let base = DAffine3 {
            matrix3: DMat3::from_axis_angle(tilt.normalize_or(DVec3::X), tilt.length())
                * DMat3::from_rotation_z(yaw),
            translation: DVec3::new(side(&mut rng), side(&mut rng), rng.random_range(-0.5..0.5)),
        };

        let first_marker = options.markers.first().map_or(options.marker, |m| m.1);
        let mut placed = nominal.clone();
        placed.tool = first_marker;
        let mut geometric = BTreeMap::new();
        if options.errors.geometric {
            for parameter in params::layout(&placed, options.markers.len().max(1), true) {
                if parameter.part == params::Part::Base {
                    continue;
                }
                let sigma = if parameter.quantity.is_length() {
                    options.length_sigma_m
                } else {
                    options.angle_sigma_rad
                };
                geometric.insert(parameter.to_string(), sigma * normal(&mut rng));
            }
        }

        let mut rng = stream(options.seed, 2);
        let loads = (options.errors.compliance || options.errors.backlash).then(|| {
            let mut masses = MassModel::for_robot(nominal);
            // A payload given for the simulation replaces the description's.
            if options.payload_kg > 0.0 {
                masses.payload_kg = options.payload_kg;
                masses.payload_com_m = [0.0; 3];
            }
            let mut largest = vec![0.0f64; nominal.dof()];
            for q in sample_joints(nominal, 256, &mut stream(options.seed, 3)).unwrap_or_default() {
                for (l, t) in largest.iter_mut().zip(masses.gravity_torques(nominal, &q)) {
                    *l = l.max(t.abs());
                }
            }
            (masses, largest)
        });
        let compliance = options.errors.compliance.then(|| {
            let (masses, largest) = loads.clone().expect("drawn for compliance");
            // Its own stream: a spread of 1 leaves every other draw as it was.
            let mut spread_rng = stream(options.seed, 6);
            let spread = options.compliance_spread.max(1.0);
            Compliance {
                stiffness_nm_per_rad: largest
                    .iter()
                    .map(|&t| {
                        let factor = if spread > 1.0 {
                            spread.powf(spread_rng.random_range(-1.0..1.0))
                        } else {
                            1.0
                        };
                        if t > 1e-9 {
                            t / (options.compliance_rad * factor)
                        } else {
                            1e12
                        }
                    })
                    .collect(),
                masses,
            }
        });
        // Its own stream, so twins without backlash draw what they always did.
        let backlash = options.errors.backlash.then(|| {
            let (masses, largest) = loads.clone().expect("drawn for backlash");
            let mut play_rng = stream(options.seed, 8);
            Backlash {
                // A joint gravity never loads has no side to settle on: its
                // play is the approach's, which a static pose cannot show.
                width_rad: largest
                    .iter()
                    .map(|&t| {
                        let width = options.backlash_rad * play_rng.random_range(0.5..1.0);
                        if t > 1e-9 { width } else { 0.0 }
                    })
                    .collect(),
                // The flank changes over a twentieth of the joint's torque range.
                transition_nm: largest.iter().map(|&t| (0.05 * t).max(1e-9)).collect(),
                masses,
            }
        });
        let mut gear = Vec::new();
        let mut order_rng = stream(options.seed, 7);
        if options.errors.gear {
            for joint in 1..=nominal.dof() {
                let orders = match options.gear_max_order {
                    None => [1.0, 2.0],
                    Some(n) => [(); 2].map(|_| order_rng.random_range(1..=n.max(1)) as f64),
                };
                for order in orders {
                    gear.push(Harmonic {
                        joint,
                        order,
                        amplitude_rad: options.gear_amplitude_rad * rng.random_range(0.5..1.0),
                        phase_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                    });
                }
            }
        }
        let truth = Truth {
            format: TRUTH_FORMAT.into(),
            version: TRUTH_VERSION,
            seed: options.seed,
            nominal: nominal.to_toml(),
            base: Frame::from_affine(&base),
            marker: Frame::from_affine(&first_marker),
            markers: NamedMarker::all(&options.markers),
            geometric,
            compliance,
            backlash,
            gear,
            thermal: options.errors.thermal.then_some(Thermal {
                expansion_per_k: options.expansion_per_k,
                reference_c: options.reference_c,
            }),
            noise: options.noise,
            orientation: options.orientation,
        };
        Simulator::assemble(
            truth,
            nominal.clone(),
            format!("the simulated twin of {}", nominal.name),
        )
    }

    /// The twin a truth file describes.
    pub fn from_truth(truth: Truth, path: &str) -> Result<Simulator, CalibrateError> {
        let nominal = truth.nominal_robot(path)?;
        let bad = |message: String| CalibrateError::BadFile {
            path: path.into(),
            message,
        };
        for name in truth.geometric.keys() {
            let known = Parameter::parse(name).is_some_and(|p| match p.part {
                params::Part::Joint(i) => i < nominal.dof(),
                params::Part::Tool(k) => k < truth.marker_count(),
                params::Part::Base => true,
            });
            if !known {
                return Err(bad(format!("unknown geometric parameter `{name}`")));
            }
        }
        if let Some(c) = &truth.compliance
            && (c.stiffness_nm_per_rad.len() != nominal.dof()
                || c.stiffness_nm_per_rad
                    .iter()
                    .any(|k| k.is_nan() || *k <= 0.0))
        {
            return Err(bad(format!(
                "compliance needs {} positive stiffnesses",
                nominal.dof()
            )));
        }
        if let Some(b) = &truth.backlash
            && (b.width_rad.len() != nominal.dof() || b.transition_nm.len() != nominal.dof())
        {
            return Err(bad(format!(
                "backlash needs {} widths and {} transitions",
                nominal.dof(),
                nominal.dof()
            )));
        }
        if let Some(h) = truth
            .gear
            .iter()
            .find(|h| h.joint == 0 || h.joint > nominal.dof())
        {
            return Err(bad(format!(
                "gear harmonic for joint {} of {}",
                h.joint,
                nominal.dof()
            )));
        }
        Ok(Simulator::assemble(truth, nominal, path.to_string()))
    }

    fn assemble(truth: Truth, nominal: Robot, source: String) -> Simulator {
        let mut placed = nominal.clone();
        placed.base = truth.base.to_affine();
        placed.tool = truth.marker.to_affine();
        let (parameters, deltas): (Vec<Parameter>, Vec<f64>) = truth
            .geometric
            .iter()
            .filter_map(|(name, &v)| Some((Parameter::parse(name)?, v)))
            .unzip();
        let geometric = params::apply(&placed, &parameters, &deltas);
        let nominal_markers: Vec<DAffine3> = if truth.markers.is_empty() {
            vec![placed.tool]
        } else {
            truth.markers.iter().map(|m| m.frame.to_affine()).collect()
        };
        let markers = params::apply_markers(&nominal_markers, &parameters, &deltas);
        Simulator {
            source,
            truth,
            nominal,
            geometric,
            markers,
        }
    }

    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    pub fn nominal(&self) -> &Robot {
        &self.nominal
    }

    /// The true geometry (base, chain, tool) at the reference temperature.
    pub fn true_geometry(&self) -> &Robot {
        &self.geometric
    }

    /// The joints the robot really takes when commanded `q`: gear errors, the
    /// gears' play taken up by gravity, then the compliant deflection under
    /// gravity at that pose.
    pub fn actual_joints(&self, q: &[f64]) -> Vec<f64> {
        let mut actual = q.to_vec();
        for h in &self.truth.gear {
            let i = h.joint - 1;
            actual[i] += h.amplitude_rad * (h.order * q[i] + h.phase_rad).sin();
        }
        // Backlash takes up the load at the joints the gears deliver (before
        // the links bend under it).
        if let Some(b) = &self.truth.backlash {
            let torques = b.masses.gravity_torques(&self.geometric, &actual);
            for (a, offset) in actual.iter_mut().zip(b.offsets(&torques)) {
                *a += offset;
            }
        }
        if let Some(c) = &self.truth.compliance {
            let torques = c.masses.gravity_torques(&self.geometric, &actual);
            for ((a, t), k) in actual.iter_mut().zip(torques).zip(&c.stiffness_nm_per_rad) {
                *a += t / k;
            }
        }
        actual
    }

    /// The true geometry at `temperature_c` (link lengths grown).
    pub fn robot_at(&self, temperature_c: f64) -> Robot {
        let Some(thermal) = self.truth.thermal else {
            return self.geometric.clone();
        };
        let scale = 1.0 + thermal.expansion_per_k * (temperature_c - thermal.reference_c);
        let mut robot = self.geometric.clone();
        for joint in &mut robot.joints {
            joint.geometry = match joint.geometry {
                Geometry::Dh { d, a, alpha } => Geometry::Dh {
                    d: d * scale,
                    a: a * scale,
                    alpha,
                },
                Geometry::Hayati { d, a, alpha, beta } => Geometry::Hayati {
                    d: d * scale,
                    a: a * scale,
                    alpha,
                    beta,
                },
                Geometry::ModifiedDh { a, alpha, d } => Geometry::ModifiedDh {
                    a: a * scale,
                    alpha,
                    d: d * scale,
                },
                Geometry::Origin { mut origin, axis } => {
                    origin.translation *= scale;
                    Geometry::Origin { origin, axis }
                }
            };
        }
        robot
    }

    /// The noise-free tool pose in the measurement frame when commanded `q`.
    pub fn reached(&self, q: &[f64], temperature_c: f64) -> Result<DAffine3, CalibrateError> {
        let robot = if self.truth.thermal.is_some() {
            std::borrow::Cow::Owned(self.robot_at(temperature_c))
        } else {
            std::borrow::Cow::Borrowed(&self.geometric)
        };
        Ok(robot.fk(&self.actual_joints(q))?)
    }

    /// The noise-free pose of marker `k` (of [`Truth::markers`]; 0 the first)
    /// in the measurement frame when commanded `q`.
    pub fn reached_marker(
        &self,
        q: &[f64],
        temperature_c: f64,
        k: usize,
    ) -> Result<DAffine3, CalibrateError> {
        let first = self.reached(q, temperature_c)?;
        match k {
            0 => Ok(first),
            _ => Ok(first * self.markers[0].inverse() * self.markers[k]),
        }
    }

    /// The noise-free pose of the robot description's tool (TCP) in the
    /// measurement frame when commanded `q`: the true chain with the tool the
    /// user gave (no calibration measures it, so it is taken as exact).
    pub fn reached_tool(&self, q: &[f64], temperature_c: f64) -> Result<DAffine3, CalibrateError> {
        let mut robot = self.robot_at(temperature_c);
        robot.tool = self.nominal.tool;
        Ok(robot.fk(&self.actual_joints(q))?)
    }

    /// Measures the twin at commanded `joints` and `temperatures` (deg C), with noise.
    pub fn measure(
        &self,
        joints: &[Vec<f64>],
        temperatures: &[f64],
        seed: u64,
    ) -> Result<MeasurementSet, CalibrateError> {
        let mut rng = stream(seed, 4);
        let noise = self.truth.noise;
        let mut measurements = Vec::with_capacity(joints.len() * self.markers.len());
        let each = (0..joints.len()).flat_map(|i| (0..self.markers.len()).map(move |k| (i, k)));
        for (i, marker) in each {
            let (q, temperature) = (&joints[i], temperatures[i]);
            let pose = self.reached_marker(q, temperature, marker)?;
            let jitter = |rng: &mut Pcg64Mcg, sigma: f64| {
                DVec3::new(normal(rng), normal(rng), normal(rng)) * sigma
            };
            let position = pose.translation + jitter(&mut rng, noise.position_m);
            let orientation = self.truth.orientation.then(|| {
                let w = jitter(&mut rng, noise.orientation_rad);
                let angle = w.length();
                let turn = if angle > 0.0 {
                    DMat3::from_axis_angle(w / angle, angle)
                } else {
                    DMat3::IDENTITY
                };
                turn * pose.matrix3
            });
            measurements.push(Measurement {
                q: q.clone(),
                position,
                orientation,
                position_std: (noise.position_m > 0.0).then(|| DVec3::splat(noise.position_m)),
                extra: vec![temperature],
                marker,
                marker_offset: glam::DAffine3::IDENTITY,
            });
        }
        Ok(MeasurementSet {
            extra_names: vec![crate::measurement::TEMPERATURE_COLUMN.into()],
            unreadable: Vec::new(),
            markers: self.truth.markers.iter().map(|m| m.name.clone()).collect(),
            measurements,
        })
    }
}

pub use crate::singularity::MIN_CONDITIONING;

/// `n` random commanded joint vectors within the limits (angles within one turn),
/// with the tool above the base plane and away from singularities.
pub fn sample_joints(
    robot: &Robot,
    n: usize,
    rng: &mut impl Rng,
) -> Result<Vec<Vec<f64>>, CalibrateError> {
    let mut out = Vec::with_capacity(n);
    let mut upright = robot.clone();
    upright.base = DAffine3::IDENTITY;
    let mut attempts = 0usize;
    while out.len() < n {
        attempts += 1;
        if attempts > 1000 * n.max(1) {
            return Err(CalibrateError::Options(format!(
                "could not find {n} poses of {} above the base plane and away from singularities",
                robot.name
            )));
        }
        let q: Vec<f64> = robot
            .joints
            .iter()
            .map(|j| {
                let (lo, hi) = (
                    j.limits.0.max(-std::f64::consts::PI),
                    j.limits.1.min(std::f64::consts::PI),
                );
                if lo < hi {
                    rng.random_range(lo..hi)
                } else {
                    j.limits.0
                }
            })
            .collect();
        let Ok(pose) = upright.fk(&q) else { continue };
        if pose.translation.z < 0.05 {
            continue;
        }
        if conditioning(&upright, &q) < MIN_CONDITIONING {
            continue;
        }
        out.push(q);
    }
    Ok(out)
}

/// Temperatures for `n` poses: a warm-up from the reference to 8 K above it,
/// with 0.2 K jitter, when thermal errors are on; the reference otherwise.
pub fn temperature_profile(n: usize, thermal: bool, reference_c: f64, seed: u64) -> Vec<f64> {
    let mut rng = stream(seed, 5);
    (0..n)
        .map(|i| {
            if thermal {
                let warm = 1.0 - (-3.0 * i as f64 / n.max(1) as f64).exp();
                reference_c + 8.0 * warm + 0.2 * normal(&mut rng)
            } else {
                reference_c
            }
        })
        .collect()
}
