//! Column-major datasets: one contiguous column per variable.

use thiserror::Error;

use crate::real::Real;

/// A table of `rows` observations of named variables, stored column by column
/// so the interpreter reads each variable as one contiguous run.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset<T> {
    names: Vec<String>,
    columns: Vec<Vec<T>>,
    rows: usize,
    /// Per column, the largest magnitude (infinite if any cell is not finite):
    /// what the interpreter's overflow bounds start from.
    magnitudes: Vec<f64>,
    /// Per row, how much it counts in a fit's error (scikit-learn's
    /// `sample_weight`); `None`: every row alike. The interpreter never reads
    /// them: they travel with the rows so a row subset keeps its weights.
    weights: Option<Vec<T>>,
}

/// Per column, the largest `|v|`, infinite if any cell is NaN or infinite.
fn magnitudes<T: Real>(columns: &[Vec<T>]) -> Vec<f64> {
    columns
        .iter()
        .map(|column| {
            column.iter().fold(0.0f64, |largest, v| {
                let m = v.to_f64().abs();
                if m.is_nan() {
                    f64::INFINITY
                } else {
                    largest.max(m)
                }
            })
        })
        .collect()
}

#[derive(Clone, Debug, PartialEq, Error)]
pub enum DatasetError {
    #[error("column `{name}` has {got} rows but column `{first}` has {want}")]
    RaggedColumns {
        name: String,
        got: usize,
        first: String,
        want: usize,
    },
    #[error("{names} names for {columns} columns")]
    NameCount { names: usize, columns: usize },
    #[error("column name `{0}` appears twice")]
    DuplicateName(String),
    #[error("{got} row weights for {rows} rows")]
    WeightCount { got: usize, rows: usize },
    #[error("the weight of row {row} is {value}; weights are finite and not negative")]
    BadWeight { row: usize, value: f64 },
    #[error("every row weight is zero; at least one row must count")]
    ZeroWeights,
}

impl<T: Real> Dataset<T> {
    /// Build from named columns of equal length.
    pub fn from_columns(names: Vec<String>, columns: Vec<Vec<T>>) -> Result<Self, DatasetError> {
        if names.len() != columns.len() {
            return Err(DatasetError::NameCount {
                names: names.len(),
                columns: columns.len(),
            });
        }
        // A set, not a scan per name: headers of 10^5 columns exist.
        let mut seen = std::collections::HashSet::with_capacity(names.len());
        if let Some(name) = names.iter().find(|n| !seen.insert(n.as_str())) {
            return Err(DatasetError::DuplicateName(name.clone()));
        }
        let rows = columns.first().map_or(0, Vec::len);
        for (name, column) in names.iter().zip(&columns) {
            if column.len() != rows {
                return Err(DatasetError::RaggedColumns {
                    name: name.clone(),
                    got: column.len(),
                    first: names[0].clone(),
                    want: rows,
                });
            }
        }
        let magnitudes = magnitudes(&columns);
        Ok(Dataset {
            names,
            columns,
            rows,
            magnitudes,
            weights: None,
        })
    }

    /// These rows weighted by `weights` (one per row, finite, not negative,
    /// not all zero). A weight of zero leaves its row out of the error; a
    /// weight of 2 counts it as two copies would.
    pub fn with_weights(mut self, weights: Vec<T>) -> Result<Self, DatasetError> {
        if weights.len() != self.rows {
            return Err(DatasetError::WeightCount {
                got: weights.len(),
                rows: self.rows,
            });
        }
        if let Some((row, w)) = weights
            .iter()
            .enumerate()
            .find(|(_, w)| !(w.is_finite() && w.to_f64() >= 0.0))
        {
            return Err(DatasetError::BadWeight {
                row,
                value: w.to_f64(),
            });
        }
        if weights.iter().all(|w| w.to_f64() == 0.0) {
            return Err(DatasetError::ZeroWeights);
        }
        self.weights = Some(weights);
        Ok(self)
    }

    /// The rows' weights, when they are weighted.
    pub fn weights(&self) -> Option<&[T]> {
        self.weights.as_deref()
    }

    /// Columns named `x0, x1, ...`.
    pub fn from_unnamed_columns(columns: Vec<Vec<T>>) -> Result<Self, DatasetError> {
        let names = (0..columns.len()).map(|i| format!("x{i}")).collect();
        Self::from_columns(names, columns)
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn num_vars(&self) -> usize {
        self.columns.len()
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn column(&self, index: usize) -> &[T] {
        &self.columns[index]
    }

    pub fn columns(&self) -> &[Vec<T>] {
        &self.columns
    }

    /// Per column, the largest magnitude of a cell (infinite if a cell is NaN
    /// or infinite).
    pub fn magnitudes(&self) -> &[f64] {
        &self.magnitudes
    }

    /// Index of the column called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The rows at `indices` (in that order), every column.
    pub fn select_rows(&self, indices: &[usize]) -> Dataset<T> {
        let columns: Vec<Vec<T>> = self
            .columns
            .iter()
            .map(|c| indices.iter().map(|&r| c[r]).collect())
            .collect();
        Dataset {
            names: self.names.clone(),
            magnitudes: magnitudes(&columns),
            columns,
            rows: indices.len(),
            weights: self
                .weights
                .as_ref()
                .map(|w| indices.iter().map(|&r| w[r]).collect()),
        }
    }

    /// The columns at `indices` (in that order), every row.
    pub fn select_columns(&self, indices: &[usize]) -> Dataset<T> {
        Dataset {
            names: indices.iter().map(|&k| self.names[k].clone()).collect(),
            columns: indices.iter().map(|&k| self.columns[k].clone()).collect(),
            rows: self.rows,
            magnitudes: indices.iter().map(|&k| self.magnitudes[k]).collect(),
            weights: self.weights.clone(),
        }
    }

    /// The names and columns, moved out (no copy; the weights are dropped).
    pub fn into_parts(self) -> (Vec<String>, Vec<Vec<T>>) {
        (self.names, self.columns)
    }

    /// Keep the rows where `keep` is true, in place (no second copy of the data).
    ///
    /// # Panics
    /// If `keep` does not have one entry per row.
    pub fn retain_rows(&mut self, keep: &[bool]) {
        assert_eq!(keep.len(), self.rows, "one keep flag per row");
        for column in &mut self.columns {
            let mut flags = keep.iter();
            column.retain(|_| *flags.next().unwrap_or(&false));
            column.shrink_to_fit();
        }
        if let Some(weights) = &mut self.weights {
            let mut flags = keep.iter();
            weights.retain(|_| *flags.next().unwrap_or(&false));
        }
        self.rows = keep.iter().filter(|&&k| k).count();
        self.magnitudes = magnitudes(&self.columns);
    }

    /// Whether every cell is finite (the closure guarantee needs finite data).
    pub fn all_finite(&self) -> bool {
        self.columns.iter().all(|c| c.iter().all(|v| v.is_finite()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retain_rows_keeps_the_flagged_rows_in_order() {
        let mut d =
            Dataset::from_unnamed_columns(vec![vec![1.0, 2.0, 3.0, 4.0], vec![5.0, 6.0, 7.0, 8.0]])
                .unwrap();
        d.retain_rows(&[true, false, false, true]);
        assert_eq!(d.rows(), 2);
        assert_eq!(d.column(0), [1.0, 4.0]);
        assert_eq!(d.column(1), [5.0, 8.0]);
        let (names, columns) = d.into_parts();
        assert_eq!(names, ["x0", "x1"]);
        assert_eq!(columns, [vec![1.0, 4.0], vec![5.0, 8.0]]);
    }

    #[test]
    fn magnitudes_follow_the_rows_kept_and_flag_non_finite_cells() {
        let mut d =
            Dataset::from_unnamed_columns(vec![vec![1.0, -7.0, 3.0], vec![f64::NAN, 2.0, -0.5]])
                .unwrap();
        assert_eq!(d.magnitudes(), [7.0, f64::INFINITY]);
        assert_eq!(d.select_rows(&[2]).magnitudes(), [3.0, 0.5]);
        assert_eq!(d.select_columns(&[0]).magnitudes(), [7.0]);
        d.retain_rows(&[true, false, true]);
        assert_eq!(d.magnitudes(), [3.0, f64::INFINITY]);
    }

    #[test]
    fn weights_are_checked_and_follow_the_rows() {
        let d = Dataset::from_unnamed_columns(vec![vec![1.0, 2.0, 3.0]]).unwrap();
        assert_eq!(d.weights(), None);
        assert_eq!(
            d.clone().with_weights(vec![1.0, 2.0]),
            Err(DatasetError::WeightCount { got: 2, rows: 3 })
        );
        assert!(matches!(
            d.clone().with_weights(vec![1.0, -1.0, 0.0]),
            Err(DatasetError::BadWeight { row: 1, .. })
        ));
        assert!(matches!(
            d.clone().with_weights(vec![1.0, 1.0, f64::NAN]),
            Err(DatasetError::BadWeight { row: 2, .. })
        ));
        assert_eq!(
            d.clone().with_weights(vec![0.0; 3]),
            Err(DatasetError::ZeroWeights)
        );
        let mut w = d.with_weights(vec![0.5, 0.0, 2.0]).unwrap();
        assert_eq!(w.select_rows(&[2, 0]).weights(), Some(&[2.0, 0.5][..]));
        assert_eq!(w.select_columns(&[0]).weights(), Some(&[0.5, 0.0, 2.0][..]));
        w.retain_rows(&[false, true, true]);
        assert_eq!(w.weights(), Some(&[0.0, 2.0][..]));
    }
}
