//! A pole check by sampling: a program is refused when a denominator, or a
//! logarithm's argument, changes sign between two points, or comes within the
//! VM's protection threshold of zero at one. The points are the training rows
//! and as many random points of the box the rows span.
//!
//! A continuous term that is positive at one point and negative at another is
//! zero somewhere on the segment between them, inside the box, so a sign
//! change proves the pole the interval check ([`crate::intervals`]) only
//! suspects: interval arithmetic over-estimates ranges (`x - 0.5 x` spans
//! more than `0.5 x` does) and refuses programs that never reach zero. A
//! term that touches zero without crossing it (`x * x`) is caught where a
//! point falls within the threshold of the touch, which the box points make
//! likely when the rows avoid it (Pagie-1's grid skips both axes). A pole
//! that no point comes near can still pass.

use gpcal_vm::interpreter::Scratch;
use gpcal_vm::structure::subtree_lengths;
use gpcal_vm::{Dataset, Instr, Op, Program, Real, ValidProgram};
use rand::RngExt;

use super::intervals::{Interval, column_ranges};
use crate::streams::individual_rng;

/// At most this many training rows are checked (evenly spaced), so the check
/// costs the same on a million rows as on a thousand; as many random points
/// of the box join them.
pub const MAX_ROWS: usize = 1024;

/// The rows of `n` the check takes: all, or [`MAX_ROWS`] evenly spaced.
pub fn picked_rows(n: usize) -> Vec<usize> {
    if n <= MAX_ROWS {
        (0..n).collect()
    } else {
        (0..MAX_ROWS).map(|i| i * n / MAX_ROWS).collect()
    }
}

/// The points a run's programs are checked on.
pub struct PolePoints<T> {
    points: Dataset<T>,
}

/// Per-thread memory for [`PolePoints::free_of_poles`].
pub struct PoleScratch<T> {
    lengths: Vec<u32>,
    values: Vec<T>,
    vm: Scratch<T>,
}

impl<T: Real> Default for PoleScratch<T> {
    fn default() -> Self {
        PoleScratch {
            lengths: Vec::new(),
            values: Vec::new(),
            vm: Scratch::new(),
        }
    }
}

impl<T: Real + Into<f64>> PolePoints<T> {
    /// Every row of `data` (or [`MAX_ROWS`] of them, evenly spaced) and
    /// [`MAX_ROWS`] points drawn uniformly from the box the rows span, from a
    /// fixed stream: the same points for any seed or thread count.
    pub fn new(data: &Dataset<T>) -> Self {
        let rows = data.select_rows(&picked_rows(data.rows()));
        Self::from_rows(rows, &column_ranges(data.columns()))
    }

    /// The points of data whose rows [`picked_rows`] picks are `rows` and
    /// whose box is `ranges` (a data-parallel run gathers both from its ranks).
    pub fn from_rows(rows: Dataset<T>, ranges: &[Interval]) -> Self {
        let (names, mut columns) = rows.into_parts();
        let mut rng = individual_rng(0x504f_4c45_5f42_4f58, 0, 0);
        for _ in 0..MAX_ROWS {
            for (column, range) in columns.iter_mut().zip(ranges) {
                let v = if range.hi > range.lo {
                    rng.random_range(range.lo..=range.hi)
                } else {
                    range.lo
                };
                column.push(T::from_f64(v));
            }
        }
        let points = Dataset::from_columns(names, columns).expect("the data's own names");
        PolePoints { points }
    }

    /// Whether every denominator and logarithm argument of `program` that
    /// reads an input keeps one sign, clear of the protection threshold, at
    /// every point. `program` must be valid for the data's inputs.
    pub fn free_of_poles(&self, program: &Program, scratch: &mut PoleScratch<T>) -> bool {
        pole_terms(program, &mut scratch.lengths)
            .iter()
            .all(|term| self.term_is_free(term, scratch))
    }

    /// Whether one term ([`pole_terms`]) keeps one sign, clear of the
    /// protection threshold, at every point.
    pub fn term_is_free(&self, term: &Program, scratch: &mut PoleScratch<T>) -> bool {
        let Ok(sub) = ValidProgram::new(term.clone(), self.points.num_vars()) else {
            return false;
        };
        scratch.values.resize(self.points.rows(), T::ZERO);
        if sub
            .evaluate(&self.points, &mut scratch.values, &mut scratch.vm)
            .is_err()
        {
            return false;
        }
        let protect: f64 = T::PROTECT.into();
        let mut signs = scratch.values.iter().map(|&v| {
            let v: f64 = v.into();
            if v > protect {
                1
            } else if v < -protect {
                -1
            } else {
                0
            }
        });
        let first = signs.next().unwrap_or(1);
        !(first == 0 || signs.any(|s| s != first))
    }
}

/// The terms of `program` a pole can come from: every denominator and
/// logarithm argument that reads an input, each as a program of its own with
/// its constants renumbered in order of use, so the same subtree is the same
/// term (equal code and pool) wherever it sits and whatever pool it came from.
pub fn pole_terms(program: &Program, lengths: &mut Vec<u32>) -> Vec<Program> {
    let code = &program.code;
    subtree_lengths(code, lengths);
    let mut terms = Vec::new();
    for (at, instr) in code.iter().enumerate() {
        if !matches!(instr.op, Op::Div | Op::Log) {
            continue;
        }
        // Postfix: the last (or only) argument ends just before its function.
        let end = at - 1;
        let start = end + 1 - lengths[end] as usize;
        let term = &code[start..=end];
        if !term.iter().any(|i| matches!(i.op, Op::Var | Op::Weighted)) {
            continue; // a constant: no pole, at worst a constant fallback
        }
        let mut constants = Vec::new();
        let mut take = |index: u16| {
            constants.push(
                program
                    .constants
                    .get(index as usize)
                    .copied()
                    .unwrap_or(f64::NAN),
            );
            (constants.len() - 1) as u16
        };
        let renumbered = term
            .iter()
            .map(|&i| match i.op {
                Op::Const => Instr::constant(take(i.arg)),
                Op::Weighted => Instr::weighted(i.arg, take(i.weight)),
                _ => i,
            })
            .collect();
        terms.push(Program::new(renumbered, constants));
    }
    terms
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(text: &str, xs: &[f64]) -> bool {
        let names: Vec<String> = vec!["x".into(), "y".into()];
        let program = gpcal_vm::infix::parse(text, &names).expect("test formula parses");
        let ys: Vec<f64> = xs.iter().map(|x| 2.0 - x).collect();
        let data = Dataset::from_columns(names, vec![xs.to_vec(), ys]).expect("columns");
        PolePoints::new(&data).free_of_poles(&program, &mut PoleScratch::default())
    }

    #[test]
    fn a_denominator_that_changes_sign_between_points_is_refused() {
        let xs = [-1.0, -0.5, 0.5, 1.0];
        assert!(!check("1 / x", &xs));
        assert!(!check("sin(x) + 1 / (y - 2)", &xs));
        assert!(!check("log(x * 3)", &xs));
    }

    #[test]
    fn a_denominator_of_one_sign_passes_even_where_intervals_would_refuse() {
        // x - 0.5 x has the interval [0.5 - 0.5, 1 - 0.25] = [0, 0.75] on x in
        // [0.5, 1], which holds zero; its values 0.25..0.5 never do.
        let xs = [0.5, 0.75, 1.0];
        assert!(check("1 / (x - 0.5 * x)", &xs));
        assert!(check("log(x * x + 1) / (y + 5)", &xs));
        let ranges = super::super::intervals::column_ranges(&[xs.to_vec()]);
        let names: Vec<String> = vec!["x".into()];
        let program = gpcal_vm::infix::parse("1 / (x - 0.5 * x)", &names).expect("parses");
        assert!(!super::super::intervals::free_of_poles(
            &program,
            &ranges,
            &mut Vec::new()
        ));
        // A constant denominator is no pole, whatever its value.
        assert!(check("x / (0.5 - 0.5)", &xs));
    }

    #[test]
    fn a_denominator_within_the_protection_threshold_is_refused() {
        let xs = [0.0001, 0.5, 1.0];
        assert!(!check("1 / x", &xs));
        assert!(check("1 / (x + 0.01)", &xs));
    }

    #[test]
    fn a_denominator_that_touches_zero_between_the_rows_is_refused() {
        // Pagie-1's grid: no row within 0.2 of the axis, so on the rows alone
        // x * x never comes near zero; box points do.
        let grid: Vec<f64> = (0..26).map(|i| -5.0 + 0.4 * i as f64).collect();
        assert!(!check("1 / (x * x)", &grid));
        assert!(!check("x / (x * x + 0.0001)", &grid));
        assert!(check("1 / (x * x + 0.5)", &grid));
    }

    #[test]
    fn long_data_is_checked_on_evenly_spaced_rows() {
        let xs: Vec<f64> = (0..10_000).map(|i| i as f64 / 10_000.0 - 0.5).collect();
        assert!(!check("1 / x", &xs));
        let shifted: Vec<f64> = xs.iter().map(|x| x + 2.0).collect();
        assert!(check("1 / x", &shifted));
    }
}
