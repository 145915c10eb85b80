//! Reading numeric CSV files into column-major datasets.
//!
//! Streams the file line by line straight into the columns, so memory is the
//! columns themselves plus one line. Errors name the file, the line and the column.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::dataset::{Dataset, DatasetError};
use crate::real::Real;

#[derive(Debug, Error)]
pub enum CsvError {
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
    #[error("{path}, line {line}, column `{column}`: `{cell}` is not a number")]
    NotANumber {
        path: PathBuf,
        line: usize,
        column: String,
        cell: String,
    },
    #[error("{path}, line {line}, column `{column}`: `{cell}` is not finite")]
    NotFinite {
        path: PathBuf,
        line: usize,
        column: String,
        cell: String,
    },
    #[error("{path}, header: empty column name in position {position}")]
    EmptyName { path: PathBuf, position: usize },
    #[error("{path}, header: {source}")]
    Header { path: PathBuf, source: DatasetError },
}

/// Read a CSV file with a header of column names and numeric cells.
pub fn read_csv<T: Real>(path: &Path) -> Result<Dataset<T>, CsvError> {
    read_csv_with(path, false)
}

/// [`read_csv`], keeping `NaN` and infinite cells when `allow_non_finite`
/// (for callers that drop such rows and report them).
pub fn read_csv_with<T: Real>(path: &Path, allow_non_finite: bool) -> Result<Dataset<T>, CsvError> {
    let file = File::open(path).map_err(|reason| CsvError::Io {
        path: path.to_owned(),
        reason,
    })?;
    read_csv_from_with(
        BufReader::with_capacity(1 << 20, file),
        path,
        allow_non_finite,
    )
}

/// Read CSV text from any reader; `path` only labels errors.
pub fn read_csv_from<T: Real, R: Read>(reader: R, path: &Path) -> Result<Dataset<T>, CsvError> {
    read_csv_from_with(reader, path, false)
}

fn read_csv_from_with<T: Real, R: Read>(
    reader: R,
    path: &Path,
    allow_non_finite: bool,
) -> Result<Dataset<T>, CsvError> {
    let mut reader = BufReader::new(reader);
    let io_error = |reason| CsvError::Io {
        path: path.to_owned(),
        reason,
    };
    let mut line = String::new();
    if reader.read_line(&mut line).map_err(io_error)? == 0 {
        return Err(CsvError::Empty {
            path: path.to_owned(),
        });
    }
    let names: Vec<String> = split(&line)
        .map(|name| name.trim_matches('"').to_string())
        .collect();
    if let Some(position) = names.iter().position(String::is_empty) {
        return Err(CsvError::EmptyName {
            path: path.to_owned(),
            position: position + 1,
        });
    }
    let mut columns: Vec<Vec<T>> = vec![Vec::new(); names.len()];
    let mut line_number = 1;
    loop {
        line.clear();
        if reader.read_line(&mut line).map_err(io_error)? == 0 {
            break;
        }
        line_number += 1;
        if line.trim().is_empty() {
            continue;
        }
        let mut found = 0;
        for (k, cell) in split(&line).enumerate() {
            found += 1;
            if k >= names.len() {
                continue;
            }
            let value: f64 = cell.parse().map_err(|_| CsvError::NotANumber {
                path: path.to_owned(),
                line: line_number,
                column: names[k].clone(),
                cell: cell.to_string(),
            })?;
            if !value.is_finite() && !allow_non_finite {
                return Err(CsvError::NotFinite {
                    path: path.to_owned(),
                    line: line_number,
                    column: names[k].clone(),
                    cell: cell.to_string(),
                });
            }
            columns[k].push(T::from_f64(value));
        }
        if found != names.len() {
            return Err(CsvError::FieldCount {
                path: path.to_owned(),
                line: line_number,
                found,
                expected: names.len(),
            });
        }
    }
    if columns.first().is_none_or(Vec::is_empty) {
        return Err(CsvError::NoRows {
            path: path.to_owned(),
        });
    }
    Dataset::from_columns(names, columns).map_err(|source| CsvError::Header {
        path: path.to_owned(),
        source,
    })
}

fn split(line: &str) -> impl Iterator<Item = &str> {
    line.trim_end_matches(['\n', '\r'])
        .split(',')
        .map(str::trim)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Dataset<f64>, CsvError> {
        read_csv_from(text.as_bytes(), Path::new("t.csv"))
    }

    #[test]
    fn reads_columns_by_name() {
        let d = read("a,b\n1,2\n3.5,-4e-1\n\n").unwrap();
        assert_eq!(d.names(), ["a", "b"]);
        assert_eq!(d.column(0), [1.0, 3.5]);
        assert_eq!(d.column(1), [2.0, -0.4]);
    }

    #[test]
    fn errors_name_line_and_column() {
        let msg = |t: &str| read(t).unwrap_err().to_string();
        assert_eq!(
            msg(""),
            "t.csv: the file is empty (expected a header line of column names)"
        );
        assert_eq!(msg("a,b\n"), "t.csv: no data rows after the header");
        assert_eq!(
            msg("a,b\n1,2\n3\n"),
            "t.csv, line 3: 1 fields, but the header has 2"
        );
        assert_eq!(
            msg("a,b\n1,x\n"),
            "t.csv, line 2, column `b`: `x` is not a number"
        );
        assert_eq!(
            msg("a,b\n1,NaN\n"),
            "t.csv, line 2, column `b`: `NaN` is not finite"
        );
        assert_eq!(
            msg("a,a\n1,2\n"),
            "t.csv, header: column name `a` appears twice"
        );
        assert_eq!(
            msg("a,,c\n1,2,3\n"),
            "t.csv, header: empty column name in position 2"
        );
    }
}
