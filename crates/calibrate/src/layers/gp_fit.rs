//! Fitting evolved corrections with the GP engine: one program per output
//! (joint or axis), all outputs in parallel, reproducible for any thread count.

use gpcal_evolve::Config;
use gpcal_evolve::local_search::{least_squares_line, optimise_constants};
use gpcal_evolve::model::Model;
use gpcal_evolve::primitives::{Limits, PrimitiveSet};
use gpcal_evolve::{Precision, RunSummary, SearchSettings, run_targets_observed};
use gpcal_vm::{Dataset, Instr, Op, Program, Real, ValidProgram};

use crate::progress::{GenerationCounter, ProgressSink};
use crate::split::holdout;

use crate::error::CalibrateError;
use crate::features::FeatureSpec;

/// The engine's settings for corrections.
#[derive(Clone, Debug)]
pub struct GpSettings {
    /// What every search takes (population, limits, seed, local search, ...),
    /// with the calibration layers' defaults ([`SearchSettings::calibration`]).
    pub search: SearchSettings,
    /// Generations for every layer (`None`: each layer's [`LayerBudget`]).
    pub generations: Option<usize>,
    /// Functions for every layer (`None`: each layer's [`LayerBudget`]).
    pub functions: Option<Vec<Op>>,
    pub inputs: FeatureSpec,
    /// Fraction of the fitting poses kept aside to choose, among the run's
    /// Pareto front, the program that generalises best (or no correction at all).
    pub selection_fraction: f64,
    /// Inverse layers: rounds of fitting in which each pose's joint targets
    /// move to the correction nearest the programs that still explains what
    /// was measured (1: the paper's fixed targets).
    pub coupling_rounds: usize,
    /// What the searches evaluate in; the chosen programs are refitted and
    /// predict in f64 whatever this is. f32 doubles the SIMD lanes, and the
    /// corrections (a few milliradians, fitted to micro-radians) lose nothing
    /// to its seven digits in the search.
    pub precision: Precision,
    /// Where the searches report their progress (`None`: nowhere).
    pub progress: Option<ProgressSink>,
    /// Raised from outside (Ctrl-C in an interactive caller): every search
    /// ends after its current generation with its best so far, so the
    /// calibration finishes early with what it has.
    pub stop: gpcal_evolve::StopSignal,
}

impl Default for GpSettings {
    fn default() -> Self {
        GpSettings {
            search: SearchSettings::calibration(),
            generations: None,
            functions: None,
            inputs: FeatureSpec::default(),
            selection_fraction: 0.15,
            coupling_rounds: 1,
            precision: Precision::F32,
            progress: None,
            stop: gpcal_evolve::StopSignal::default(),
        }
    }
}

impl GpSettings {
    /// The default settings with `population` programs per output, for
    /// `generations` generations in every layer (a quick look, or a test).
    pub fn sized(population: usize, generations: usize) -> GpSettings {
        let mut settings = GpSettings {
            generations: Some(generations),
            ..GpSettings::default()
        };
        settings.search.population = population;
        settings
    }
}

/// Most coupling rounds: each refits every output; the targets settle in a few.
pub const MAX_COUPLING_ROUNDS: usize = 100;

impl GpSettings {
    /// The engine's configuration for one search: `functions` over `inputs`
    /// variables for `generations`.
    pub fn config(&self, functions: &[Op], generations: usize, inputs: usize) -> Config {
        let search = &self.search;
        let mut config = Config::calibration(
            PrimitiveSet {
                weighted_variables: search.weighted_variables,
                ..PrimitiveSet::new(functions, inputs)
            },
            Limits {
                max_length: search.max_length,
                max_depth: search.max_depth,
            },
        );
        search.apply_to(&mut config);
        config.generations = generations;
        config.stop = self.stop.clone();
        config
    }

    /// Whether the settings make runs the engine accepts, checked before any
    /// fitting starts; with the memory a run's population takes.
    pub fn validate(&self) -> Result<u128, gpcal_evolve::ConfigError> {
        let fail = |field: &'static str, message: String| {
            Err(gpcal_evolve::ConfigError { field, message })
        };
        if !(1..=MAX_COUPLING_ROUNDS).contains(&self.coupling_rounds) {
            return fail(
                "coupling_rounds",
                format!(
                    "must be 1 to {MAX_COUPLING_ROUNDS}, got {}",
                    self.coupling_rounds
                ),
            );
        }
        if !(0.0..0.9).contains(&self.selection_fraction) {
            return fail(
                "selection_fraction",
                format!("must be in [0, 0.9), got {}", self.selection_fraction),
            );
        }
        let probe = self.config(&[Op::Add], self.generations.unwrap_or(1), 1);
        probe.validate()?;
        Ok(probe.population_bytes())
    }
}

/// One evolutionary run per output: its functions and generations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Search {
    pub functions: &'static [Op],
    pub generations: usize,
}

const TRIGONOMETRIC: Search = Search {
    functions: &[Op::Add, Op::Sub, Op::Mul, Op::Sin, Op::Cos],
    generations: 30,
};

/// The searches a kind of layer runs for each output; the held-out poses
/// then choose among all their Pareto fronts at once. Settings that name
/// functions or generations override these for every layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerBudget {
    pub searches: &'static [Search],
}

impl LayerBudget {
    /// Layers of joint angles, torques, deflections and extra inputs.
    pub const GENERAL: LayerBudget = LayerBudget {
        searches: &[TRIGONOMETRIC],
    };
    /// Layers that read the geometric sensitivities (the paper's method over
    /// the nominal model). A correction there is mostly a weighted sum of
    /// some 28 sensitivities and stiffness-times-torque terms: sums and
    /// products of inputs that already hold the joints' sines and cosines.
    /// Evolved without `sin cos` and for 45 generations it removes 90-92 %
    /// of the simulated Puma 560's and IRB 120's error (GP seeds 1-3)
    /// against 86.7-88.4 % and 79.1-84.1 % with them; but on the real UR10
    /// the formulas with `sin cos` win (0.29-0.33 mm against 0.35-0.37:
    /// cosines of scaled joint angles), so both searches run and held-out
    /// poses choose per joint.
    pub const SENSITIVITIES: LayerBudget = LayerBudget {
        searches: &[
            Search {
                functions: &[Op::Add, Op::Sub, Op::Mul],
                generations: 45,
            },
            TRIGONOMETRIC,
        ],
    };

    /// The searches to run under `settings`: functions named there make one
    /// search of them; generations named there apply to every search.
    fn resolve(&self, settings: &GpSettings) -> Vec<(Vec<Op>, usize)> {
        let generations = |search: &Search| settings.generations.unwrap_or(search.generations);
        match &settings.functions {
            Some(functions) => vec![(functions.clone(), generations(&self.searches[0]))],
            None => self
                .searches
                .iter()
                .map(|search| (search.functions.to_vec(), generations(search)))
                .collect(),
        }
    }
}

/// One evolved output.
#[derive(Clone, Debug)]
pub struct EvolvedProgram {
    /// What it predicts (`q1`, `dx`, ...).
    pub output: String,
    pub model: Model,
    /// The program in infix, variables named by the features.
    pub infix: String,
    /// Best training fitness (MSE after linear scaling) per generation.
    pub convergence: Vec<f64>,
    /// Predictions are clamped into this range: the targets seen in fitting,
    /// widened by half their span on each side. A correction never extrapolates
    /// far beyond what was measured (a formula can explode outside its data).
    pub bounds: (f64, f64),
}

/// The range a correction may take, from the targets it was fitted on.
pub fn bounds_of(target: &[f64]) -> (f64, f64) {
    let lo = target.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = target.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 0.0);
    }
    let margin = 0.5 * (hi - lo);
    (lo - margin, hi + margin)
}

impl EvolvedProgram {
    pub fn length(&self) -> usize {
        self.model.program.len()
    }
}

/// Evolves one program per target over the feature `tables` (columns named
/// `names`): one table all targets share, or one per target.
///
/// The engine sees a share of the rows; the rest choose, from each run's
/// Pareto front of accuracy against length, the program with the smallest
/// held-out error, or no correction when none beats zero (so a layer never
/// fits noise into the model). The chosen program's constants and scaling are
/// then refitted on every row.
pub fn fit_outputs(
    settings: &GpSettings,
    budget: &LayerBudget,
    names: &[String],
    tables: Vec<Vec<Vec<f64>>>,
    outputs: &[&str],
    targets: &[Vec<f64>],
) -> Result<Vec<EvolvedProgram>, CalibrateError> {
    let engine = |e: gpcal_evolve::EngineError| CalibrateError::Options(format!("GP: {e}"));
    if !(tables.len() == 1 || tables.len() == targets.len()) {
        return Err(CalibrateError::Options(format!(
            "GP inputs: {} input tables for {} outputs",
            tables.len(),
            targets.len()
        )));
    }
    let datasets = tables
        .into_iter()
        .map(|columns| Dataset::from_columns(names.to_vec(), columns))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| CalibrateError::Options(format!("GP inputs: {e}")))?;
    let rows = datasets[0].rows();
    let (train_rows, check_rows) = if settings.selection_fraction > 0.0 && rows >= 20 {
        holdout(
            rows,
            settings.selection_fraction,
            settings.search.seed ^ 0x005e_1ec7,
        )
    } else {
        ((0..rows).collect(), Vec::new())
    };
    let train: Vec<Dataset<f64>> = datasets
        .iter()
        .map(|d| d.select_rows(&train_rows))
        .collect();
    let check: Vec<Dataset<f64>> = datasets
        .iter()
        .map(|d| d.select_rows(&check_rows))
        .collect();
    let pick = |t: &Vec<f64>, r: &[usize]| -> Vec<f64> { r.iter().map(|&i| t[i]).collect() };
    let train_targets: Vec<Vec<f64>> = targets.iter().map(|t| pick(t, &train_rows)).collect();

    let mut runs_per_search = Vec::new();
    let searches = budget.resolve(settings);
    let train_refs: Vec<&Dataset<f64>> = train.iter().collect();
    // The f32 copy is made once, for every search.
    let narrow = match settings.precision {
        Precision::F64 => None,
        Precision::F32 => Some((
            train
                .iter()
                .map(narrowed::<f32>)
                .collect::<Result<Vec<_>, _>>()?,
            train_targets
                .iter()
                .map(|t| t.iter().map(|&v| f32::from_f64(v)).collect::<Vec<f32>>())
                .collect::<Vec<_>>(),
        )),
    };
    for (search, (functions, generations)) in searches.iter().enumerate() {
        let config = settings.config(functions, *generations, names.len());
        let counter = GenerationCounter::new(
            settings.progress.as_ref(),
            search,
            searches.len(),
            generations * train_targets.len(),
        );
        let observer = |_, _| counter.tick();
        let runs = match &narrow {
            None => run_targets_observed(&config, &train_refs, &train_targets, &observer),
            Some((train, targets)) => {
                let train_refs: Vec<&Dataset<f32>> = train.iter().collect();
                run_targets_observed(&config, &train_refs, targets, &observer)
            }
        }
        .map_err(engine)?;
        runs_per_search.push(runs);
    }
    let mut out = Vec::with_capacity(outputs.len());
    for (k, (output, target)) in outputs.iter().zip(targets).enumerate() {
        let table = k.min(datasets.len() - 1);
        let (data, check) = (&datasets[table], &check[table]);
        let check_target = pick(target, &check_rows);
        let runs: Vec<&RunSummary> = runs_per_search.iter().map(|r| &r[k]).collect();
        // (held-out MSE, program, the run it came from)
        let best: Option<(f64, Program, usize)> = if check_rows.is_empty() {
            // Nothing to choose by: the first search's best on its own rows.
            Some((0.0, runs[0].best.program.clone(), 0))
        } else {
            let mut best: Option<(f64, Program, usize)> = None;
            for (r, run) in runs.iter().enumerate() {
                for member in run.front.members() {
                    let model = Model {
                        program: member.program.clone(),
                        scaling: member.scaling,
                    };
                    let Ok(predicted) = model.predict(check) else {
                        continue;
                    };
                    let Some(mse) = significant_mse(&predicted, &check_target) else {
                        continue;
                    };
                    if best.as_ref().is_none_or(|(b, _, _)| mse < *b) {
                        best = Some((mse, member.program.clone(), r));
                    }
                }
            }
            best
        };
        let chosen_run = best.as_ref().map_or(0, |(_, _, r)| *r);
        let model = match best {
            Some((_, program, _)) => refit(
                program,
                data,
                target,
                settings.search.local_search_iterations.max(30),
            ),
            None => Model {
                program: Program {
                    code: vec![Instr::constant(0)],
                    constants: vec![0.0],
                },
                scaling: (0.0, 0.0),
            },
        };
        out.push(EvolvedProgram {
            output: output.to_string(),
            infix: gpcal_vm::infix::print(&model.program, names),
            model,
            convergence: runs[chosen_run]
                .history
                .iter()
                .map(|g| g.best_fitness)
                .collect(),
            bounds: bounds_of(target),
        });
    }
    Ok(out)
}

/// `data` in the search's precision `T`, row weights and all.
fn narrowed<T: Real>(data: &Dataset<f64>) -> Result<Dataset<T>, CalibrateError> {
    // Conversion saturates: anything beyond the largest `T` would be searched
    // as that instead of itself.
    let largest = T::from_f64(f64::MAX).to_f64();
    for (name, column) in data.names().iter().zip(data.columns()) {
        if let Some(v) = column.iter().find(|v| v.abs() > largest) {
            return Err(CalibrateError::Options(format!(
                "GP input `{name}` holds {v:e}, beyond the search's precision (use f64)"
            )));
        }
    }
    let convert = |column: &[f64]| column.iter().map(|&v| T::from_f64(v)).collect();
    let columns = data.columns().iter().map(|c| convert(c)).collect();
    let narrow = Dataset::from_columns(data.names().to_vec(), columns);
    let narrow = match data.weights() {
        Some(weights) => narrow.and_then(|d| d.with_weights(convert(weights))),
        None => narrow,
    };
    narrow.map_err(|e| CalibrateError::Options(format!("GP inputs in the search's precision: {e}")))
}

/// Held-out poses per standard error a correction must beat no correction by.
const SIGNIFICANCE: f64 = 2.0;

/// The held-out MSE of `predicted`, when it beats predicting zero by more
/// than [`SIGNIFICANCE`] standard errors of the paired per-pose difference
/// of absolute errors: on a few dozen poses a correction that only fits noise
/// beats zero about half the time, and would add its noise to every command.
/// Absolute, not squared, errors: joint targets are heavy-tailed (a pose or
/// two at ten times the median), and squared gains let those few decide the
/// variance (measured: a simulated IRB 120's q5 correction, 45 times better
/// than zero on the fitting poses, was refused at 1.5 standard errors, and
/// the layer left 0.26 mm instead of 0.11).
fn significant_mse(predicted: &[f64], target: &[f64]) -> Option<f64> {
    let n = target.len() as f64;
    let gains: Vec<f64> = predicted
        .iter()
        .zip(target)
        .map(|(p, t)| t.abs() - (p - t).abs())
        .collect();
    let mean = gains.iter().sum::<f64>() / n;
    let variance = gains.iter().map(|g| (g - mean) * (g - mean)).sum::<f64>() / (n - 1.0).max(1.0);
    let mse = predicted
        .iter()
        .zip(target)
        .map(|(p, t)| (p - t) * (p - t))
        .sum::<f64>()
        / n;
    (mean.is_finite() && mse.is_finite() && mean > SIGNIFICANCE * (variance / n).sqrt())
        .then_some(mse)
}

/// The chosen structure's constants and linear scaling, fitted on every row,
/// its constant subtrees folded.
fn refit(program: Program, data: &Dataset<f64>, target: &[f64], iterations: usize) -> Model {
    let Ok(valid) = ValidProgram::new(program.clone(), data.num_vars()) else {
        return Model {
            program,
            scaling: (0.0, 0.0),
        };
    };
    // Evolution leaves constant subtrees (`sin(4519.4)`, `c1 + c2`): folded,
    // the formula is shorter and predicts the same bits in f64.
    let program = optimise_constants(&valid, data, target, iterations, true)
        .program
        .fold_constant_subtrees();
    let model = Model {
        program,
        scaling: (1.0, 0.0),
    };
    let raw = model.predict(data).unwrap_or_default();
    let scaling = if raw.len() == target.len() && raw.iter().all(|v| v.is_finite()) {
        least_squares_line(&raw, target)
    } else {
        (0.0, 0.0)
    };
    Model {
        program: model.program,
        scaling,
    }
}

/// Evaluates the programs on one pose's feature rows (one shared, or one per
/// program), as tiny datasets of one row.
pub fn predict_row(programs: &[EvolvedProgram], names: &[String], rows: &[Vec<f64>]) -> Vec<f64> {
    let tables: Vec<Vec<Vec<f64>>> = rows
        .iter()
        .map(|row| row.iter().map(|v| vec![*v]).collect())
        .collect();
    predict_columns(programs, names, &tables)
        .into_iter()
        .map(|v| v[0])
        .collect()
}

/// Every program's clamped predictions over feature `tables` (one shared, or
/// one per program; outer index of the result: program).
pub fn predict_columns(
    programs: &[EvolvedProgram],
    names: &[String],
    tables: &[Vec<Vec<f64>>],
) -> Vec<Vec<f64>> {
    let rows = tables.first().and_then(|t| t.first()).map_or(0, Vec::len);
    let datasets: Option<Vec<Dataset<f64>>> = tables
        .iter()
        .map(|columns| Dataset::from_columns(names.to_vec(), columns.to_vec()).ok())
        .collect();
    let Some(datasets) = datasets.filter(|d| d.len() == 1 || d.len() == programs.len()) else {
        return vec![vec![0.0; rows]; programs.len()];
    };
    programs
        .iter()
        .enumerate()
        .map(|(k, p)| {
            p.model
                .predict(&datasets[k.min(datasets.len() - 1)])
                .unwrap_or_else(|_| vec![0.0; rows])
                .into_iter()
                .map(|x| x.clamp(p.bounds.0, p.bounds.1))
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic, roughly uniform sequence in [-1, 1).
    fn wobble(i: usize, salt: f64) -> f64 {
        ((i as f64 * 12.9898 + salt).sin() * 43_758.545).fract() * 2.0 - 1.0
    }

    #[test]
    fn a_fit_of_pure_noise_is_refused() {
        let target: Vec<f64> = (0..30).map(|i| wobble(i, 0.0)).collect();
        let predicted: Vec<f64> = (0..30).map(|i| wobble(i, 7.0)).collect();
        assert_eq!(significant_mse(&predicted, &target), None);
    }

    #[test]
    fn a_good_fit_of_heavy_tailed_targets_is_kept() {
        // 28 poses, two of them ten times the others; the prediction gets
        // every pose to within a fifth of its size.
        let target: Vec<f64> = (0..28)
            .map(|i| (if i % 14 == 3 { 10.0 } else { 1.0 }) * (0.5 + 0.5 * wobble(i, 1.0).abs()))
            .collect();
        let predicted: Vec<f64> = target
            .iter()
            .enumerate()
            .map(|(i, t)| t * (1.0 + 0.2 * wobble(i, 2.0)))
            .collect();
        let mse = significant_mse(&predicted, &target).expect("kept");
        let zero = target.iter().map(|t| t * t).sum::<f64>() / 28.0;
        assert!(mse < 0.2 * zero, "{mse} vs {zero}");
    }

    #[test]
    fn named_functions_make_one_search_and_generations_apply_to_all() {
        let defaults = GpSettings::default();
        let both = LayerBudget::SENSITIVITIES.resolve(&defaults);
        assert_eq!(both.len(), 2);
        assert_eq!(both[0], (vec![Op::Add, Op::Sub, Op::Mul], 45));
        let named = GpSettings {
            functions: Some(vec![Op::Add, Op::Cos]),
            generations: Some(7),
            ..GpSettings::default()
        };
        assert_eq!(
            LayerBudget::SENSITIVITIES.resolve(&named),
            vec![(vec![Op::Add, Op::Cos], 7)]
        );
        let generations_only = GpSettings {
            generations: Some(7),
            ..GpSettings::default()
        };
        assert!(
            LayerBudget::SENSITIVITIES
                .resolve(&generations_only)
                .iter()
                .all(|(_, g)| *g == 7)
        );
    }

    /// Two searches, one whose functions cannot express the target: the
    /// held-out poses pick the other's program.
    #[test]
    fn held_out_poses_choose_among_every_search() {
        const BUDGET: LayerBudget = LayerBudget {
            searches: &[
                Search {
                    functions: &[Op::Add, Op::Sub],
                    generations: 8,
                },
                Search {
                    functions: &[Op::Add, Op::Mul, Op::Sin],
                    generations: 8,
                },
            ],
        };
        let x: Vec<f64> = (0..200).map(|i| 3.0 * wobble(i, 3.0)).collect();
        let target: Vec<f64> = x.iter().map(|v| (2.0 * v).sin()).collect();
        let mut settings = GpSettings::default();
        settings.search.population = 300;
        let names = vec!["x".to_string()];
        let fitted = fit_outputs(
            &settings,
            &BUDGET,
            &names,
            vec![vec![x.clone()]],
            &["y"],
            std::slice::from_ref(&target),
        )
        .unwrap();
        let program = &fitted[0].model.program;
        assert!(
            program.code.iter().any(|i| i.op == Op::Sin),
            "chose {}",
            fitted[0].infix
        );
        let predicted = fitted[0]
            .model
            .predict(&Dataset::from_columns(names, vec![x]).unwrap())
            .unwrap();
        let mse = predicted
            .iter()
            .zip(&target)
            .map(|(p, t)| (p - t) * (p - t))
            .sum::<f64>()
            / 200.0;
        assert!(mse < 0.05, "{} has MSE {mse}", fitted[0].infix);
    }

    /// A correction's size (milliradians) in either precision: the f32
    /// search finds a structure whose f64 refit fits as the f64 search's does.
    #[test]
    fn either_precision_fits_a_correction() {
        let q: Vec<f64> = (0..300).map(|i| 2.5 * wobble(i, 5.0)).collect();
        let target: Vec<f64> = q.iter().map(|v| 2e-3 * v.cos() - 4e-4 * v).collect();
        let names = vec!["q".to_string()];
        let data = Dataset::from_columns(names.clone(), vec![q.clone()]).unwrap();
        for precision in [Precision::F32, Precision::F64] {
            let mut settings = GpSettings::sized(200, 10);
            settings.precision = precision;
            let fitted = fit_outputs(
                &settings,
                &LayerBudget::GENERAL,
                &names,
                vec![vec![q.clone()]],
                &["q1"],
                std::slice::from_ref(&target),
            )
            .unwrap();
            let predicted = fitted[0].model.predict(&data).unwrap();
            let rms = (predicted
                .iter()
                .zip(&target)
                .map(|(p, t)| (p - t) * (p - t))
                .sum::<f64>()
                / 300.0)
                .sqrt();
            assert!(
                rms < 1e-6,
                "{precision:?}: {} leaves {rms} rad",
                fitted[0].infix
            );
        }
    }

    /// An input f32 cannot hold is refused by name, not searched as the
    /// largest f32.
    #[test]
    fn inputs_beyond_f32_are_refused_by_name() {
        let names = vec!["q".to_string(), "pressure_pa".to_string()];
        let q: Vec<f64> = (0..60).map(|i| wobble(i, 1.0)).collect();
        let huge = vec![1e39; 60];
        let result = fit_outputs(
            &GpSettings::sized(50, 2),
            &LayerBudget::GENERAL,
            &names,
            vec![vec![q.clone(), huge]],
            &["q1"],
            &[q],
        );
        let message = result.unwrap_err().to_string();
        assert!(
            message.contains("`pressure_pa`") && message.contains("f64"),
            "{message}"
        );
    }
}
