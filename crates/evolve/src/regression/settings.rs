//! What a regression run is asked for, in the user's terms (`gpcal regress`'s
//! flags, the Python package's keywords), and the policies that turn them
//! into the engine's [`Config`]: the `auto` choices of constants and weights.

use gpcal_vm::Op;

use crate::config::{Config, ConfigError, PoleCheck, Replacement};
use crate::primitives::{Constants, PrimitiveSet};
use crate::search_settings::SearchSettings;

pub use crate::search_settings::Init;

/// The weight a new weighted leaf `w * x` starts with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum InitialWeights {
    /// `one` with local search, `random` without.
    Auto,
    One,
    /// Drawn like a constant.
    Random,
}

impl InitialWeights {
    /// Whether new weighted leaves draw a random weight. With local search
    /// the weights are fitted anyway, and a start at 1 leaves its few
    /// iterations for the fit rather than for undoing a small random weight
    /// (the better median on Poly-10 with 10 iterations); without it, a
    /// random start is the only way an input's scale moves far.
    pub fn random(self, local_search: bool) -> bool {
        match self {
            InitialWeights::Auto => !local_search,
            InitialWeights::One => false,
            InitialWeights::Random => true,
        }
    }
}

/// The distribution of random constants and weights: given, or `auto`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConstantsChoice {
    Auto,
    Given(Constants),
}

impl ConstantsChoice {
    /// Without local search, constants move only by mutation, and a normal
    /// draw's tails reach coefficients of several units that small steps take
    /// long to find (Friedman-I and Nikuradse-I gain, Airfoil loses a little).
    /// With it the constants are fitted, and those tails start some programs
    /// where ten iterations do not recover (Poly-10 does better uniform).
    pub fn resolve(self, local_search: bool) -> Constants {
        match self {
            ConstantsChoice::Given(constants) => constants,
            ConstantsChoice::Auto if local_search => Constants::KOZA,
            ConstantsChoice::Auto => Constants::OPERON,
        }
    }
}

impl std::str::FromStr for ConstantsChoice {
    type Err = String;

    /// `auto`, or a distribution ([`Constants`]' `normal:MEAN,SD`, `uniform:LOW,HIGH`).
    fn from_str(text: &str) -> Result<ConstantsChoice, String> {
        if text.trim() == "auto" {
            return Ok(ConstantsChoice::Auto);
        }
        text.parse()
            .map(ConstantsChoice::Given)
            .map_err(|e: String| e.replace("expected normal", "expected auto, normal"))
    }
}

impl std::fmt::Display for ConstantsChoice {
    /// What [`FromStr`](std::str::FromStr) reads back: `auto` or the distribution.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConstantsChoice::Auto => write!(f, "auto"),
            ConstantsChoice::Given(c) => write!(f, "{c}"),
        }
    }
}

/// One regression run's settings; the defaults are `gpcal regress`'s.
#[derive(Clone, Debug, PartialEq)]
pub struct RegressionSettings {
    /// What every search takes (population, limits, seed, local search, ...).
    pub search: SearchSettings,
    pub generations: usize,
    pub functions: Vec<Op>,
    pub crossover_probability: f64,
    pub mutation_probability: f64,
    pub linear_scaling: bool,
    pub initial_weights: InitialWeights,
    pub constants: ConstantsChoice,
    pub max_evaluations: Option<u64>,
    pub target_fitness: Option<f64>,
    pub sample_rows: Option<usize>,
    pub replacement: Replacement,
    pub pole_check: PoleCheck,
    /// Which front member becomes the model.
    pub selection: super::Selection,
    /// Prune the chosen member: subtrees that change nothing on the training
    /// rows (training R^2 within [`super::PRUNE_TOLERANCE`]) go.
    pub prune: bool,
}

impl Default for RegressionSettings {
    fn default() -> Self {
        let base = Config::regression(PrimitiveSet::new(&[Op::Add], 1));
        RegressionSettings {
            search: SearchSettings::default(),
            generations: base.generations,
            functions: vec![Op::Add, Op::Sub, Op::Mul, Op::Div],
            crossover_probability: base.crossover_probability,
            mutation_probability: base.mutation_probability,
            linear_scaling: base.linear_scaling,
            initial_weights: InitialWeights::Auto,
            constants: ConstantsChoice::Auto,
            max_evaluations: None,
            target_fitness: None,
            sample_rows: None,
            replacement: base.replacement,
            pole_check: base.pole_check,
            selection: super::Selection::default(),
            prune: true,
        }
    }
}

impl RegressionSettings {
    /// The member that becomes the model, and whether it is pruned.
    pub fn choice(&self) -> super::ModelChoice {
        super::ModelChoice {
            selection: self.selection,
            prune: self.prune,
        }
    }

    /// Whether new individuals get local search at all.
    pub fn local_search(&self) -> bool {
        self.search.local_search()
    }

    /// The engine's configuration for `inputs` input columns, validated.
    pub fn config(&self, inputs: usize) -> Result<Config, ConfigError> {
        let fail = |field: &'static str, message: String| Err(ConfigError { field, message });
        let search = &self.search;
        if !(0.0..=1.0).contains(&search.local_search_probability) {
            return fail(
                "local_search_probability",
                format!("must be in [0, 1], got {}", search.local_search_probability),
            );
        }
        if let Some(op) = self.functions.iter().find(|op| op.is_leaf()) {
            return fail("functions", format!("`{}` is not a function", op.name()));
        }
        let local_search = self.local_search();
        let set = PrimitiveSet {
            weighted_variables: search.weighted_variables,
            random_weights: self.initial_weights.random(local_search),
            constants: self.constants.resolve(local_search),
            ..PrimitiveSet::new(&self.functions, inputs)
        };
        let mut config = Config::regression(set);
        search.apply_to(&mut config);
        config.generations = self.generations;
        config.crossover_probability = self.crossover_probability;
        config.mutation_probability = self.mutation_probability;
        config.linear_scaling = self.linear_scaling;
        config.max_evaluations = self.max_evaluations;
        config.target_fitness = self.target_fitness;
        config.sample_rows = self.sample_rows;
        config.pole_check = self.pole_check;
        config.replacement = self.replacement;
        config.validate()?;
        Ok(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_kinds_parse_and_print_back() {
        for text in ["normal:0,1", "uniform:-1,1", "normal:2.5,0", "uniform:3,3"] {
            assert_eq!(text.parse::<Constants>().unwrap().to_string(), text);
        }
        assert_eq!(
            " uniform: -2 , 0.5".parse::<ConstantsChoice>(),
            Ok(ConstantsChoice::Given(Constants::Uniform {
                low: -2.0,
                high: 0.5
            }))
        );
    }

    #[test]
    fn auto_is_normal_without_local_search_and_uniform_with_it() {
        let auto: ConstantsChoice = "auto".parse().unwrap();
        assert_eq!(auto.resolve(false), Constants::OPERON);
        assert_eq!(auto.resolve(true), Constants::KOZA);
        let given: ConstantsChoice = "normal:0,2".parse().unwrap();
        assert_eq!(given.resolve(true), given.resolve(false));
    }

    #[test]
    fn bad_values_name_what_is_wrong() {
        let cases = [
            ("normal", "expected auto, normal:MEAN,SD"),
            ("normal:1", "expected two numbers"),
            ("normal:0,x", "`x` is not a finite number"),
            ("normal:0,inf", "`inf` is not a finite number"),
            ("normal:0,-1", "negative"),
            ("uniform:1,-1", "runs backwards"),
            ("gamma:1,1", "unknown distribution `gamma`"),
        ];
        for (text, message) in cases {
            let error = text.parse::<ConstantsChoice>().unwrap_err();
            assert!(error.contains(message), "{text}: {error}");
        }
    }

    #[test]
    fn the_defaults_make_the_regression_preset() {
        let config = RegressionSettings::default().config(3).unwrap();
        let preset = Config::regression(PrimitiveSet {
            weighted_variables: true,
            random_weights: true,
            constants: Constants::OPERON,
            ..PrimitiveSet::new(&[Op::Add, Op::Sub, Op::Mul, Op::Div], 3)
        });
        assert_eq!(format!("{config:?}"), format!("{preset:?}"));
    }

    #[test]
    fn settings_the_engine_refuses_name_their_field() {
        let field = |s: RegressionSettings| s.config(2).unwrap_err().field;
        let base = RegressionSettings::default;
        assert_eq!(
            field(RegressionSettings {
                search: SearchSettings {
                    init_max_length: 0,
                    ..SearchSettings::default()
                },
                ..base()
            }),
            "init_max_length"
        );
        assert_eq!(
            field(RegressionSettings {
                search: SearchSettings {
                    local_search_probability: 1.5,
                    ..SearchSettings::default()
                },
                ..base()
            }),
            "local_search_probability"
        );
        assert_eq!(
            field(RegressionSettings {
                search: SearchSettings {
                    tournament: 5000,
                    ..SearchSettings::default()
                },
                ..base()
            }),
            "tournament"
        );
    }

    #[test]
    fn the_search_defaults_are_the_regression_preset() {
        let preset = Config::regression(PrimitiveSet::new(&[Op::Add], 1));
        let mut config = preset.clone();
        SearchSettings::default().apply_to(&mut config);
        assert_eq!(format!("{config:?}"), format!("{preset:?}"));
        let calibration = Config::calibration(
            PrimitiveSet::new(&[Op::Add], 1),
            crate::primitives::Limits {
                max_length: 60,
                max_depth: 12,
            },
        );
        let mut config = calibration.clone();
        SearchSettings {
            local_search_iterations: 0,
            ..SearchSettings::calibration()
        }
        .apply_to(&mut config);
        assert_eq!(format!("{config:?}"), format!("{calibration:?}"));
    }
}
