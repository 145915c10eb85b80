pub mod apply;
pub mod bench;
pub mod calibrate;
pub mod constants_arg;
pub mod eval;
pub mod export;
pub mod fk;
pub mod ik;
pub mod import;
pub mod plots;
pub mod pose_io;
pub mod progress;
pub mod regress;
pub mod robot;
pub mod simulate;

use clap::ValueEnum;

/// Floating-point type used for evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Precision {
    F32,
    F64,
}

/// Run `f` on a rayon pool of `threads` threads (0 = one per core).
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> anyhow::Result<R> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    Ok(pool.install(f))
}
