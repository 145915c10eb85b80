//! Where totals over a run's rows are made: over the rows at hand
//! ([`Whole`]), or over every rank's rows of a data-parallel run
//! ([`crate::shards::Shard`]). Either way a total is the exact sum of plain
//! sums over fixed chunks of [`SUM_CHUNK`] rows, so the two give the same bits.

use std::ops::Range;

use super::exact_sum::ExactSum;
use super::fitness::SUM_CHUNK;
use crate::shards::Shard;

/// Totals over rows, chunk by chunk.
pub trait RowTotals {
    /// `K` totals over `n` local rows of `part`'s plain sums over each chunk
    /// (given its local row range).
    fn total<const K: usize>(
        &self,
        n: usize,
        part: impl FnMut(Range<usize>) -> [f64; K],
    ) -> [f64; K];

    /// [`RowTotals::total`] for `out.len()` totals: `part` writes a chunk's sums into its slice.
    fn totals(&self, n: usize, out: &mut [f64], part: &mut dyn FnMut(Range<usize>, &mut [f64]));

    /// Rows the totals cover, for `n` local rows.
    fn total_rows(&self, n: usize) -> usize;
}

/// The rows at hand are all the rows.
pub struct Whole;

impl RowTotals for Whole {
    #[inline(always)]
    fn total<const K: usize>(
        &self,
        n: usize,
        part: impl FnMut(Range<usize>) -> [f64; K],
    ) -> [f64; K] {
        super::fitness::chunked(n, part)
    }

    fn totals(&self, n: usize, out: &mut [f64], part: &mut dyn FnMut(Range<usize>, &mut [f64])) {
        if n <= SUM_CHUNK {
            part(0..n, out);
            // What the exact sum of one value gives: zero signless, NaN canonical.
            out.iter_mut()
                .for_each(|v| *v = if v.is_nan() { f64::NAN } else { *v + 0.0 });
            return;
        }
        let mut exact = vec![ExactSum::new(); out.len()];
        for start in (0..n).step_by(SUM_CHUNK) {
            part(start..(start + SUM_CHUNK).min(n), out);
            for (total, &v) in exact.iter_mut().zip(out.iter()) {
                total.add(v);
            }
        }
        for (v, total) in out.iter_mut().zip(&exact) {
            *v = total.value();
        }
    }

    fn total_rows(&self, n: usize) -> usize {
        n
    }
}

impl RowTotals for Shard<'_> {
    fn total<const K: usize>(
        &self,
        n: usize,
        part: impl FnMut(Range<usize>) -> [f64; K],
    ) -> [f64; K] {
        debug_assert_eq!(n, self.rows(), "totals over other rows than the shard's");
        Shard::total(self, part)
    }

    fn totals(&self, n: usize, out: &mut [f64], part: &mut dyn FnMut(Range<usize>, &mut [f64])) {
        debug_assert_eq!(n, self.rows(), "totals over other rows than the shard's");
        Shard::totals(self, out, part)
    }

    fn total_rows(&self, _: usize) -> usize {
        Shard::total_rows(self)
    }
}
