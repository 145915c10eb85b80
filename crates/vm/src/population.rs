//! Many programs over one dataset, in parallel.

use std::ops::Range;
use std::sync::Mutex;

use rayon::prelude::*;

use crate::dataset::Dataset;
use crate::error::EvalError;
use crate::interpreter::Scratch;
use crate::real::Real;
use crate::validate::ValidProgram;

/// Evaluation memory for every worker of a rayon pool: one scratch and one
/// output buffer each, kept across calls (a GP run reuses it every generation,
/// so evaluation allocates nothing after the first).
#[derive(Debug, Default)]
pub struct PopulationScratch<T> {
    workers: Vec<Mutex<(Scratch<T>, Vec<T>)>>,
}

impl<T: Real> PopulationScratch<T> {
    pub fn new() -> Self {
        PopulationScratch {
            workers: Vec::new(),
        }
    }

    /// One slot per thread of the current pool (plus one for callers outside it).
    fn fit_current_pool(&mut self) {
        let wanted = rayon::current_num_threads() + 1;
        while self.workers.len() < wanted {
            self.workers.push(Mutex::new((Scratch::new(), Vec::new())));
        }
    }
}

/// Evaluate every program over `rows` on the current rayon pool and hand each
/// one's output to `consume(index, values)`; returns what `consume` returned,
/// in program order.
///
/// Programs are independent and `consume` sees exactly the values a
/// single-threaded run would, so the results are identical for any thread count.
pub fn evaluate_population<T, R, F>(
    programs: &[ValidProgram],
    data: &Dataset<T>,
    rows: Range<usize>,
    consume: F,
) -> Result<Vec<R>, EvalError>
where
    T: Real,
    R: Send,
    F: Fn(usize, &[T]) -> R + Sync,
{
    evaluate_population_with(&mut PopulationScratch::new(), programs, data, rows, consume)
}

/// [`evaluate_population`] with memory kept by the caller across calls.
pub fn evaluate_population_with<T, R, F>(
    scratch: &mut PopulationScratch<T>,
    programs: &[ValidProgram],
    data: &Dataset<T>,
    rows: Range<usize>,
    consume: F,
) -> Result<Vec<R>, EvalError>
where
    T: Real,
    R: Send,
    F: Fn(usize, &[T]) -> R + Sync,
{
    scratch.fit_current_pool();
    let workers = &scratch.workers;
    programs
        .par_iter()
        .enumerate()
        .map(|(index, program)| {
            // Each worker takes its own slot, so the lock is never contended.
            let slot = rayon::current_thread_index()
                .map_or(workers.len() - 1, |i| i.min(workers.len() - 1));
            let mut guard = workers[slot]
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            let (scratch, out) = &mut *guard;
            out.resize(rows.len(), T::ZERO);
            program.evaluate_rows(data, rows.clone(), out, scratch)?;
            Ok(consume(index, out))
        })
        .collect()
}
