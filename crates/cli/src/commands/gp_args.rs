//! The GP engine's flags for the evolved corrections (`gpcal calibrate`).

use anyhow::Result;
use clap::Args;
use gpcal_calibrate::features::FeatureSpec;
use gpcal_calibrate::gp_fit::GpSettings;

/// The GP engine's options for the evolved corrections: the shared search
/// flags with the calibration layers' defaults where they differ from
/// regression's (`SearchSettings::calibration`), and the layers' own.
#[derive(Args)]
#[command(
    mut_arg("max_length", |a| a.default_value("60")),
    mut_arg("init", |a| a.default_value("ramped")),
    mut_arg("local_search_iterations", |a| a.default_value("10")),
    mut_arg("local_search_rows", |a| a.default_value("256"))
)]
pub struct GpArgs {
    #[command(flatten)]
    search: super::search_args::SearchArgs,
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
    /// Share of the fitting poses kept aside to choose each correction from the
    /// Pareto front (and to drop corrections that do not generalise).
    #[arg(long, default_value_t = 0.15)]
    selection_fraction: f64,
    /// Inverse layers: fitting rounds in which each pose's joint targets move
    /// to the correction nearest the evolved programs that still reaches the
    /// measured position (1: the seed paper's fixed targets).
    #[arg(long, default_value_t = 1)]
    coupling_rounds: usize,
    /// Floating-point type the searches evaluate in (f32: twice the SIMD
    /// lanes); the chosen programs are refitted, and predict, in f64.
    #[arg(long, value_enum, default_value = "f32")]
    precision: gpcal_evolve::Precision,
}

impl GpArgs {
    pub(super) fn settings(&self) -> Result<GpSettings> {
        let settings = self.unchecked_settings()?;
        let bytes = settings.validate().map_err(super::flag_error)?;
        super::check_fits(
            &format!(
                "--population {} x --max-length {}",
                self.search.population, self.search.max_length
            ),
            bytes,
        )?;
        Ok(settings)
    }

    fn unchecked_settings(&self) -> Result<GpSettings> {
        Ok(GpSettings {
            search: self.search.settings()?,
            generations: self.generations,
            functions: match &self.functions {
                Some(names) => Some(super::gp_flags::functions(names)?),
                None => None,
            },
            inputs: FeatureSpec::parse(&self.gp_inputs)?,
            selection_fraction: self.selection_fraction,
            coupling_rounds: self.coupling_rounds,
            precision: self.precision,
            progress: None,
            stop: Default::default(),
        })
    }
}
