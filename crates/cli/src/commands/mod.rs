pub mod apply;
pub mod bench;
pub mod bench_run;
pub mod calibrate;
pub mod calibrate_outputs;
pub mod calibrate_progress;
pub mod comparison_table;
pub mod eval;
pub mod evaluate;
pub mod export;
pub mod fk;
pub mod fleet;
#[cfg(feature = "mpi")]
pub mod fleet_mpi;
pub mod gp_args;
pub mod gp_flags;
pub mod ik;
pub mod import;
pub mod launcher;
#[cfg(feature = "mpi")]
pub mod mpi_collective;
#[cfg(feature = "mpi")]
pub mod mpi_job;
pub mod plan;
pub mod pose_io;
pub mod predict;
pub mod progress;
pub mod regress;
pub mod regress_args;
#[cfg(feature = "mpi")]
pub mod regress_data;
#[cfg(feature = "mpi")]
pub mod regress_islands;
pub mod reregister;
pub mod robot;
pub mod search_args;
pub mod simulate;

use anyhow::{Result, bail};

/// Floating-point type used for evaluation.
pub use gpcal_evolve::Precision;

/// Most threads `--threads` accepts per core: beyond, threads only queue, and
/// a typo (an extra zero or three) would spawn without end.
const THREADS_PER_CORE: usize = 16;

/// The thread count `--threads` asks for (0 = one per core), refused far beyond the cores.
pub fn thread_count(threads: usize) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let limit = (cores * THREADS_PER_CORE).max(64);
    if threads > limit {
        bail!("--threads {threads} is far beyond this machine's {cores} core(s) (at most {limit})");
    }
    Ok(if threads == 0 { cores } else { threads })
}

/// Run `f` on a rayon pool of `threads` threads (0 = one per core).
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> Result<R> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(thread_count(threads)?)
        .build()?;
    Ok(pool.install(f))
}

/// Largest model, truth or program file read: far beyond any real one, and a
/// bound for a device that never ends.
const TEXT_LIMIT: u64 = 256 << 20;

/// A text file (a model, a truth file, programs), with a bound on its size.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    gpcal_table::files::read_text(path, TEXT_LIMIT)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))
}

/// The engine's complaint about a setting, said with the flag that set it.
pub fn flag_error(e: gpcal_evolve::ConfigError) -> anyhow::Error {
    anyhow::anyhow!("--{}: {}", e.field.replace('_', "-"), e.message)
}

/// This machine's physical memory in bytes (Linux), if it can be read.
fn physical_memory() -> Option<u128> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuse a request whose memory (`bytes`, from `what`) cannot fit on this
/// machine, before trying to allocate it.
pub fn check_fits(what: &str, bytes: u128) -> Result<()> {
    let available = physical_memory().unwrap_or(1 << 40);
    if bytes > available {
        bail!(
            "{what} needs {:.1} GiB of memory; this machine has {:.1} GiB",
            bytes as f64 / (1u64 << 30) as f64,
            available as f64 / (1u64 << 30) as f64
        );
    }
    Ok(())
}

/// A time budget in seconds as a duration; refused unless positive and
/// within what a clock can count.
pub fn time_limit(flag: &str, seconds: Option<f64>) -> Result<Option<std::time::Duration>> {
    let Some(s) = seconds else { return Ok(None) };
    gpcal_evolve::time_limit(s)
        .map(Some)
        .map_err(|e| anyhow::anyhow!("{flag} {e}"))
}
