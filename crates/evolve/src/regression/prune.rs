//! Pruning the chosen model: evolution and local search leave terms that do
//! nothing on the data (`3.5e-8 * x1`, `0.0407 * x1 - 0.0407 * x1`), which
//! hide the formula a model found and cost every evaluation. A subtree whose
//! replacement by zero leaves the training R^2 within [`PRUNE_TOLERANCE`]
//! of the model's goes.
//!
//! The candidates are scored by the regression's own scorer, so a
//! data-parallel run (scores summed over every rank's rows) prunes the same
//! subtrees on every rank, and the pruned model equals a single-process one.

use gpcal_vm::structure::subtree_start;
use gpcal_vm::{Instr, Op, Program};

use super::front::Scorer;
use crate::model::{Model, ModelError};

/// Largest loss of training R^2 the pruned subtrees may cost, together: the
/// predictions move by at most a millionth of the target's standard
/// deviation (RMS). At 1e-9 an exact fit (MSE 1e-30) lost its compensating
/// small terms and came out at MSE 5e-9, no longer exact.
pub const PRUNE_TOLERANCE: f64 = 1e-12;

/// `model` without the subtrees that change nothing on the training rows
/// (scored by `train`), then with its constant subtrees folded (`model`
/// itself when nothing goes). Candidates
/// are taken from the root down (a subtree before its parts), each judged
/// against the unpruned model's R^2, so their losses together stay within
/// `tolerance`; at most one scoring per node. A model whose R^2 is not
/// finite (a constant target) is left as it is.
pub(crate) fn prune(model: &Model, train: &Scorer, tolerance: f64) -> Result<Model, ModelError> {
    let base = train(model)?.r2;
    if !base.is_finite() {
        return Ok(model.clone());
    }
    let mut current = model.program.clone();
    // Postfix order puts a subtree's root last and its parts before it, so
    // walking back from the root's last operand meets a subtree before its
    // parts; a replaced subtree [start, at] leaves everything before `start`
    // where it was.
    let mut at = current.code.len().saturating_sub(1);
    while at > 0 {
        at -= 1;
        let start = subtree_start(&current.code, at);
        if is_zero(&current, start, at) {
            at = start;
            continue;
        }
        let candidate = Model {
            program: with_zero(&current, start, at),
            scaling: model.scaling,
        };
        if train(&candidate).is_ok_and(|s| s.r2 >= base - tolerance) {
            current = candidate.program;
            at = start;
        }
    }
    if current == model.program {
        return Ok(model.clone());
    }
    Ok(Model {
        program: current.fold_constant_subtrees(),
        scaling: model.scaling,
    })
}

/// Whether the subtree `[start, end]` is already the constant zero.
fn is_zero(program: &Program, start: usize, end: usize) -> bool {
    let instr = program.code[end];
    start == end && instr.op == Op::Const && program.constants[instr.arg as usize] == 0.0
}

/// `program` with the subtree `[start, end]` replaced by the constant zero
/// (a new pool entry; folding rebuilds the pool).
fn with_zero(program: &Program, start: usize, end: usize) -> Program {
    let mut constants = program.constants.clone();
    constants.push(0.0);
    let mut code = Vec::with_capacity(program.code.len() - (end - start));
    code.extend_from_slice(&program.code[..start]);
    code.push(Instr::constant((constants.len() - 1) as u16));
    code.extend_from_slice(&program.code[end + 1..]);
    Program { code, constants }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scores;
    use gpcal_vm::Dataset;
    use gpcal_vm::infix::parse;

    fn data() -> (Dataset<f64>, Vec<f64>, Vec<String>) {
        let names: Vec<String> = ["x0", "x1", "x2"].iter().map(|s| s.to_string()).collect();
        let n = 400;
        let column = |k: usize| -> Vec<f64> {
            (0..n)
                .map(|i| ((i * (7 + 4 * k)) % 97) as f64 / 24.0 - 2.0)
                .collect()
        };
        let columns = vec![column(0), column(1), column(2)];
        let target: Vec<f64> = (0..n)
            .map(|i| 1.3 * columns[0][i] * columns[1][i] + (columns[2][i]).sin())
            .collect();
        (
            Dataset::from_columns(names.clone(), columns).unwrap(),
            target,
            names,
        )
    }

    fn model(text: &str, names: &[String]) -> Model {
        Model {
            program: parse(text, names).unwrap().fold_weighted_leaves(),
            scaling: (1.0, 0.0),
        }
    }

    /// Negligible terms go (a tiny weighted leaf, a pair that cancels, a
    /// tiny factor's whole product), the formula's own terms stay, and the
    /// training R^2 moves by no more than the tolerance.
    #[test]
    fn drops_what_changes_nothing_and_keeps_the_formula() {
        let (data, target, names) = data();
        let train = |m: &Model| m.score(&data, &target);
        let messy = model(
            "1.3 * x0 * x1 + 3.5e-8 * x2 + sin(x2 + (0.0407 * x1 - 0.0407 * x1)) \
             + 2e-9 * x0 * cos(x1)",
            &names,
        );
        let pruned = prune(&messy, &train, PRUNE_TOLERANCE).unwrap();
        let clean = model("1.3 * x0 * x1 + sin(x2)", &names);
        let score = |m: &Model| -> Scores { train(m).unwrap() };
        assert!(score(&pruned).r2 >= score(&messy).r2 - PRUNE_TOLERANCE);
        assert_eq!(
            gpcal_vm::infix::print(&pruned.program.simplify(), &names),
            gpcal_vm::infix::print(&clean.program.simplify(), &names)
        );
        // Nothing left to prune in the clean formula.
        assert_eq!(prune(&clean, &train, PRUNE_TOLERANCE).unwrap(), clean);
    }

    /// A lone constant that changes nothing becomes zero: the program is
    /// then another one of the same length (the chosen front entry must
    /// follow it even though no node went).
    #[test]
    fn zeroes_a_constant_that_changes_nothing() {
        let (data, target, names) = data();
        let train = |m: &Model| m.score(&data, &target);
        let tiny = model("1.3 * x0 * x1 + sin(x2) + 5e-17", &names);
        let pruned = prune(&tiny, &train, PRUNE_TOLERANCE).unwrap();
        assert_eq!(pruned.program.len(), tiny.program.len());
        assert!(
            !pruned.program.constants.contains(&5e-17),
            "{:?}",
            pruned.program
        );
    }

    /// A term that matters, however small its constant, is kept: here the
    /// target carries `3e-4 * x2` on top of terms a thousand times larger.
    #[test]
    fn keeps_a_small_term_the_data_needs() {
        let (data, target, names) = data();
        let target: Vec<f64> = target
            .iter()
            .zip(data.column(2))
            .map(|(t, x)| t + 3e-4 * x)
            .collect();
        let train = |m: &Model| m.score(&data, &target);
        let exact = model("1.3 * x0 * x1 + sin(x2) + 0.0003 * x2", &names);
        let pruned = prune(&exact, &train, PRUNE_TOLERANCE).unwrap();
        assert_eq!(pruned.program.len(), exact.program.len());
    }
}
