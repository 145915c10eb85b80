//! The normal equations of local search's least-squares step, reduced from
//! the VM's Jacobian pass block by block while each block is in L1.
//!
//! Per block, the columns `[df/dc_0 .. df/dc_k-1, (f, 1 when scaling), r]`
//! (residual `r = a f + b - y`) are widened to f64, and the Gram matrix of
//! those columns accumulates tile by tile: a 4 x 4 tile loads eight column
//! vectors for sixteen fused multiply-adds, where one dot product per pair
//! loaded two per multiply-add. The rows x constants Jacobian is never stored.
//!
//! Lane `l` of every sum takes rows `l mod LANES` in row order, whatever the
//! SIMD width, so AVX2 and AVX-512 give the same bits; with FMA each product
//! fuses into its sum, so a CPU without it may differ in the last bits. A
//! tile's sixteen sums of eight lanes fill sixteen AVX-512 registers; AVX2
//! has sixteen registers of four lanes, so there a tile is summed in passes
//! of four lanes by two columns (eight accumulators, six operands: no
//! spills; spilled sums made this reduction half of a calibration's time).

use gpcal_vm::gradient::{GradientScratch, JacobianBlock, JacobianSink, constant_jacobian_blocks};
use gpcal_vm::{BLOCK, Dataset, Real, SimdLevel, ValidProgram};
use nalgebra::{DMatrix, DVector};

use crate::evaluation::row_totals::RowTotals;

/// Partial sums per entry of the Gram matrix (one f64 vector on AVX-512).
const LANES: usize = 8;
/// Columns per side of a tile: sixteen sums (in passes on AVX2, see above).
const TILE: usize = 4;
/// A tile's partial sums: `[column 1][column 2][lane]`.
type Tile = [[[f64; LANES]; TILE]; TILE];
const ZERO_TILE: Tile = [[[0.0; LANES]; TILE]; TILE];

/// Working memory for [`jacobian_normal_equations`], reused between calls.
#[derive(Default)]
pub(crate) struct NormalScratch<T> {
    gradient: GradientScratch<T>,
    /// The block's columns in f64, `BLOCK` rows each (padding rows are zero).
    columns: Vec<f64>,
    tiles: Vec<Tile>,
    /// With row weights, the block's `sqrt(w)` (one per row).
    roots: Vec<f64>,
}

/// `J^T J` and `J^T r` at the program's constants for the residuals
/// `r = a f + b - y` with `line = (a, b)`. Their Jacobian columns are
/// `a df/dc_k`, then `f` and `1` when the scaling is fitted too. With row
/// weights `W` (the data's) they are `J^T W J` and `J^T W r`: every column's
/// row is scaled by `sqrt(w)` before the Gram sums.
pub(crate) fn jacobian_normal_equations<T: Real + Into<f64>>(
    over: &impl RowTotals,
    scratch: &mut NormalScratch<T>,
    program: &ValidProgram,
    data: &Dataset<T>,
    target: &[f64],
    scaling: bool,
    line: (f64, f64),
) -> (DMatrix<f64>, DVector<f64>) {
    let k = program.constants().len();
    let p = k + if scaling { 2 } else { 0 };
    // The residual is column p; pad to whole tiles with zero columns.
    let padded = (p + 1).div_ceil(TILE) * TILE;
    let tiles_per_side = padded / TILE;
    // Nothing is cleared wholesale (on a calibration's ~200 rows that was a
    // tenth of local search): every block writes its columns' rows, only the
    // padding columns stay zero, and the first block starts the tiles' sums.
    if scratch.columns.len() < padded * BLOCK {
        scratch.columns.resize(padded * BLOCK, 0.0);
    }
    scratch.columns[(p + 1) * BLOCK..padded * BLOCK].fill(0.0);
    if scratch.tiles.len() < tiles_per_side * tiles_per_side {
        scratch
            .tiles
            .resize(tiles_per_side * tiles_per_side, ZERO_TILE);
    }
    let (gradient, columns, tiles) = (
        &mut scratch.gradient,
        &mut scratch.columns[..],
        &mut scratch.tiles[..],
    );
    let weights = data.weights().map(|w| {
        scratch.roots.resize(BLOCK, 0.0);
        (w, &mut scratch.roots[..])
    });
    let mut gram = Gram {
        target,
        weights,
        k,
        scaling,
        line,
        tiles_per_side,
        columns,
        tiles,
        first: 0,
    };
    // Per chunk of rows ([`RowTotals`]): the Gram entries `(c1, c2)`,
    // `c1 <= c2 < p`, then `(c, p)` for `c < p` (the gradient's).
    let level = SimdLevel::detect();
    let mut entries = vec![0.0; p * (p + 1) / 2 + p];
    over.totals(data.rows(), &mut entries, &mut |rows, out| {
        gram.first = rows.start;
        if rows.is_empty() {
            gram.tiles.fill(ZERO_TILE);
        }
        match level {
            SimdLevel::Avx512 => constant_jacobian_blocks(
                gradient,
                program,
                data,
                rows,
                &mut Fused::<_, 8, 4>(&mut gram),
            ),
            SimdLevel::Avx2 => constant_jacobian_blocks(
                gradient,
                program,
                data,
                rows,
                &mut Fused::<_, 4, 2>(&mut gram),
            ),
            SimdLevel::Baseline => {
                constant_jacobian_blocks(gradient, program, data, rows, &mut Plain(&mut gram))
            }
        }
        let entry = |c1: usize, c2: usize| -> f64 {
            let (t1, t2) = (c1 / TILE, c2 / TILE);
            gram.tiles[t1 * tiles_per_side + t2][c1 % TILE][c2 % TILE]
                .iter()
                .sum()
        };
        let pairs = (0..p).flat_map(|c1| (c1..p).map(move |c2| (c1, c2)));
        let along = (0..p).map(|c| (c, p));
        for (slot, (c1, c2)) in out.iter_mut().zip(pairs.chain(along)) {
            *slot = entry(c1, c2);
        }
    });
    let factor = |c: usize| if c < k { line.0 } else { 1.0 };
    let mut normal = DMatrix::zeros(p, p);
    let mut along = DVector::zeros(p);
    let mut next = entries.iter();
    for c1 in 0..p {
        for c2 in c1..p {
            let v = factor(c1) * factor(c2) * next.next().unwrap();
            normal[(c1, c2)] = v;
            normal[(c2, c1)] = v;
        }
    }
    for c1 in 0..p {
        along[c1] = factor(c1) * next.next().unwrap();
    }
    (normal, along)
}

/// The accumulation state shared by both sinks.
struct Gram<'a, T> {
    target: &'a [f64],
    /// The rows' weights and room for a block's square roots of them.
    weights: Option<(&'a [T], &'a mut [f64])>,
    k: usize,
    scaling: bool,
    line: (f64, f64),
    tiles_per_side: usize,
    columns: &'a mut [f64],
    /// Upper-triangle tiles `(t1, t2)`, `t1 <= t2`, at `t1 * tiles_per_side + t2`.
    tiles: &'a mut [Tile],
    /// The first row of the chunk being summed (blocks' offsets are from it).
    first: usize,
}

/// Sink for CPUs with FMA: every product fuses into its sum; a tile is
/// summed in passes of `W` lanes by `J` columns (what the registers hold).
struct Fused<'g, 'a, T, const W: usize, const J: usize>(&'g mut Gram<'a, T>);
/// Sink for CPUs without it (separate multiply and add, SSE2's two lanes).
struct Plain<'g, 'a, T>(&'g mut Gram<'a, T>);

impl<T: Real + Into<f64>, const W: usize, const J: usize> JacobianSink<T>
    for Fused<'_, '_, T, W, J>
{
    #[inline(always)]
    fn block(&mut self, block: JacobianBlock<'_, T>) {
        self.0.add_block::<true, W, J>(block);
    }
}

impl<T: Real + Into<f64>> JacobianSink<T> for Plain<'_, '_, T> {
    #[inline(always)]
    fn block(&mut self, block: JacobianBlock<'_, T>) {
        self.0.add_block::<false, 2, 2>(block);
    }
}

impl<T: Real + Into<f64>> Gram<'_, T> {
    #[inline(always)]
    fn add_block<const FUSED: bool, const W: usize, const J: usize>(
        &mut self,
        block: JacobianBlock<'_, T>,
    ) {
        let len = block.values.len();
        let padded_len = len.div_ceil(LANES) * LANES;
        let (a, b) = self.line;
        let range = |c: usize| c * BLOCK..c * BLOCK + padded_len;
        for c in 0..self.k {
            let out = &mut self.columns[range(c)];
            match block.column(c) {
                Some(derivatives) => widen(derivatives, &mut out[..len]),
                None => out[..len].fill(0.0),
            }
            out[len..].fill(0.0);
        }
        let mut next = self.k;
        if self.scaling {
            let out = &mut self.columns[range(next)];
            widen(block.values, &mut out[..len]);
            out[len..].fill(0.0);
            let out = &mut self.columns[range(next + 1)];
            out[..len].fill(1.0);
            out[len..].fill(0.0);
            next += 2;
        }
        let at = self.first + block.offset;
        let target = &self.target[at..at + len];
        let out = &mut self.columns[range(next)];
        for ((r, &v), &t) in out.iter_mut().zip(block.values).zip(target) {
            *r = a * v.into() + b - t;
        }
        out[len..].fill(0.0);
        if let Some((weights, roots)) = &mut self.weights {
            let roots = &mut roots[..len];
            widen(&weights[at..at + len], roots);
            roots.iter_mut().for_each(|r| *r = r.sqrt());
            for c in 0..=next {
                let column = &mut self.columns[c * BLOCK..c * BLOCK + len];
                column.iter_mut().zip(&*roots).for_each(|(v, r)| *v *= r);
            }
        }
        let side = self.tiles_per_side;
        for t1 in 0..side {
            for t2 in t1..side {
                accumulate_tile::<FUSED, W, J>(
                    self.columns,
                    t1 * TILE,
                    t2 * TILE,
                    padded_len,
                    block.offset == 0,
                    &mut self.tiles[t1 * side + t2],
                );
            }
        }
    }
}

/// Adds the products of columns `first1..first1+TILE` with `first2..first2+TILE`
/// over `len` rows (a multiple of [`LANES`]) into `tile`, or from zero
/// on the first block. Summed in passes of `W` lanes by `J` columns of the
/// second side; each lane's sum takes its rows in the same order in any pass
/// shape, so every shape gives the same bits.
#[inline(always)]
fn accumulate_tile<const FUSED: bool, const W: usize, const J: usize>(
    columns: &[f64],
    first1: usize,
    first2: usize,
    len: usize,
    first_block: bool,
    tile: &mut Tile,
) {
    if first_block {
        *tile = ZERO_TILE;
    }
    let column = |c: usize| &columns[c * BLOCK..c * BLOCK + len];
    let xs: [&[f64]; TILE] = std::array::from_fn(|i| column(first1 + i));
    for lane0 in (0..LANES).step_by(W) {
        for j0 in (0..TILE).step_by(J) {
            let ys: [&[f64]; J] = std::array::from_fn(|j| column(first2 + j0 + j));
            let mut sums: [[[f64; W]; J]; TILE] = std::array::from_fn(|i| {
                std::array::from_fn(|j| tile[i][j0 + j][lane0..lane0 + W].try_into().unwrap())
            });
            for start in (lane0..len).step_by(LANES) {
                let x: [[f64; W]; TILE] =
                    std::array::from_fn(|i| xs[i][start..start + W].try_into().unwrap());
                let y: [[f64; W]; J] =
                    std::array::from_fn(|j| ys[j][start..start + W].try_into().unwrap());
                for i in 0..TILE {
                    for j in 0..J {
                        for l in 0..W {
                            sums[i][j][l] = if FUSED {
                                x[i][l].mul_add(y[j][l], sums[i][j][l])
                            } else {
                                sums[i][j][l] + x[i][l] * y[j][l]
                            };
                        }
                    }
                }
            }
            for i in 0..TILE {
                for j in 0..J {
                    tile[i][j0 + j][lane0..lane0 + W].copy_from_slice(&sums[i][j]);
                }
            }
        }
    }
}

#[inline(always)]
fn widen<T: Real + Into<f64>>(from: &[T], to: &mut [f64]) {
    for (o, &v) in to.iter_mut().zip(from) {
        *o = v.into();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::row_totals::Whole;
    use gpcal_vm::gradient::constant_jacobian;
    use gpcal_vm::infix::parse;

    /// The tiled, block-by-block sums equal `J^T J` and `J^T r` formed
    /// directly from the whole Jacobian (to rounding), with and without scaling,
    /// over row counts that leave a partial block and a partial lane group.
    #[test]
    fn matches_the_normal_equations_of_the_whole_jacobian() {
        // One chunk of rows, and several (the last partial).
        for n in [1037, 2 * crate::evaluation::fitness::SUM_CHUNK + 1037] {
            matches_the_whole_jacobian_over(n);
        }
    }

    fn matches_the_whole_jacobian_over(n: usize) {
        let names = vec!["x".to_string(), "y".to_string()];
        let x: Vec<f64> = (0..n).map(|i| i as f64 / 200.0 - 2.5).collect();
        let y: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 * 0.3 - 1.0).collect();
        let target: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a.sin() * b + 0.3).collect();
        let data = Dataset::from_columns(names.clone(), vec![x, y]).unwrap();
        let program = parse(
            "sin(1.1 * x) * (0.9 * y + 0.2) + cos(0.4 * y) * 0.7 + 1.3",
            &names,
        )
        .unwrap()
        .validate(2)
        .unwrap();
        let k = program.constants().len();
        let (values, jacobian) = constant_jacobian(&program, &data, 0..n);
        // Row weights make them J^T W J and J^T W r.
        let weights: Vec<f64> = (0..n).map(|i| ((i * 5) % 7) as f64 * 0.4).collect();
        let weighted = data.clone().with_weights(weights.clone()).unwrap();
        let cases = [
            (false, (1.0, 0.0), &data, None),
            (true, (1.7, -0.4), &data, None),
            (true, (1.7, -0.4), &weighted, Some(&weights)),
            (false, (1.0, 0.0), &weighted, Some(&weights)),
        ];
        for (scaling, line, data, weights) in cases {
            let (a, b) = line;
            let mut columns: Vec<Vec<f64>> = (0..k)
                .map(|c| jacobian[c * n..(c + 1) * n].iter().map(|d| a * d).collect())
                .collect();
            if scaling {
                columns.push(values.clone());
                columns.push(vec![1.0; n]);
            }
            let residual: Vec<f64> = values
                .iter()
                .zip(&target)
                .map(|(v, t)| a * v + b - t)
                .collect();
            let weight = |i: usize| weights.map_or(1.0, |w| w[i]);
            let dot = |u: &[f64], v: &[f64]| (0..n).map(|i| weight(i) * u[i] * v[i]).sum::<f64>();
            let (normal, along) = jacobian_normal_equations(
                &Whole,
                &mut NormalScratch::default(),
                &program,
                data,
                &target,
                scaling,
                line,
            );
            let p = columns.len();
            assert_eq!((normal.nrows(), along.len()), (p, p));
            for c1 in 0..p {
                for c2 in 0..p {
                    let expected = dot(&columns[c1], &columns[c2]);
                    let got = normal[(c1, c2)];
                    assert!(
                        (got - expected).abs() <= 1e-10 * (1.0 + expected.abs()),
                        "scaling {scaling}: ({c1}, {c2}) {got} vs {expected}"
                    );
                }
                let expected = dot(&columns[c1], &residual);
                assert!(
                    (along[c1] - expected).abs() <= 1e-10 * (1.0 + expected.abs()),
                    "scaling {scaling}: gradient {c1} {} vs {expected}",
                    along[c1]
                );
            }
        }
    }

    /// Scratch is not cleared between calls: after a larger problem (more
    /// constants, more rows) a smaller one gets exactly the bits a fresh
    /// scratch gives, and so does an empty dataset (all zeros).
    #[test]
    fn a_reused_scratch_gives_the_bits_of_a_fresh_one() {
        let names = vec!["x".to_string(), "y".to_string()];
        let data_of = |n: usize| {
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 2.0).collect();
            let y: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos() + 0.5).collect();
            Dataset::from_columns(names.clone(), vec![x, y]).unwrap()
        };
        let program = |text: &str| parse(text, &names).unwrap().validate(2).unwrap();
        let large =
            program("1.5 * x + 0.3 * y - 2.0 * x * y + sin(0.7 * x) * 1.1 - 0.4 * y * y + 0.9");
        let small = program("0.8 * x + 0.2");
        let (big_rows, few_rows) = (data_of(700), data_of(93));
        let target = |n: usize| (0..n).map(|i| i as f64 * 0.01).collect::<Vec<f64>>();
        let mut reused = NormalScratch::default();
        jacobian_normal_equations(
            &Whole,
            &mut reused,
            &large,
            &big_rows,
            &target(700),
            true,
            (1.2, 0.1),
        );
        for (data, n) in [(&few_rows, 93), (&data_of(0), 0)] {
            for scaling in [false, true] {
                let fresh = jacobian_normal_equations(
                    &Whole,
                    &mut NormalScratch::default(),
                    &small,
                    data,
                    &target(n),
                    scaling,
                    (0.9, 0.3),
                );
                let again = jacobian_normal_equations(
                    &Whole,
                    &mut reused,
                    &small,
                    data,
                    &target(n),
                    scaling,
                    (0.9, 0.3),
                );
                let bits = |(m, v): &(DMatrix<f64>, DVector<f64>)| {
                    m.iter()
                        .chain(v.iter())
                        .map(|x| x.to_bits())
                        .collect::<Vec<u64>>()
                };
                assert_eq!(bits(&fresh), bits(&again), "{n} rows, scaling {scaling}");
                if n == 0 {
                    assert!(fresh.0.iter().chain(fresh.1.iter()).all(|&x| x == 0.0));
                }
            }
        }
    }
}
