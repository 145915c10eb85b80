//! What can be wrong with a table file, said with the file, line and column.

use std::path::PathBuf;

use thiserror::Error;

/// Why a cell cannot be used as a number.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CellProblem {
    /// Text that is not a decimal number.
    NotANumber,
    /// An empty cell.
    Empty,
    /// `NaN` or an infinity.
    NotFinite,
    /// A finite number beyond the largest value of the table's precision (f32).
    OutOfRange,
}

/// A bad cell as it is reported: where it is and what it holds (shortened).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BadCell {
    pub line: usize,
    pub column: String,
    pub shown: String,
    pub problem: CellProblem,
}

impl std::fmt::Display for BadCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (line, column, cell) = (self.line, &self.column, &self.shown);
        match self.problem {
            CellProblem::NotANumber => {
                write!(f, "line {line}, column `{column}`: {cell} is not a number")
            }
            CellProblem::Empty => write!(f, "line {line}, column `{column}`: the cell is empty"),
            CellProblem::NotFinite => {
                write!(f, "line {line}, column `{column}`: {cell} is not finite")
            }
            CellProblem::OutOfRange => write!(
                f,
                "line {line}, column `{column}`: {cell} is beyond f32's range (|v| <= 3.4e38); read the file in f64"
            ),
        }
    }
}

/// Longest cell or name text an error repeats; longer ones are cut and their length said.
const SHOWN_CHARS: usize = 40;

/// `text` in backquotes, cut to a readable length.
pub fn shown(text: &str) -> String {
    let count = text.chars().count();
    if count <= SHOWN_CHARS {
        format!("`{text}`")
    } else {
        let head: String = text.chars().take(SHOWN_CHARS).collect();
        format!("`{head}...` ({} bytes)", text.len())
    }
}

#[derive(Debug, Error)]
pub enum TableError {
    // The I/O error is part of the message, not a separate cause, so it prints once.
    #[error("cannot read {path}: {reason}")]
    Io {
        path: PathBuf,
        reason: std::io::Error,
    },
    #[error("{path}: the file is empty (expected a header line of column names)")]
    Empty { path: PathBuf },
    #[error("{path}: no data rows after the header")]
    NoRows { path: PathBuf },
    #[error("{path}, line {line}: {found} fields, but the header has {expected}")]
    FieldCount {
        path: PathBuf,
        line: usize,
        found: usize,
        expected: usize,
    },
    #[error("{path}, line {line}: a quoted field is not closed")]
    OpenQuote { path: PathBuf, line: usize },
    #[error("{path}, {cell}")]
    Cell { path: PathBuf, cell: BadCell },
    #[error("{path}, header: empty column name in position {position}")]
    EmptyName { path: PathBuf, position: usize },
    #[error("{path}, header: column name {name} appears twice (positions {first} and {second})")]
    DuplicateName {
        path: PathBuf,
        name: String,
        first: usize,
        second: usize,
    },
    #[error("{path}, header: longer than {limit} bytes without a line end")]
    HeaderTooLong { path: PathBuf, limit: usize },
    #[error("{path}: no column {name} (columns: {known})")]
    NoColumn {
        path: PathBuf,
        name: String,
        known: String,
    },
}

/// Column names for an error message: all of them when few, else the first ones and a count.
pub fn name_list(names: &[String]) -> String {
    const LISTED: usize = 12;
    let mut text: Vec<String> = names.iter().take(LISTED).map(|n| shown(n)).collect();
    if names.len() > LISTED {
        text.push(format!("... {} in all", names.len()));
    }
    text.join(", ")
}
