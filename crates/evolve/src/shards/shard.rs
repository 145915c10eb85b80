//! One rank's share of a data-parallel run's rows, and the totals over all
//! ranks' rows it takes part in.
//!
//! Every total over rows is the exact sum of plain sums over fixed chunks of
//! [`SUM_CHUNK`] rows ([`crate::evaluation::fitness`]). A shard holds whole
//! chunks (all but the last rank's row counts are multiples of the chunk),
//! so each chunk's plain sum is the one a single process makes, and adding
//! the ranks' exact sums limb by limb gives its totals to the bit.

use gpcal_vm::{Dataset, Real};

use super::collective::Collective;
use crate::evaluation::exact_sum::{ExactSum, LIMBS};
use crate::evaluation::fitness::SUM_CHUNK;

/// This rank's rows of a run split among ranks.
pub struct Shard<'a> {
    /// The global index of this rank's first row.
    first_row: usize,
    /// Rows on this rank.
    rows: usize,
    /// Rows over all ranks.
    total_rows: usize,
    /// Where each rank's rows start, and (last) the total.
    starts: Vec<usize>,
    collective: &'a dyn Collective,
}

/// Why ranks' row counts do not make a run's shards.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "rank {rank} holds {rows} rows; every rank but the last must hold a multiple of {chunk} rows (whole sum chunks) so totals are the single process's"
)]
pub struct ShardError {
    pub rank: usize,
    pub rows: usize,
    pub chunk: usize,
}

impl<'a> Shard<'a> {
    /// The shard of a rank holding `rows` rows, ranks holding consecutive
    /// rows in rank order. Collective: every rank calls it.
    pub fn new(rows: usize, collective: &'a dyn Collective) -> Result<Shard<'a>, ShardError> {
        let counts: Vec<usize> = collective
            .gather(&(rows as u64).to_le_bytes())
            .iter()
            .map(|b| u64::from_le_bytes(b[..8].try_into().expect("a row count")) as usize)
            .collect();
        let last_with_rows = counts.iter().rposition(|&n| n > 0).unwrap_or(0);
        for (rank, &n) in counts.iter().enumerate().take(last_with_rows) {
            if !n.is_multiple_of(SUM_CHUNK) {
                return Err(ShardError {
                    rank,
                    rows: n,
                    chunk: SUM_CHUNK,
                });
            }
        }
        let mut starts = vec![0];
        for n in &counts {
            starts.push(starts.last().unwrap() + n);
        }
        let rank = collective.rank();
        Ok(Shard {
            first_row: starts[rank],
            rows,
            total_rows: *starts.last().unwrap(),
            starts,
            collective,
        })
    }

    pub fn first_row(&self) -> usize {
        self.first_row
    }

    /// Rows on this rank.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Rows over all ranks.
    pub fn total_rows(&self) -> usize {
        self.total_rows
    }

    pub fn rank(&self) -> usize {
        self.collective.rank()
    }

    pub fn ranks(&self) -> usize {
        self.collective.ranks()
    }

    pub fn collective(&self) -> &dyn Collective {
        self.collective
    }

    /// The global row range each rank holds, in rank order.
    pub fn ranges(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        self.starts.windows(2).map(|w| w[0]..w[1])
    }

    /// `K` totals over every rank's rows, of `part`'s plain sums over each
    /// local chunk (given as a local row range).
    pub fn total<const K: usize>(
        &self,
        mut part: impl FnMut(std::ops::Range<usize>) -> [f64; K],
    ) -> [f64; K] {
        let mut out = [0.0; K];
        self.totals(&mut out, &mut |rows, sums| {
            sums.copy_from_slice(&part(rows));
        });
        out
    }

    /// [`Shard::total`] for `out.len()` totals.
    pub fn totals(
        &self,
        out: &mut [f64],
        part: &mut dyn FnMut(std::ops::Range<usize>, &mut [f64]),
    ) {
        let mut exact = local_totals(self.rows, out, part);
        out.copy_from_slice(&self.reduce(&mut exact));
    }

    /// Every rank's `exact` added, limb by limb, as values: one collective
    /// call for any number of totals.
    pub(crate) fn reduce(&self, exact: &mut [ExactSum]) -> Vec<f64> {
        let mut words = Vec::with_capacity(exact.len() * (LIMBS + 3));
        for total in exact.iter_mut() {
            words.extend(total.limbs());
            words.extend(total.specials().map(i64::from));
        }
        self.collective.sum(&mut words);
        words
            .chunks_exact(LIMBS + 3)
            .map(|words| {
                let limbs = words[..LIMBS].try_into().expect("a sum's limbs");
                let specials = [words[LIMBS] > 0, words[LIMBS + 1] > 0, words[LIMBS + 2] > 0];
                ExactSum::from_parts(limbs, specials).value()
            })
            .collect()
    }

    /// The rows at global indices `wanted` (ascending), from whichever
    /// ranks hold them, with their targets: the same on every rank.
    pub fn gather_rows<T: Real + Into<f64>>(
        &self,
        data: &Dataset<T>,
        target: &[T],
        wanted: &[usize],
    ) -> (Dataset<T>, Vec<T>) {
        let mine: Vec<usize> = wanted
            .iter()
            .filter(|&&r| (self.first_row..self.first_row + self.rows).contains(&r))
            .map(|&r| r - self.first_row)
            .collect();
        let parts = self.collective.gather(&encode_rows(data, target, &mine));
        decode_rows(data, &parts)
    }

    /// Per column, the lowest and highest value over every rank's rows.
    pub fn column_ranges<T: Copy + Into<f64>>(&self, columns: &[Vec<T>]) -> Vec<(f64, f64)> {
        let mut bytes = Vec::new();
        for column in columns {
            let lo = column
                .iter()
                .map(|&v| v.into())
                .fold(f64::INFINITY, f64::min);
            let hi = column
                .iter()
                .map(|&v| v.into())
                .fold(f64::NEG_INFINITY, f64::max);
            bytes.extend(lo.to_bits().to_le_bytes());
            bytes.extend(hi.to_bits().to_le_bytes());
        }
        let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); columns.len()];
        for part in self.collective.gather(&bytes) {
            for (range, pair) in ranges.iter_mut().zip(part.chunks_exact(16)) {
                let value = |w: &[u8]| f64::from_bits(u64::from_le_bytes(w.try_into().unwrap()));
                range.0 = range.0.min(value(&pair[..8]));
                range.1 = range.1.max(value(&pair[8..]));
            }
        }
        ranges
    }
}

/// Moves rows between ranks so that each holds whole chunks of
/// [`SUM_CHUNK`] rows but the last (the chunks spread evenly over the
/// ranks), the rows keeping their order: what [`Shard::new`] needs. Ranks
/// hold consecutive rows in rank order, any number each. Collective.
pub fn rebalance<T: Real + Into<f64>>(
    collective: &dyn Collective,
    data: &Dataset<T>,
    target: &[T],
) -> (Dataset<T>, Vec<T>) {
    let counts: Vec<usize> = collective
        .gather(&(data.rows() as u64).to_le_bytes())
        .iter()
        .map(|b| u64::from_le_bytes(b[..8].try_into().expect("a row count")) as usize)
        .collect();
    let ranks = counts.len();
    let first: usize = counts[..collective.rank()].iter().sum();
    let total: usize = counts.iter().sum();
    let chunks = total.div_ceil(SUM_CHUNK);
    let wanted_start = |r: usize| (chunks * r / ranks * SUM_CHUNK).min(total);
    let outgoing = (0..ranks)
        .map(|to| {
            let (lo, hi) = (wanted_start(to), wanted_start(to + 1));
            let rows: Vec<usize> = (first.max(lo)..(first + data.rows()).min(hi))
                .map(|r| r - first)
                .collect();
            encode_rows(data, target, &rows)
        })
        .collect();
    decode_rows(data, &collective.exchange(outgoing))
}

/// The rows `rows` of `data` (every column, the target, the weight), as bytes.
fn encode_rows<T: Real + Into<f64>>(data: &Dataset<T>, target: &[T], rows: &[usize]) -> Vec<u8> {
    let mut bytes = Vec::new();
    let mut put = |v: T| bytes.extend(Into::<f64>::into(v).to_bits().to_le_bytes());
    for &r in rows {
        data.columns().iter().for_each(|c| put(c[r]));
        put(target[r]);
        if let Some(w) = data.weights() {
            put(w[r]);
        }
    }
    bytes
}

/// The rows of `parts` ([`encode_rows`] of data shaped like `like`), in order.
fn decode_rows<T: Real + Into<f64>>(like: &Dataset<T>, parts: &[Vec<u8>]) -> (Dataset<T>, Vec<T>) {
    let weighted = like.weights().is_some();
    let vars = like.num_vars();
    let width = vars + 1 + usize::from(weighted);
    let rows: usize = parts.iter().map(|p| p.len() / (8 * width)).sum();
    let mut columns = vec![Vec::with_capacity(rows); vars];
    let (mut targets, mut weights) = (Vec::with_capacity(rows), Vec::new());
    for part in parts {
        for row in part.chunks_exact(8 * width) {
            let value = |i: usize| {
                let word = row[8 * i..8 * i + 8].try_into().expect("eight bytes");
                T::from_f64(f64::from_bits(u64::from_le_bytes(word)))
            };
            for (k, column) in columns.iter_mut().enumerate() {
                column.push(value(k));
            }
            targets.push(value(vars));
            if weighted {
                weights.push(value(width - 1));
            }
        }
    }
    let data = Dataset::from_columns(like.names().to_vec(), columns)
        .expect("the data's own names and equal columns");
    let data = if weighted {
        data.with_weights(weights).expect("a weight per row")
    } else {
        data
    };
    (data, targets)
}

/// The exact sums over `rows` local rows of `part`'s plain sums over each
/// chunk, one per entry of `out` (which `part` writes each chunk's sums
/// into): [`Shard::totals`] before the ranks' are added.
pub(crate) fn local_totals(
    rows: usize,
    out: &mut [f64],
    part: &mut dyn FnMut(std::ops::Range<usize>, &mut [f64]),
) -> Vec<ExactSum> {
    let mut exact = vec![ExactSum::new(); out.len()];
    for start in (0..rows).step_by(SUM_CHUNK) {
        part(start..(start + SUM_CHUNK).min(rows), out);
        for (total, &v) in exact.iter_mut().zip(out.iter()) {
            total.add(v);
        }
    }
    exact
}
