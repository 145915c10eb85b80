//! Timing the interpreter over many programs: the fastest of several passes,
//! as node evaluations per second. Used by `gpcal bench vm` (random
//! programs, [`crate::throughput`]) and by the engine's whole-run comparison.

use std::time::Instant;

use crate::dataset::Dataset;
use crate::population::{PopulationScratch, evaluate_population_with};
use crate::real::Real;
use crate::validate::ValidProgram;

/// One timed measurement.
#[derive(Clone, Copy, Debug)]
pub struct Throughput {
    /// Sum of program length x rows in one pass over all programs.
    pub node_rows: u64,
    /// Fastest pass, seconds.
    pub seconds: f64,
}

impl Throughput {
    /// Billions of node evaluations per second.
    pub fn gpops(&self) -> f64 {
        self.node_rows as f64 / self.seconds / 1e9
    }
}

/// Evaluate every program over all rows `repeats` times on the current rayon
/// pool; keep the fastest pass.
pub fn measure<T: Real>(
    programs: &[ValidProgram],
    data: &Dataset<T>,
    repeats: usize,
) -> Throughput {
    let node_rows = programs.iter().map(|p| p.len() as u64).sum::<u64>() * data.rows() as u64;
    let mut best = f64::INFINITY;
    let mut checksum = 0.0;
    let mut scratch = PopulationScratch::new();
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        // The outputs are materialised (as Operon's Evaluate returns them); touching
        // two of them keeps the work observable without timing a reduction.
        let sums =
            evaluate_population_with(&mut scratch, programs, data, 0..data.rows(), |_, values| {
                values[0].to_f64() + values[values.len() - 1].to_f64()
            })
            .expect("programs were validated for this dataset");
        best = best.min(started.elapsed().as_secs_f64());
        checksum += sums.iter().sum::<f64>();
    }
    // Keep the work observable so it cannot be optimised away.
    std::hint::black_box(checksum);
    Throughput {
        node_rows,
        seconds: best,
    }
}
