//! The GP engine's flags for the evolved corrections (`gpcal calibrate`).

use anyhow::Result;
use clap::Args;
use gpcal_calibrate::features::FeatureSpec;
use gpcal_calibrate::gp_fit::GpSettings;

/// The GP engine's options for the evolved corrections.
#[derive(Args)]
pub struct GpArgs {
    /// GP population per output (joint or axis).
    #[arg(long, default_value_t = 1000)]
    population: usize,
    /// Generations of every search [default: 30; layers that read the
    /// geometric sensitivities (gp-inverse) run a second search of 45].
    #[arg(long)]
    generations: Option<usize>,
    /// Functions, comma-separated, for one search per layer:
    /// add,sub,mul,div,aq,neg,square,abs,sin,cos,tanh,exp,log,sqrt [default:
    /// add,sub,mul,sin,cos; layers that read the geometric sensitivities run
    /// a second search of add,sub,mul (their inputs hold the joints' sines
    /// and cosines), and held-out poses choose between the two].
    #[arg(long, value_delimiter = ',')]
    functions: Option<Vec<String>>,
    #[arg(long, default_value_t = 60)]
    max_length: usize,
    #[arg(long, default_value_t = 12)]
    max_depth: usize,
    #[arg(long, default_value_t = 5)]
    tournament: usize,
    /// Inputs the corrections may read: joints, trig (sin/cos of joints), torque
    /// (nominal gravity torques), deflection (Jacobian times torque: the tool
    /// displacement per unit joint compliance; forward layers only),
    /// sensitivity (per joint, the correction a unit error of each geometric
    /// parameter calls for; inverse layers over the nominal geometry only,
    /// i.e. gp-inverse), extra (the file's extra columns).
    #[arg(
        long,
        default_value = "joints,trig,torque,deflection,sensitivity,extra"
    )]
    gp_inputs: String,
    /// Seed of the evolution (the same seed gives the same models on any thread count).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Wall-clock budget per evolved output and search, seconds (results then depend on machine speed).
    #[arg(long)]
    time_limit: Option<f64>,
    /// Levenberg-Marquardt iterations on each new program's constants (0: off,
    /// about 10x faster and clearly less accurate on real data).
    #[arg(long, default_value_t = 10)]
    local_search_iterations: usize,
    /// Chance that a new program gets the local search.
    #[arg(long, default_value_t = 1.0)]
    local_search_probability: f64,
    /// Share of the fitting poses kept aside to choose each correction from the
    /// Pareto front (and to drop corrections that do not generalise).
    #[arg(long, default_value_t = 0.15)]
    selection_fraction: f64,
    /// Inverse layers: fitting rounds in which each pose's joint targets move
    /// to the correction nearest the evolved programs that still reaches the
    /// measured position (1: the seed paper's fixed targets).
    #[arg(long, default_value_t = 1)]
    coupling_rounds: usize,
    /// New variables enter the programs as weighted leaves `w * x` (w = 1,
    /// one node), weights the local search then fits.
    #[arg(long, value_enum, default_value = "on")]
    weighted_variables: super::gp_flags::OnOff,
    /// How generation 0 is built: ramped (Koza's ramped half-and-half) or
    /// ptc2 (lengths uniform from 1 to --init-max-length).
    #[arg(long, value_enum, default_value = "ramped")]
    init: gpcal_evolve::regression::Init,
    /// Longest program of generation 0 with --init ptc2.
    #[arg(long, default_value_t = 20)]
    init_max_length: usize,
    /// The mutations a mutated child gets one of, drawn uniformly:
    /// subtree, point, hoist, insert, remove, constant.
    #[arg(long, value_delimiter = ',', default_value = super::gp_flags::ALL_MUTATIONS)]
    mutations: Vec<String>,
}

impl GpArgs {
    pub(super) fn settings(&self) -> Result<GpSettings> {
        let settings = self.unchecked_settings()?;
        let bytes = settings.validate().map_err(super::flag_error)?;
        super::check_fits(
            &format!(
                "--population {} x --max-length {}",
                self.population, self.max_length
            ),
            bytes,
        )?;
        Ok(settings)
    }

    fn unchecked_settings(&self) -> Result<GpSettings> {
        let time_limit = super::time_limit("--time-limit", self.time_limit)?;
        Ok(GpSettings {
            population: self.population,
            generations: self.generations,
            functions: match &self.functions {
                Some(names) => Some(super::gp_flags::functions(names)?),
                None => None,
            },
            max_length: self.max_length,
            max_depth: self.max_depth,
            tournament: self.tournament,
            seed: self.seed,
            time_limit,
            inputs: FeatureSpec::parse(&self.gp_inputs)?,
            local_search_iterations: self.local_search_iterations,
            local_search_probability: self.local_search_probability,
            selection_fraction: self.selection_fraction,
            coupling_rounds: self.coupling_rounds,
            weighted_variables: self.weighted_variables.on(),
            initialisation: self.init.initialisation(self.init_max_length),
            mutations: super::gp_flags::mutations(&self.mutations)?,
        })
    }
}
