//! The joint error model inside an inverse layer: per joint an offset, the
//! first and second harmonics of its angle and its gravity torque, fitted
//! linearly; the evolved program then models only what that leaves.
//!
//! Why: the evolved programs approximate those smooth terms well on the poses
//! they saw and arbitrarily beyond them (simulated IRB 120 fitted on half its
//! workspace: the hybrid's compensation on the other half was 0.100 mm
//! against parametric's 0.092, while 0.006 against 0.076 on the half it
//! saw). The terms themselves are the physics of gears and compliance, so
//! they carry over. The model is written into each joint's program as plain
//! instructions over the layer's own inputs, so files, clamps and exports
//! need nothing new.

use gpcal_evolve::model::Model;
use gpcal_vm::{Instr, Op, Program};

use crate::features::PoseInputs;
use crate::joint_errors::{OFFSET_PRIOR_RAD, PRIOR_RAD};
use crate::joint_targets::JointTargets;

/// A joint's torque term is left out when its largest torque is below this
/// share of the most loaded joint's.
const MIN_TORQUE_SHARE: f64 = 1e-6;

/// One basis function of a joint's error.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Term {
    Offset,
    Sin,
    Cos,
    Sin2,
    Cos2,
    /// The layer's torque input over `scale` (the largest the fitting poses
    /// see), so every coefficient is in radians.
    Torque {
        input: usize,
        scale: f64,
    },
}

/// Where a joint's angle comes from among the layer's inputs.
#[derive(Clone, Copy, Debug)]
enum Angle {
    /// `q_j` itself: sines and cosines are computed from it.
    Joint(usize),
    /// `sin_qj` and `cos_qj`.
    Trig { sin: usize, cos: usize },
}

/// The fitted joint error model of every joint.
#[derive(Clone, Debug)]
pub struct JointModel {
    angles: Vec<Angle>,
    terms: Vec<Vec<Term>>,
    coefficients: Vec<Vec<f64>>,
}

impl JointModel {
    /// Fits the model to `targets` (each pose's measured solution set) at
    /// `rows` (base IK joints), for a layer reading inputs `names` whose
    /// shared table is `columns`. `None` when the inputs hold neither the
    /// joint angles nor their sines and cosines, or the fit is singular.
    pub fn fit(
        targets: &JointTargets,
        names: &[String],
        columns: &[Vec<f64>],
        rows: &[PoseInputs],
        dof: usize,
    ) -> Option<JointModel> {
        let find = |name: String| names.iter().position(|n| *n == name);
        let mut angles = Vec::with_capacity(dof);
        let mut terms = Vec::with_capacity(dof);
        for j in 1..=dof {
            let angle = match (
                find(format!("q{j}")),
                find(format!("sin_q{j}")),
                find(format!("cos_q{j}")),
            ) {
                (Some(q), _, _) => Angle::Joint(q),
                (None, Some(sin), Some(cos)) => Angle::Trig { sin, cos },
                _ => return None,
            };
            let mut own = vec![Term::Offset, Term::Sin, Term::Cos, Term::Sin2, Term::Cos2];
            if let Some(input) = find(format!("tau{j}")) {
                let scale = columns[input].iter().fold(0.0f64, |a, t| a.max(t.abs()));
                own.push(Term::Torque { input, scale });
            }
            angles.push(angle);
            terms.push(own);
        }
        // A joint that carries (next to) no load has torques of rounding
        // noise: scaled up to one they would be a term of pure noise.
        let heaviest = terms
            .iter()
            .flatten()
            .filter_map(|t| match t {
                Term::Torque { scale, .. } => Some(*scale),
                _ => None,
            })
            .fold(0.0f64, f64::max);
        for own in &mut terms {
            own.retain(|t| match t {
                Term::Torque { scale, .. } => {
                    scale.is_finite() && *scale > MIN_TORQUE_SHARE * heaviest
                }
                _ => true,
            });
        }
        let basis: Vec<Vec<Vec<f64>>> = (0..dof)
            .map(|j| {
                terms[j]
                    .iter()
                    .map(|&term| {
                        rows.iter()
                            .enumerate()
                            .map(|(i, (q, _))| value(term, q[j], |k| columns[k][i]))
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let prior = |j: usize, k: usize| {
            if terms[j][k] == Term::Offset {
                OFFSET_PRIOR_RAD
            } else {
                PRIOR_RAD
            }
        };
        let coefficients = targets.additive_coefficients(&basis, prior)?;
        Some(JointModel {
            angles,
            terms,
            coefficients,
        })
    }

    /// Per joint (outer) and pose (inner) the model's correction at `rows`
    /// with the layer's shared input `columns`.
    pub fn values(&self, rows: &[PoseInputs], columns: &[Vec<f64>]) -> Vec<Vec<f64>> {
        (0..self.terms.len())
            .map(|j| {
                rows.iter()
                    .enumerate()
                    .map(|(i, (q, _))| {
                        self.terms[j]
                            .iter()
                            .zip(&self.coefficients[j])
                            .map(|(&term, c)| c * value(term, q[j], |k| columns[k][i]))
                            .sum()
                    })
                    .collect()
            })
            .collect()
    }

    /// Joint `j`'s whole correction as one model: `model` (the evolved part,
    /// with its scaling) plus the joint error model, as instructions over the
    /// same inputs.
    pub fn combined(&self, j: usize, model: &Model) -> Model {
        let (slope, intercept) = model.scaling;
        let offset: f64 = self.terms[j]
            .iter()
            .zip(&self.coefficients[j])
            .filter(|(t, _)| **t == Term::Offset)
            .map(|(_, c)| c)
            .sum();
        let (mut code, mut constants) = if slope == 0.0 {
            (Vec::new(), Vec::new())
        } else {
            (model.program.code.clone(), model.program.constants.clone())
        };
        let mut constant = |v: f64, code: &mut Vec<Instr>| {
            code.push(Instr::constant(constants.len() as u16));
            constants.push(v);
        };
        // The evolved part (absent when no program beat zero) and one
        // constant: its intercept and the joint's offset.
        if slope != 0.0 {
            constant(slope, &mut code);
            code.push(Instr::function(Op::Mul));
        }
        constant(intercept + offset, &mut code);
        if slope != 0.0 {
            code.push(Instr::function(Op::Add));
        }
        let sin_cos = |code: &mut Vec<Instr>,
                       cosine: bool,
                       doubled: bool,
                       c: &mut dyn FnMut(f64, &mut Vec<Instr>)| {
            match self.angles[j] {
                Angle::Joint(q) => {
                    code.push(Instr::var(q as u16));
                    if doubled {
                        c(2.0, code);
                        code.push(Instr::function(Op::Mul));
                    }
                    code.push(Instr::function(if cosine { Op::Cos } else { Op::Sin }));
                }
                Angle::Trig { sin, cos } => {
                    let (s, k) = (Instr::var(sin as u16), Instr::var(cos as u16));
                    match (doubled, cosine) {
                        (false, false) => code.push(s),
                        (false, true) => code.push(k),
                        // sin 2q = 2 sin q cos q
                        (true, false) => {
                            code.extend([s, k, Instr::function(Op::Mul)]);
                            c(2.0, code);
                            code.push(Instr::function(Op::Mul));
                        }
                        // cos 2q = cos² q - sin² q
                        (true, true) => code.extend([
                            k,
                            Instr::function(Op::Square),
                            s,
                            Instr::function(Op::Square),
                            Instr::function(Op::Sub),
                        ]),
                    }
                }
            }
        };
        for (&term, &c) in self.terms[j].iter().zip(&self.coefficients[j]) {
            if c == 0.0 || term == Term::Offset {
                continue;
            }
            match term {
                Term::Offset => unreachable!("folded into the constant"),
                Term::Sin | Term::Cos | Term::Sin2 | Term::Cos2 => {
                    let cosine = matches!(term, Term::Cos | Term::Cos2);
                    let doubled = matches!(term, Term::Sin2 | Term::Cos2);
                    sin_cos(&mut code, cosine, doubled, &mut constant);
                    constant(c, &mut code);
                    code.push(Instr::function(Op::Mul));
                }
                Term::Torque { input, scale } => {
                    code.push(Instr::var(input as u16));
                    constant(c / scale, &mut code);
                    code.push(Instr::function(Op::Mul));
                }
            }
            code.push(Instr::function(Op::Add));
        }
        Model {
            program: Program::new(code, constants),
            scaling: (1.0, 0.0),
        }
    }
}

/// Basis function `term` at joint angle `angle`, reading layer inputs by index.
fn value(term: Term, angle: f64, input: impl Fn(usize) -> f64) -> f64 {
    let (s, c) = angle.sin_cos();
    match term {
        Term::Offset => 1.0,
        Term::Sin => s,
        Term::Cos => c,
        Term::Sin2 => 2.0 * s * c,
        Term::Cos2 => c * c - s * s,
        Term::Torque { input: k, scale } => input(k) / scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpcal_vm::Dataset;

    /// A joint model whose terms have known coefficients, over inputs laid
    /// out as `names`.
    fn model_over(names: &[&str], angles: Vec<Angle>, torque: Option<usize>) -> JointModel {
        let dof = angles.len();
        let mut terms = vec![vec![Term::Offset, Term::Sin, Term::Cos, Term::Sin2, Term::Cos2]; dof];
        if let Some(input) = torque {
            terms[dof - 1].push(Term::Torque { input, scale: 40.0 });
        }
        let coefficients = terms
            .iter()
            .enumerate()
            .map(|(j, t)| {
                (0..t.len())
                    .map(|k| 1e-4 * (1.0 + j as f64) * (k as f64 - 2.5))
                    .collect()
            })
            .collect();
        assert!(names.len() >= dof);
        JointModel {
            angles,
            terms,
            coefficients,
        }
    }

    /// The combined program computes the evolved part plus exactly the model's
    /// values, whether the angles come as joints or as sines and cosines.
    #[test]
    fn the_combined_program_adds_the_model_to_the_evolved_part() {
        let rows: Vec<PoseInputs> = (0..40)
            .map(|i| {
                let t = i as f64 * 0.37;
                (vec![t.sin() * 2.5, (1.3 * t).cos() * 2.0], Vec::new())
            })
            .collect();
        let columns_of = |layout: &str| -> Vec<Vec<f64>> {
            let mut columns: Vec<Vec<f64>> = Vec::new();
            for (q, _) in &rows {
                let mut row = Vec::new();
                if layout == "joints" {
                    row.extend(q);
                } else {
                    for v in q {
                        row.extend([v.sin(), v.cos()]);
                    }
                }
                row.push(30.0 * q[1].cos()); // tau2
                columns.resize(row.len(), Vec::new());
                for (c, v) in columns.iter_mut().zip(row) {
                    c.push(v);
                }
            }
            columns
        };
        let cases = [
            (
                vec!["q1", "q2", "tau2"],
                vec![Angle::Joint(0), Angle::Joint(1)],
                2,
                "joints",
            ),
            (
                vec!["sin_q1", "cos_q1", "sin_q2", "cos_q2", "tau2"],
                vec![
                    Angle::Trig { sin: 0, cos: 1 },
                    Angle::Trig { sin: 2, cos: 3 },
                ],
                4,
                "trig",
            ),
        ];
        for (names, angles, tau, layout) in cases {
            let model = model_over(&names, angles, Some(tau));
            let columns = columns_of(layout);
            let expected = model.values(&rows, &columns);
            let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
            let data = Dataset::from_columns(names.clone(), columns.clone()).unwrap();
            // The evolved part: 0.5 * (first input) - 0.25.
            let evolved = Model {
                program: Program::new(vec![Instr::var(0)], Vec::new()),
                scaling: (0.5, -0.25),
            };
            for (j, expected) in expected.iter().enumerate() {
                let combined = model.combined(j, &evolved).predict(&data).unwrap();
                for (i, v) in combined.iter().enumerate() {
                    let want = 0.5 * columns[0][i] - 0.25 + expected[i];
                    assert!(
                        (v - want).abs() < 1e-12,
                        "{layout} joint {j} row {i}: {v} vs {want}"
                    );
                }
            }
        }
    }
}
