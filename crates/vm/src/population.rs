//! Many programs over one dataset, in parallel.

use std::ops::Range;

use rayon::prelude::*;

use crate::dataset::Dataset;
use crate::error::EvalError;
use crate::interpreter::Scratch;
use crate::real::Real;
use crate::validate::ValidProgram;

/// Evaluate every program over `rows` on the current rayon pool and hand each
/// one's output to `consume(index, values)`; returns what `consume` returned,
/// in program order.
///
/// Each worker keeps one scratch and one output buffer for all the programs it
/// runs. Programs are independent and `consume` sees exactly the values a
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
    programs
        .par_iter()
        .enumerate()
        .map_init(
            || (Scratch::<T>::new(), Vec::<T>::new()),
            |(scratch, out), (index, program)| {
                out.resize(rows.len(), T::ZERO);
                program.evaluate_rows(data, rows.clone(), out, scratch)?;
                Ok(consume(index, out))
            },
        )
        .collect()
}
