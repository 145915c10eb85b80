//! A regression problem from a table: the inputs and target by name, rows
//! with invalid cells refused or dropped, and the split into training and
//! test rows. Columns are moved out of the table one at a time, so the peak
//! memory is the data plus one column.

use gpcal_table::{Cells, Table};
use gpcal_vm::{Dataset, Real};

use super::ProblemError;
use super::split::{RowSplit, Split};

/// What to fit, in a table's terms.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ProblemSpec {
    /// The column to predict.
    pub target: String,
    /// Input columns by name (`None`: every numeric column but the target).
    pub inputs: Option<Vec<String>>,
    pub split: RowSplit,
    /// Drop rows with an empty, NaN, infinite or out-of-range cell in a used
    /// column instead of refusing the table.
    pub drop_invalid: bool,
}

impl ProblemSpec {
    /// The cells the used columns must hold.
    pub(crate) fn cells(&self) -> Cells {
        if self.drop_invalid {
            Cells::AllowInvalid
        } else {
            Cells::Finite
        }
    }
}

/// Training (and test) data ready for the engine.
#[derive(Clone, Debug)]
pub struct Problem<T> {
    pub target: String,
    /// Input names in the order of the dataset's columns.
    pub inputs: Vec<String>,
    pub train: Dataset<T>,
    pub train_target: Vec<T>,
    /// The held-out rows and their target, when there are any.
    pub test: Option<(Dataset<T>, Vec<T>)>,
    /// Text columns left out of the default inputs.
    pub text_columns: Vec<String>,
    /// File lines of the rows dropped for invalid cells.
    pub dropped_lines: Vec<usize>,
    /// Bytes of the used columns over the kept rows, in this precision.
    pub column_bytes: u64,
}

impl<T: Real> Problem<T> {
    /// The problem `spec` describes in `table` (whose columns it takes).
    pub fn from_table(mut table: Table<T>, spec: &ProblemSpec) -> Result<Problem<T>, ProblemError> {
        let where_ = table.path().display().to_string();
        let target_index = table.find(&spec.target)?;
        let (inputs, text_columns) = input_names(&table, spec, target_index)?;
        let (input_indices, used) = used_columns(&table, &inputs, target_index)?;
        let cells = spec.cells();
        table.check_all(&used, cells)?;
        // Rows the fit keeps: all, or with drop_invalid those finite in every used column.
        let keep: Vec<bool> = table.finite_rows(&used);
        let dropped: Vec<usize> = (0..table.rows()).filter(|&r| !keep[r]).collect();
        if !dropped.is_empty() && dropped.len() == table.rows() {
            return Err(ProblemError::new(
                "drop_invalid",
                format!("{where_}: every row has an empty, NaN, infinite or out-of-range cell"),
            ));
        }
        let dropped_lines = dropped.iter().map(|&r| table.line_of(r)).collect();
        let rows = keep.iter().filter(|&&k| k).count();
        let split = spec.split.split(rows)?;
        let identity = split.is_identity(rows) && dropped.is_empty();
        let mut take = |k: usize| -> Result<(Vec<T>, Vec<T>), ProblemError> {
            let mut column = table.take_column(k, cells)?;
            if !dropped.is_empty() {
                let mut flags = keep.iter();
                column.retain(|_| *flags.next().unwrap_or(&false));
            }
            Ok(split_column(column, &split, identity))
        };
        let (train_target, test_target) = take(target_index)?;
        let mut train_columns = Vec::with_capacity(inputs.len());
        let mut test_columns = Vec::with_capacity(inputs.len());
        for &k in &input_indices {
            let (train, test) = take(k)?;
            train_columns.push(train);
            test_columns.push(test);
        }
        drop(table);
        if train_target.iter().all(|v| *v == train_target[0]) {
            return Err(ProblemError::new(
                "target",
                format!(
                    "{where_}: the target `{}` is constant on the training rows; there is nothing to fit",
                    spec.target
                ),
            ));
        }
        let dataset = |columns| {
            Dataset::from_columns(inputs.clone(), columns)
                .expect("distinct input names and equal columns")
        };
        let test = (!split.test.is_empty()).then(|| (dataset(test_columns), test_target));
        Ok(Problem {
            target: spec.target.clone(),
            train: dataset(train_columns),
            train_target,
            test,
            column_bytes: (rows * (inputs.len() + 1) * std::mem::size_of::<T>()) as u64,
            inputs,
            text_columns,
            dropped_lines,
        })
    }
}

impl<T: Real> Problem<T> {
    /// A problem from columns already in memory (an array from Python, say):
    /// `inputs` names `columns` in order, `target` is predicted, every row is
    /// a training row. Refused with the row and column named: a cell that is
    /// not finite, columns of different lengths, names twice or equal to the
    /// target, no inputs, a constant target.
    pub fn from_columns(
        target_name: &str,
        inputs: Vec<String>,
        columns: Vec<Vec<T>>,
        target: Vec<T>,
    ) -> Result<Problem<T>, ProblemError> {
        let data = |message: String| Err(ProblemError::Data(message));
        if inputs.is_empty() {
            return data("no input columns".into());
        }
        if inputs.len() != columns.len() {
            return data(format!(
                "{} input names for {} columns",
                inputs.len(),
                columns.len()
            ));
        }
        let mut seen = std::collections::HashSet::with_capacity(inputs.len());
        if let Some(name) = inputs.iter().find(|n| !seen.insert(n.as_str())) {
            return data(format!("the input name `{name}` is given twice"));
        }
        if inputs.iter().any(|n| n == target_name) {
            return data(format!("the target `{target_name}` is also an input"));
        }
        let rows = target.len();
        for (name, column) in inputs.iter().zip(&columns) {
            if column.len() != rows {
                return data(format!(
                    "column `{name}` has {} rows, the target {rows}",
                    column.len()
                ));
            }
        }
        let not_finite = |v: T| !v.to_f64().is_finite();
        if let Some(row) = target.iter().position(|&v| not_finite(v)) {
            return data(format!(
                "the target `{target_name}` is {} at row {row}, not a finite number",
                target[row].to_f64()
            ));
        }
        for (k, column) in columns.iter().enumerate() {
            if let Some(row) = column.iter().position(|&v| not_finite(v)) {
                return data(format!(
                    "`{}` is {} at row {row}, column {k}, not a finite number",
                    inputs[k],
                    column[row].to_f64()
                ));
            }
        }
        if rows == 0 || target.iter().all(|v| *v == target[0]) {
            return data(format!(
                "the target `{target_name}` is constant; there is nothing to fit"
            ));
        }
        let column_bytes = (rows * (inputs.len() + 1) * std::mem::size_of::<T>()) as u64;
        Ok(Problem {
            target: target_name.to_string(),
            train: Dataset::from_columns(inputs.clone(), columns)
                .map_err(|e| ProblemError::Data(e.to_string()))?,
            train_target: target,
            test: None,
            text_columns: Vec::new(),
            dropped_lines: Vec::new(),
            column_bytes,
            inputs,
        })
    }

    /// The problem with its training rows weighted (scikit-learn's
    /// `sample_weight`): the fit minimises the weighted error, and the
    /// training scores are weighted. Only for a problem without test rows,
    /// whose training rows are the weights' rows in order.
    pub fn with_weights(mut self, weights: Vec<T>) -> Result<Problem<T>, ProblemError> {
        if self.test.is_some() {
            return Err(ProblemError::Data(
                "row weights are given for unsplit data only".into(),
            ));
        }
        self.train = self
            .train
            .with_weights(weights)
            .map_err(|e| ProblemError::Data(e.to_string()))?;
        self.column_bytes += (self.train.rows() * std::mem::size_of::<T>()) as u64;
        Ok(self)
    }
}

/// The input names `spec` asks for (checked: distinct, not the target), and
/// the text columns the default set leaves out.
fn input_names<T: Real>(
    table: &Table<T>,
    spec: &ProblemSpec,
    target_index: usize,
) -> Result<(Vec<String>, Vec<String>), ProblemError> {
    input_names_with(table.names(), |k| table.is_numeric(k), spec, target_index)
}

/// [`input_names`] of a table with columns `names`, `numeric` saying which are numbers.
pub(super) fn input_names_with(
    names: &[String],
    numeric: impl Fn(usize) -> bool,
    spec: &ProblemSpec,
    target_index: usize,
) -> Result<(Vec<String>, Vec<String>), ProblemError> {
    let Some(list) = &spec.inputs else {
        // Every numeric column but the target; text columns (ids, notes) are left out.
        let (numeric, text): (Vec<usize>, Vec<usize>) = (0..names.len())
            .filter(|&k| k != target_index)
            .partition(|&k| numeric(k));
        let name = |k: &usize| names[*k].clone();
        return Ok((
            numeric.iter().map(name).collect(),
            text.iter().map(name).collect(),
        ));
    };
    let inputs: Vec<String> = list.iter().map(|s| s.trim().to_string()).collect();
    let mut seen = std::collections::HashSet::with_capacity(inputs.len());
    for name in &inputs {
        if !seen.insert(name.as_str()) {
            return Err(ProblemError::new("inputs", format!("names `{name}` twice")));
        }
        if *name == spec.target {
            return Err(ProblemError::new(
                "inputs",
                format!("includes the target `{name}`"),
            ));
        }
    }
    Ok((inputs, Vec::new()))
}

/// A column's train and test parts; the whole column is freed before the
/// next one is split.
fn split_column<T: Copy>(column: Vec<T>, split: &Split, identity: bool) -> (Vec<T>, Vec<T>) {
    if identity {
        return (column, Vec::new());
    }
    let pick = |rows: &[usize]| rows.iter().map(|&r| column[r]).collect::<Vec<T>>();
    (pick(&split.train), pick(&split.test))
}

/// The columns a fit reads from `table`: the inputs' indices, and those
/// with the target's last; refused when there are no inputs.
pub(crate) fn used_columns<T: Real>(
    table: &Table<T>,
    inputs: &[String],
    target_index: usize,
) -> Result<(Vec<usize>, Vec<usize>), ProblemError> {
    if inputs.is_empty() {
        return Err(ProblemError::new(
            "inputs",
            format!(
                "{}: no input columns besides the target",
                table.path().display()
            ),
        ));
    }
    let input_indices: Vec<usize> = inputs
        .iter()
        .map(|n| table.find(n))
        .collect::<Result<_, _>>()?;
    let used = input_indices
        .iter()
        .copied()
        .chain([target_index])
        .collect();
    Ok((input_indices, used))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn columns_in_memory_make_a_problem_or_a_named_refusal() {
        let x = vec![0.0, 1.0, 2.0, 3.0];
        let y = vec![1.0, 3.0, 5.0, 7.0];
        let p = Problem::from_columns("y", names(&["x"]), vec![x.clone()], y.clone()).unwrap();
        assert_eq!(p.train.rows(), 4);
        assert!(p.test.is_none());
        let refused = |inputs: &[&str], columns: Vec<Vec<f64>>, target: Vec<f64>| {
            Problem::from_columns("y", names(inputs), columns, target)
                .unwrap_err()
                .to_string()
        };
        let mut bad = x.clone();
        bad[2] = f64::NAN;
        assert_eq!(
            refused(&["x"], vec![bad], y.clone()),
            "`x` is NaN at row 2, column 0, not a finite number"
        );
        let mut bad_y = y.clone();
        bad_y[1] = f64::INFINITY;
        assert!(refused(&["x"], vec![x.clone()], bad_y).contains("at row 1"));
        assert!(refused(&["x", "x"], vec![x.clone(), x.clone()], y.clone()).contains("twice"));
        assert!(refused(&["y"], vec![x.clone()], y.clone()).contains("also an input"));
        assert!(refused(&["x"], vec![vec![1.0]], y.clone()).contains("has 1 rows"));
        assert!(refused(&["x"], vec![x.clone()], vec![2.0; 4]).contains("constant"));
        assert!(refused(&[], vec![], y).contains("no input"));
    }
}
