//! Scoring a batch of programs on a data-parallel run's shard with one
//! collective sum per stage of the score for the whole batch, instead of one
//! per program per stage: a score's totals come in stages (the deviation
//! sums, then the error sums at the line they give), each stage needing the
//! last one's values. A program's score is replayed stage by stage: each
//! replay takes the totals already reduced, computes this rank's exact sums
//! of the first missing one (the only pass over its rows in the replay), and
//! stops there; the batch's missing totals are then reduced together.
//!
//! The replays run the single process's score code unchanged, so the bits
//! are the single process's; and what a replay asks for next depends only
//! on totals every rank holds alike, so every rank reduces the same batch.

use std::cell::{Cell, RefCell};
use std::ops::Range;

use super::exact_sum::ExactSum;
use super::row_totals::RowTotals;
use crate::shards::{Shard, local_totals};

/// One program's totals in a batch: those reduced so far, and this rank's
/// exact sums of the next, once a replay has asked for it.
pub(crate) struct Staged {
    rows: usize,
    total_rows: usize,
    known: Vec<Vec<f64>>,
    calls: Cell<usize>,
    pending: RefCell<Option<Vec<ExactSum>>>,
}

impl Staged {
    fn new(shard: &Shard) -> Self {
        Staged {
            rows: shard.rows(),
            total_rows: shard.total_rows(),
            known: Vec::new(),
            calls: Cell::new(0),
            pending: RefCell::new(None),
        }
    }

    /// Ready for the next replay.
    fn rewind(&mut self) {
        self.calls.set(0);
    }

    /// This rank's exact sums of the total the last replay was missing
    /// (`None`: it needed none, and its result is the score).
    fn take_pending(&mut self) -> Option<Vec<ExactSum>> {
        self.pending.get_mut().take()
    }

    /// The reduced values of the total that was missing.
    fn learn(&mut self, values: Vec<f64>) {
        self.known.push(values);
    }
}

impl RowTotals for Staged {
    fn total<const K: usize>(
        &self,
        n: usize,
        mut part: impl FnMut(Range<usize>) -> [f64; K],
    ) -> [f64; K] {
        let mut out = [0.0; K];
        self.totals(n, &mut out, &mut |rows, sums| {
            sums.copy_from_slice(&part(rows))
        });
        out
    }

    fn totals(&self, n: usize, out: &mut [f64], part: &mut dyn FnMut(Range<usize>, &mut [f64])) {
        debug_assert_eq!(n, self.rows, "totals over other rows than the shard's");
        let call = self.calls.get();
        self.calls.set(call + 1);
        if let Some(values) = self.known.get(call) {
            out.copy_from_slice(values);
            return;
        }
        if call == self.known.len() {
            *self.pending.borrow_mut() = Some(local_totals(self.rows, out, part));
        }
        // Not known yet: what follows in this replay is discarded, and NaN
        // sends the score code to its shortest way out.
        out.fill(f64::NAN);
    }

    fn total_rows(&self, _: usize) -> usize {
        self.total_rows
    }
}

/// `score` of every entry of `batch` with its totals reduced a stage at a
/// time for the whole batch (collective). `score(i, over)` scores entry `i`
/// with its totals made by `over`; it runs once per stage, the entries in
/// parallel, so it must be a pure function of its totals.
pub(crate) fn score_batch<R: Send>(
    shard: &Shard,
    batch: usize,
    score: impl Fn(usize, &Staged) -> R + Sync,
) -> Vec<R> {
    use rayon::prelude::*;
    let mut staged: Vec<Staged> = (0..batch).map(|_| Staged::new(shard)).collect();
    let mut done: Vec<Option<R>> = (0..batch).map(|_| None).collect();
    let mut finished = vec![false; batch];
    loop {
        let replays: Vec<(usize, R, Option<Vec<ExactSum>>)> = staged
            .par_iter_mut()
            .zip(&finished)
            .enumerate()
            .filter(|(_, (_, f))| !**f)
            .map(|(i, (s, _))| {
                s.rewind();
                let result = score(i, s);
                (i, result, s.take_pending())
            })
            .collect();
        let mut missing = Vec::new();
        let mut waiting = Vec::new();
        for (i, result, pending) in replays {
            match pending {
                Some(exact) => {
                    waiting.push((i, exact.len()));
                    missing.extend(exact);
                }
                None => {
                    done[i] = Some(result);
                    finished[i] = true;
                }
            }
        }
        if waiting.is_empty() {
            break;
        }
        let mut values = shard.reduce(&mut missing).into_iter();
        for (i, k) in waiting {
            staged[i].learn(values.by_ref().take(k).collect());
        }
    }
    done.into_iter()
        .map(|d| d.expect("every entry scored"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::fitness::SUM_CHUNK;
    use crate::evaluation::row_totals::Whole;
    use crate::shards::{Metered, ThreadGroup};

    /// A score of two stages, the second from the first's value, and for
    /// some entries one stage only.
    fn score(i: usize, over: &impl RowTotals, x: &[f64]) -> f64 {
        let scale = (i + 1) as f64;
        let sum = |r: Range<usize>| x[r].iter().map(|v| v * scale).sum::<f64>();
        let [total] = over.total(x.len(), |r| [sum(r)]);
        if i.is_multiple_of(3) {
            return total;
        }
        let mean = total / over.total_rows(x.len()) as f64;
        let [spread, count] = over.total(x.len(), |r| {
            let spread = x[r.clone()]
                .iter()
                .map(|v| (v * scale - mean).powi(2))
                .sum();
            [spread, r.len() as f64]
        });
        total + spread + count
    }

    #[test]
    fn a_batch_gets_each_entrys_single_process_bits() {
        let x: Vec<f64> = (0..3 * SUM_CHUNK + 77)
            .map(|i| ((i * 37) % 101) as f64 * 0.013)
            .collect();
        let alone: Vec<f64> = (0..7).map(|i| score(i, &Whole, &x)).collect();
        let group = ThreadGroup::new(2);
        let batches: Vec<Vec<f64>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..2)
                .map(|r| {
                    let member = Metered::new(group.member(r));
                    let mine = if r == 0 {
                        &x[..2 * SUM_CHUNK]
                    } else {
                        &x[2 * SUM_CHUNK..]
                    };
                    s.spawn(move || {
                        let shard = Shard::new(mine.len(), &member).unwrap();
                        let scores = score_batch(&shard, 7, |i, over| score(i, over, mine));
                        // One sum per stage for the whole batch.
                        assert_eq!(member.traffic().sums, 2);
                        scores
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for batch in batches {
            let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&batch), bits(&alone));
        }
    }
}
