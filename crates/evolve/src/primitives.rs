//! What programs are built from, and how big they may grow.

use gpcal_vm::{Instr, Op, Program};
use rand::{Rng, RngExt};

/// Length and depth limits every operator respects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    pub max_length: usize,
    pub max_depth: usize,
}

/// The distribution ephemeral random constants are drawn from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Constants {
    /// Uniformly from `[low, high)` (Koza's R terminal; gplearn's `const_range`).
    Uniform { low: f64, high: f64 },
    /// Normally (Operon's coefficient initialiser draws from N(0, 1)): mostly
    /// small, but now and then a constant several units away, which variation
    /// alone would take many steps to reach.
    Normal { mean: f64, sd: f64 },
}

impl std::str::FromStr for Constants {
    type Err = String;

    /// `normal:MEAN,SD` or `uniform:LOW,HIGH` (what [`Constants`]' `Display` writes).
    fn from_str(text: &str) -> Result<Constants, String> {
        let (kind, numbers) = text
            .split_once(':')
            .ok_or("expected normal:MEAN,SD or uniform:LOW,HIGH")?;
        let (a, b) = numbers
            .split_once(',')
            .ok_or_else(|| format!("`{numbers}`: expected two numbers, A,B"))?;
        let number = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("`{s}` is not a finite number"))
        };
        let (a, b) = (number(a)?, number(b)?);
        match kind.trim() {
            "normal" if b >= 0.0 => Ok(Constants::Normal { mean: a, sd: b }),
            "normal" => Err(format!("the standard deviation {b} is negative")),
            "uniform" if a <= b => Ok(Constants::Uniform { low: a, high: b }),
            "uniform" => Err(format!("the range {a},{b} runs backwards")),
            other => Err(format!(
                "unknown distribution `{other}` (normal or uniform)"
            )),
        }
    }
}

impl std::fmt::Display for Constants {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Constants::Normal { mean, sd } => write!(f, "normal:{mean},{sd}"),
            Constants::Uniform { low, high } => write!(f, "uniform:{low},{high}"),
        }
    }
}

impl Constants {
    /// Koza's range, the engine's default.
    pub const KOZA: Constants = Constants::Uniform {
        low: -1.0,
        high: 1.0,
    };
    /// Operon's coefficient initialiser.
    pub const OPERON: Constants = Constants::Normal { mean: 0.0, sd: 1.0 };

    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match *self {
            Constants::Uniform { low, high } if low < high => rng.random_range(low..high),
            Constants::Uniform { low, .. } => low,
            Constants::Normal { mean, sd } => {
                // Box-Muller's cosine half, from two uniforms: `u` in (0, 1]
                // keeps the logarithm finite.
                let u = 1.0 - rng.random::<f64>();
                let v: f64 = rng.random();
                mean + sd * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            }
        }
    }
}

/// The function and terminal sets (Koza's F and T, with the ephemeral random constant R).
#[derive(Clone, Debug, PartialEq)]
pub struct PrimitiveSet {
    pub functions: Vec<Op>,
    pub num_vars: usize,
    /// How ephemeral random constants (and random weights) are drawn.
    pub constants: Constants,
    /// Probability that a new terminal is a variable rather than a constant.
    pub variable_probability: f64,
    /// New variables enter as weighted leaves `w * x` with `w = 1` (one
    /// node, as Operon's): local search then scales every input without
    /// structure search having to find a constant and a product for it.
    pub weighted_variables: bool,
    /// New weighted leaves draw their weight like a constant (from
    /// `constants`) instead of 1, as Operon draws its leaves'
    /// coefficients: without local search, the scale of each input is then
    /// searched from the start rather than only by small perturbations.
    pub random_weights: bool,
}

impl PrimitiveSet {
    /// Functions and variables, constants in `[-1, 1]`, terminals half variables.
    pub fn new(functions: &[Op], num_vars: usize) -> Self {
        let functions: Vec<Op> = functions
            .iter()
            .copied()
            .filter(|op| !op.is_leaf())
            .collect();
        PrimitiveSet {
            functions,
            num_vars,
            constants: Constants::KOZA,
            variable_probability: 0.5,
            weighted_variables: false,
            random_weights: false,
        }
    }

    pub(crate) fn random_function<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        max_arity: usize,
    ) -> Option<Op> {
        let fitting: Vec<Op> = self
            .functions
            .iter()
            .copied()
            .filter(|op| op.arity() <= max_arity)
            .collect();
        (!fitting.is_empty()).then(|| fitting[rng.random_range(0..fitting.len())])
    }

    pub(crate) fn random_constant<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.constants.draw(rng)
    }

    /// Append a random terminal to `program` (one node): a variable
    /// (weighted, with weight 1 or a random one, if the set says so) or a
    /// random constant.
    pub(crate) fn push_terminal<R: Rng + ?Sized>(&self, rng: &mut R, program: &mut Program) {
        if self.num_vars > 0 && rng.random_bool(self.variable_probability.clamp(0.0, 1.0)) {
            let variable = rng.random_range(0..self.num_vars) as u16;
            if self.weighted_variables {
                program
                    .code
                    .push(Instr::weighted(variable, program.constants.len() as u16));
                let weight = if self.random_weights {
                    self.random_constant(rng)
                } else {
                    1.0
                };
                program.constants.push(weight);
            } else {
                program.code.push(Instr::var(variable));
            }
        } else {
            let value = self.random_constant(rng);
            program
                .code
                .push(Instr::constant(program.constants.len() as u16));
            program.constants.push(value);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    fn draws(constants: Constants, seed: u64) -> Vec<f64> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        (0..20_000).map(|_| constants.draw(&mut rng)).collect()
    }

    #[test]
    fn normal_constants_have_the_asked_mean_spread_and_tails() {
        let values = draws(Constants::Normal { mean: 2.0, sd: 0.5 }, 3);
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        // Standard errors on 20,000 draws: 0.0035 for the mean, 0.0025 for sd.
        assert!((mean - 2.0).abs() < 0.02, "{mean}");
        assert!((sd - 0.5).abs() < 0.015, "{sd}");
        // P(|z| > 2) = 4.55 % for a normal; a uniform of this sd has none.
        let tails = values.iter().filter(|v| (*v - 2.0).abs() > 1.0).count() as f64 / n;
        assert!((0.040..0.051).contains(&tails), "{tails}");
        assert!(values.iter().all(|v| v.is_finite()));
        assert_eq!(values, draws(Constants::Normal { mean: 2.0, sd: 0.5 }, 3));
    }

    #[test]
    fn uniform_constants_stay_in_their_range_and_a_point_range_is_its_value() {
        let values = draws(
            Constants::Uniform {
                low: -1.0,
                high: 3.0,
            },
            4,
        );
        assert!(values.iter().all(|v| (-1.0..3.0).contains(v)));
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        assert!((mean - 1.0).abs() < 0.03, "{mean}");
        let point = draws(
            Constants::Uniform {
                low: 0.5,
                high: 0.5,
            },
            5,
        );
        assert!(point.iter().all(|&v| v == 0.5));
    }
}
