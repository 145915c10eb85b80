//! What a checkpoint must agree with to be resumed: every setting that shapes
//! a run (not the stopping criteria, which a resumed run may extend) and a
//! digest of the data, as named text, so a mismatch names the setting.

use gpcal_vm::{Dataset, Real};

use crate::config::Config;
use crate::primitives::Constants;

/// Rows of each column the data digest reads: evenly spaced, so the digest
/// costs the same on ten million rows as on ten thousand.
const DIGEST_ROWS: usize = 4096;

/// `(name, value)` for every setting that decides the run's course, in a
/// fixed order, plus `data` (rows, columns and a digest of their values).
/// Generations, budgets and the target fitness are left out: resuming with
/// more generations continues the same run.
pub fn run_settings<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
) -> Vec<(String, String)> {
    let set = &config.set;
    let entries: [(&str, String); 19] = [
        ("precision", std::any::type_name::<T>().to_string()),
        ("functions", format!("{:?}", set.functions)),
        ("variables", set.num_vars.to_string()),
        constants_entry(set.constants),
        (
            "variable_probability",
            format!("{:?}", set.variable_probability),
        ),
        ("weighted_variables", set.weighted_variables.to_string()),
        ("random_weights", set.random_weights.to_string()),
        ("limits", format!("{:?}", config.limits)),
        ("population", config.population_size.to_string()),
        ("tournament", config.tournament_size.to_string()),
        ("elitism", config.elitism.to_string()),
        (
            "probabilities",
            format!(
                "crossover {:?}, mutation {:?}",
                config.crossover_probability, config.mutation_probability
            ),
        ),
        ("mutations", format!("{:?}", config.mutations)),
        (
            "fitness",
            format!(
                "{:?}, linear scaling {}",
                config.metric, config.linear_scaling
            ),
        ),
        ("seed", config.seed.to_string()),
        ("local_search", format!("{:?}", config.local_search)),
        (
            "rows_per_generation",
            format!("{:?}, {:?}", config.sample_rows, config.replacement),
        ),
        (
            "initialisation",
            format!(
                "{:?}, pole check {:?}",
                config.initialisation, config.pole_check
            ),
        ),
        (
            "data",
            data_digest(data.rows(), &digest_rows(data.rows()), |rows| {
                let target = rows.iter().map(|&r| target[r]).collect();
                (data.select_rows(rows), target)
            }),
        ),
    ];
    entries
        .into_iter()
        .map(|(name, value)| (name.to_string(), value))
        .collect()
}

/// Uniform constants keep the name and value checkpoints had before the
/// distribution was a setting, so those checkpoints still resume.
fn constants_entry(constants: Constants) -> (&'static str, String) {
    match constants {
        Constants::Uniform { low, high } => ("constant_range", format!("{:?}", (low, high))),
        normal => ("constants", format!("{normal:?}")),
    }
}

/// The settings in `checkpoint` that differ from `run`'s, as
/// `name: checkpoint value -> this run's value`; a setting only one side has
/// counts as differing.
pub fn differences(checkpoint: &[(String, String)], run: &[(String, String)]) -> Vec<String> {
    let value = |list: &[(String, String)], name: &str| {
        list.iter().find(|(n, _)| n == name).map(|(_, v)| v.clone())
    };
    let mut names: Vec<&str> = checkpoint.iter().map(|(n, _)| n.as_str()).collect();
    for (n, _) in run {
        if !names.contains(&n.as_str()) {
            names.push(n);
        }
    }
    names
        .into_iter()
        .filter_map(|name| {
            let (a, b) = (value(checkpoint, name), value(run, name));
            (a != b).then(|| {
                let show = |v: Option<String>| v.unwrap_or_else(|| "(none)".into());
                format!("{name}: {} -> {}", show(a), show(b))
            })
        })
        .collect()
}

/// [`run_settings`] of a data-parallel run, the data digest over every
/// rank's rows (`data` and `target` this rank's). Collective.
pub fn run_settings_sharded<T: Real + Into<f64>>(
    config: &Config,
    data: &Dataset<T>,
    target: &[T],
    shard: &crate::shards::Shard,
) -> Vec<(String, String)> {
    let mut settings = run_settings(config, &data.select_rows(&[]), &[]);
    let rows = shard.total_rows();
    let digest = data_digest(rows, &digest_rows(rows), |wanted| {
        shard.gather_rows(data, target, wanted)
    });
    if let Some((_, value)) = settings.iter_mut().find(|(name, _)| name == "data") {
        *value = digest;
    }
    settings
}

/// The rows the digest of `rows` rows reads: up to [`DIGEST_ROWS`], evenly spaced.
fn digest_rows(rows: usize) -> Vec<usize> {
    (0..rows)
        .step_by(rows.div_ceil(DIGEST_ROWS).max(1))
        .collect()
}

/// `R rows x C columns, digest H`: FNV-1a over the bits of the rows `picked`
/// ([`digest_rows`]) of every column and the target, which `fetch` gives.
fn data_digest<T: Real + Into<f64>>(
    rows: usize,
    picked: &[usize],
    fetch: impl FnOnce(&[usize]) -> (Dataset<T>, Vec<T>),
) -> String {
    let (data, target) = fetch(picked);
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    // Weights are part of the data (unweighted runs keep their old digest).
    let columns = data
        .columns()
        .iter()
        .map(Vec::as_slice)
        .chain([&target[..]]);
    for column in columns.chain(data.weights()) {
        for value in column {
            for byte in Into::<f64>::into(*value).to_bits().to_le_bytes() {
                hash = (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    format!(
        "{rows} rows x {} columns, digest {hash:016x}",
        data.columns().len()
    )
}
