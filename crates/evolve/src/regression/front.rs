//! The run's accuracy-against-length front as people use it: each member's
//! formula with its linear scaling folded in and simplified (so it computes,
//! as printed, what the member predicts), scored on every training and test
//! row, PySR's score, the member a stated rule picks, and the hall-of-fame CSV.

use gpcal_vm::{Instr, Op, Program, infix};

use crate::model::{Model, ModelError, Scores};

/// Which front member becomes the model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Selection {
    /// PySR's rule: the highest score among members whose training MSE is
    /// within 1.5x of the most accurate one's (accuracy weighed against length).
    #[default]
    Best,
    /// The lowest training MSE, however long.
    Accuracy,
    /// The highest score: the largest drop in log-error per added node.
    Score,
}

/// Which front member becomes the model, and whether it is pruned first
/// (subtrees that change nothing on the training rows go: training R^2
/// within [`super::PRUNE_TOLERANCE`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelChoice {
    pub selection: Selection,
    pub prune: bool,
}

impl From<Selection> for ModelChoice {
    /// `selection`'s member, pruned (the default).
    fn from(selection: Selection) -> ModelChoice {
        ModelChoice {
            selection,
            prune: true,
        }
    }
}

/// How much worse than the most accurate member [`Selection::Best`] accepts.
const BEST_TOLERANCE: f64 = 1.5;

impl Selection {
    pub const NAMES: [&'static str; 3] = ["best", "accuracy", "score"];

    pub fn name(self) -> &'static str {
        match self {
            Selection::Best => "best",
            Selection::Accuracy => "accuracy",
            Selection::Score => "score",
        }
    }
}

impl std::str::FromStr for Selection {
    type Err = String;
    fn from_str(s: &str) -> Result<Selection, String> {
        match s {
            "best" => Ok(Selection::Best),
            "accuracy" => Ok(Selection::Accuracy),
            "score" => Ok(Selection::Score),
            other => Err(format!(
                "unknown selection `{other}` (expected one of: {})",
                Selection::NAMES.join(", ")
            )),
        }
    }
}

/// One member of the front.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontEntry {
    /// Length as evolved (the front's measure of size).
    pub length: usize,
    pub mse_train: f64,
    pub mse_test: Option<f64>,
    /// `-d ln(MSE) / d length` against the next shorter member (0 for the shortest).
    pub score: f64,
    /// What predicts: the evolved program and its scaling.
    pub model: Model,
    /// The same function as one program: scaling folded in, simplified.
    pub formula: Program,
}

impl FrontEntry {
    /// The formula over `inputs`, every digit kept (parses back exactly).
    pub fn formula_text(&self, inputs: &[String]) -> String {
        infix::print(&self.formula, inputs)
    }

    /// The formula over `inputs` with constants rounded for reading.
    pub fn formula_display(&self, inputs: &[String]) -> String {
        infix::print_rounded(&self.formula, inputs, DISPLAY_DIGITS)
    }
}

/// Significant digits of constants shown on screen.
pub const DISPLAY_DIGITS: usize = 6;

/// `slope * program + intercept` as one program, simplified.
pub fn scaled_formula(model: &Model) -> Program {
    let (slope, intercept) = model.scaling;
    let mut program = model.program.clone();
    let at = program.constants.len() as u16;
    program.constants.extend([slope, intercept]);
    program.code.extend([
        Instr::constant(at),
        Instr::function(Op::Mul),
        Instr::constant(at + 1),
        Instr::function(Op::Add),
    ]);
    program.simplify()
}

/// How a model is scored on a part of the rows.
pub(crate) type Scorer<'a> = dyn Fn(&Model) -> Result<Scores, ModelError> + 'a;

/// The front of `members` (sorted by length), each scored on the training
/// rows by `train` and (when there are any) the test rows by `test`.
pub(crate) fn score_front_with(
    members: &[Model],
    train: &Scorer,
    test: Option<&Scorer>,
) -> Result<Vec<FrontEntry>, ModelError> {
    let mse = |s: Scores| s.rmse * s.rmse;
    let mut entries: Vec<FrontEntry> = Vec::with_capacity(members.len());
    for model in members {
        let train = train(model)?;
        let test = test.map(|score| score(model)).transpose()?;
        let mse_train = mse(train);
        let score = match entries.last() {
            Some(previous) if model.program.len() > previous.length => {
                let (a, b) = (log_error(previous.mse_train), log_error(mse_train));
                (a - b) / (model.program.len() - previous.length) as f64
            }
            _ => 0.0,
        };
        entries.push(FrontEntry {
            length: model.program.len(),
            mse_train,
            mse_test: test.map(mse),
            score,
            model: model.clone(),
            formula: scaled_formula(model),
        });
    }
    Ok(entries)
}

/// A zero error would make the log infinite; the smallest normal stands in.
fn log_error(mse: f64) -> f64 {
    mse.max(f64::MIN_POSITIVE).ln()
}

/// The index of the member `rule` picks (ties go to the shorter); `None` for an empty front.
pub fn select(entries: &[FrontEntry], rule: Selection) -> Option<usize> {
    let most_accurate = first_max(entries, |e| -e.mse_train)?;
    Some(match rule {
        Selection::Accuracy => most_accurate,
        Selection::Score => first_max(entries, |e| e.score)?,
        Selection::Best => {
            let limit = BEST_TOLERANCE * entries[most_accurate].mse_train;
            let accepted = |e: &FrontEntry| e.mse_train <= limit;
            first_max(entries, |e| {
                if accepted(e) {
                    e.score
                } else {
                    f64::NEG_INFINITY
                }
            })
            .filter(|&i| accepted(&entries[i]))
            .unwrap_or(most_accurate)
        }
    })
}

/// The first index where `key` is largest (NaN keys never win).
fn first_max(entries: &[FrontEntry], key: impl Fn(&FrontEntry) -> f64) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, entry) in entries.iter().enumerate() {
        let k = key(entry);
        if best.is_none_or(|(_, b)| k > b) && !k.is_nan() {
            best = Some((i, k));
        }
    }
    best.map(|(i, _)| i).or((!entries.is_empty()).then_some(0))
}

/// The hall of fame as CSV: one row per member, the chosen one marked, the
/// formula in full precision (quoted: it may hold commas).
pub fn hall_of_fame_csv(entries: &[FrontEntry], chosen: usize, inputs: &[String]) -> String {
    let mut csv = String::from("length,mse_train,mse_test,score,chosen,formula\n");
    for (i, e) in entries.iter().enumerate() {
        let test = e.mse_test.map(|m| m.to_string()).unwrap_or_default();
        let formula = e.formula_text(inputs).replace('"', "\"\"");
        csv.push_str(&format!(
            "{},{},{test},{},{},\"{formula}\"\n",
            e.length,
            e.mse_train,
            e.score,
            u8::from(i == chosen)
        ));
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(length: usize, mse_train: f64, score: f64) -> FrontEntry {
        let program = Program::new(vec![Instr::var(0)], vec![]);
        FrontEntry {
            length,
            mse_train,
            mse_test: None,
            score,
            model: Model {
                program: program.clone(),
                scaling: (1.0, 0.0),
            },
            formula: program,
        }
    }

    #[test]
    fn each_rule_picks_its_member() {
        // A big drop at length 3, a small gain at 7, the most accurate at 11.
        let front = [
            entry(1, 10.0, 0.0),
            entry(3, 1.0, 1.15),
            entry(7, 0.9, 0.026),
            entry(11, 0.7, 0.063),
        ];
        assert_eq!(select(&front, Selection::Accuracy), Some(3));
        assert_eq!(select(&front, Selection::Score), Some(1));
        // Within 1.5 x 0.7 = 1.05: lengths 3, 7 and 11; length 3 scores highest.
        assert_eq!(select(&front, Selection::Best), Some(1));
        let strict = [entry(1, 10.0, 0.0), entry(3, 2.0, 0.8), entry(5, 1.0, 0.35)];
        assert_eq!(
            select(&strict, Selection::Best),
            Some(2),
            "2.0 is over 1.5 x 1.0"
        );
        assert_eq!(select(&[], Selection::Best), None);
    }

    #[test]
    fn scaling_is_folded_into_the_formula() {
        let names: Vec<String> = vec!["x".into()];
        let model = Model {
            program: infix::parse("x * x", &names).unwrap(),
            scaling: (2.0, -0.5),
        };
        assert_eq!(
            infix::print(&scaled_formula(&model), &names),
            "2 * (x * x) - 0.5"
        );
        let plain = Model {
            scaling: (1.0, 0.0),
            ..model
        };
        assert_eq!(infix::print(&scaled_formula(&plain), &names), "x * x");
    }
}
