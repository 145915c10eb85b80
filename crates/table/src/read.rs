//! Reading a CSV file into numeric columns, streamed and parsed in parallel.
//!
//! Memory is the columns plus one chunk of the file. Every column is read, but
//! a column only has to be numbers where a caller uses it: a text column (an
//! `id`, a comment) or a `NaN` is recorded with its first bad cell and reported
//! when, and only when, something asks for that column.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use gpcal_vm::{Dataset, Real};

use crate::error::{BadCell, CellProblem, TableError, name_list, shown};
use crate::fields::{HeaderTooLong, LineEnd, MAX_HEADER_BYTES, read_header, split_fields};
use crate::number::parse_number;

/// A table read from a file: named columns of numbers, each knowing its first unusable cell.
#[derive(Clone, Debug)]
pub struct Table<T> {
    path: PathBuf,
    names: Vec<String>,
    /// Each name's position (lookups by name stay constant-time on wide files).
    positions: HashMap<String, usize>,
    columns: Vec<Column<T>>,
    rows: usize,
    /// File lines (1-based) of blank lines between data rows, in order.
    blank_lines: Vec<usize>,
    /// File lines before the first data row's: the header, and for a part
    /// of the file ([`crate::parts`]) every line of the parts before.
    lines_before: usize,
}

#[derive(Clone, Debug)]
struct Column<T> {
    /// Empty once the column is known to hold text.
    values: Vec<T>,
    /// Every cell as written, for the columns a caller asked to keep as text
    /// (names, labels); `None` for the others, which cost nothing more.
    cells: Option<Vec<String>>,
    /// The first cell that is not a number (the column is then text).
    text: Option<BadCell>,
    /// The first empty, `NaN`, infinite or out-of-range cell (kept as `NaN` or infinity).
    invalid: Option<BadCell>,
}

/// What cells a column may hold to be used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cells {
    /// Finite numbers only.
    Finite,
    /// Numbers, with `NaN`, infinities and empty cells (as `NaN`) allowed: for
    /// callers that drop such rows and say so.
    AllowInvalid,
}

impl<T: Real> Table<T> {
    /// The file the table came from (what errors name).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Every column name, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Position of the column called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.positions.get(name).copied()
    }

    /// Position of the column called `name`, or an error listing the columns.
    pub fn find(&self, name: &str) -> Result<usize, TableError> {
        self.index_of(name).ok_or_else(|| TableError::NoColumn {
            path: self.path.clone(),
            name: shown(name),
            known: name_list(&self.names),
        })
    }

    /// Column `k`'s cells as written (trimmed), when it was read with
    /// [`read_table_keeping_text`] naming it.
    pub fn text_cells(&self, k: usize) -> Option<&[String]> {
        self.columns[k].cells.as_deref()
    }

    /// Whether column `k` holds only numbers (possibly `NaN` or empty cells).
    pub fn is_numeric(&self, k: usize) -> bool {
        self.columns[k].text.is_none()
    }

    /// Whether column `k` can be used under `cells`; else the first cell that stops it.
    pub fn check(&self, k: usize, cells: Cells) -> Result<(), TableError> {
        let column = &self.columns[k];
        let bad = match (&column.text, &column.invalid, cells) {
            (Some(cell), _, _) => Some(cell),
            (None, Some(cell), Cells::Finite) => Some(cell),
            _ => None,
        };
        match bad {
            Some(cell) => Err(TableError::Cell {
                path: self.path.clone(),
                cell: cell.clone(),
            }),
            None => Ok(()),
        }
    }

    /// Whether every column at `indices` can be used under `cells`; else the
    /// bad cell nearest the top of the file among them.
    pub fn check_all(&self, indices: &[usize], cells: Cells) -> Result<(), TableError> {
        let first = indices
            .iter()
            .filter_map(|&k| self.check(k, cells).err())
            .min_by_key(|e| match e {
                TableError::Cell { cell, .. } => cell.line,
                _ => 0,
            });
        first.map_or(Ok(()), Err)
    }

    /// Column `k`'s values, if it can be used under `cells`.
    pub fn column(&self, k: usize, cells: Cells) -> Result<&[T], TableError> {
        self.check(k, cells)?;
        Ok(&self.columns[k].values)
    }

    /// The column called `name` (finite numbers only).
    pub fn named(&self, name: &str) -> Result<&[T], TableError> {
        self.column(self.find(name)?, Cells::Finite)
    }

    /// Column `k`'s values moved out (it is empty afterwards), if usable under `cells`.
    pub fn take_column(&mut self, k: usize, cells: Cells) -> Result<Vec<T>, TableError> {
        self.check(k, cells)?;
        Ok(std::mem::take(&mut self.columns[k].values))
    }

    /// The columns at `indices`, copied into a dataset under their names.
    pub fn dataset(&self, indices: &[usize], cells: Cells) -> Result<Dataset<T>, TableError> {
        let mut columns = Vec::with_capacity(indices.len());
        for &k in indices {
            columns.push(self.column(k, cells)?.to_vec());
        }
        let names = indices.iter().map(|&k| self.names[k].clone()).collect();
        Ok(Dataset::from_columns(names, columns)
            .expect("a table's names are distinct and its columns equal"))
    }

    /// Every column, which must all be finite numbers, as a dataset.
    pub fn into_dataset(mut self) -> Result<Dataset<T>, TableError> {
        let mut columns = Vec::with_capacity(self.names.len());
        for k in 0..self.names.len() {
            columns.push(self.take_column(k, Cells::Finite)?);
        }
        Ok(Dataset::from_columns(self.names, columns)
            .expect("a table's names are distinct and its columns equal"))
    }

    /// The 1-based file line of data row `row` (blank lines counted).
    pub fn line_of(&self, row: usize) -> usize {
        let mut line = row + self.lines_before + 1;
        for &blank in &self.blank_lines {
            if blank <= line {
                line += 1;
            } else {
                break;
            }
        }
        line
    }

    /// Per row, whether every column at `indices` is finite there.
    pub fn finite_rows(&self, indices: &[usize]) -> Vec<bool> {
        (0..self.rows)
            .map(|r| {
                indices
                    .iter()
                    .all(|&k| self.columns[k].values.get(r).is_some_and(|v| v.is_finite()))
            })
            .collect()
    }
}

/// Read a CSV file: a header of column names, then rows of cells.
pub fn read_table<T: Real>(path: &Path) -> Result<Table<T>, TableError> {
    read_table_keeping_text(path, &[])
}

/// Read CSV text from any reader; `path` only labels errors.
pub fn read_table_from<T: Real, R: Read>(reader: R, path: &Path) -> Result<Table<T>, TableError> {
    read_in_chunks(reader, path, CHUNK_BYTES, &[])
}

/// [`read_table`], also keeping the cells of the columns named in `text`
/// as written ([`Table::text_cells`]): labels such as a marker's name.
pub fn read_table_keeping_text<T: Real>(
    path: &Path,
    text: &[&str],
) -> Result<Table<T>, TableError> {
    let file = File::open(path).map_err(|reason| TableError::Io {
        path: path.to_owned(),
        reason,
    })?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(TableError::Io {
            path: path.to_owned(),
            reason: std::io::Error::new(std::io::ErrorKind::IsADirectory, "it is a directory"),
        });
    }
    read_in_chunks(file, path, CHUNK_BYTES, text)
}

/// [`read_table_keeping_text`] from any reader; `path` only labels errors.
pub fn read_table_keeping_text_from<T: Real, R: Read>(
    reader: R,
    path: &Path,
    text: &[&str],
) -> Result<Table<T>, TableError> {
    read_in_chunks(reader, path, CHUNK_BYTES, text)
}

/// Read a CSV file whose every column must be finite numbers, as a dataset.
pub fn read_dataset<T: Real>(path: &Path) -> Result<Dataset<T>, TableError> {
    read_table(path)?.into_dataset()
}

/// [`read_dataset`] from any reader; `path` only labels errors.
pub fn read_dataset_from<T: Real, R: Read>(
    reader: R,
    path: &Path,
) -> Result<Dataset<T>, TableError> {
    read_table_from(reader, path)?.into_dataset()
}

/// The column names of a header line, checked: none empty, none twice.
fn parse_names(header: &[u8], path: &Path) -> Result<Vec<String>, TableError> {
    let text = String::from_utf8_lossy(header);
    let names: Vec<String> = split_fields(&text)
        .map_err(|()| TableError::OpenQuote {
            path: path.to_owned(),
            line: 1,
        })?
        .into_iter()
        .map(|n| n.into_owned())
        .collect();
    if let Some(position) = names.iter().position(String::is_empty) {
        return Err(TableError::EmptyName {
            path: path.to_owned(),
            position: position + 1,
        });
    }
    let mut seen: HashMap<&str, usize> = HashMap::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        if let Some(first) = seen.insert(name, i) {
            return Err(TableError::DuplicateName {
                path: path.to_owned(),
                name: shown(name),
                first: first + 1,
                second: i + 1,
            });
        }
    }
    Ok(names)
}

/// Turns every `\r` into `\n`, for files whose lines end in a lone `\r`.
pub(crate) struct CarriageReturns<R>(pub(crate) R);

impl<R: Read> Read for CarriageReturns<R> {
    fn read(&mut self, buffer: &mut [u8]) -> std::io::Result<usize> {
        let n = self.0.read(buffer)?;
        for b in &mut buffer[..n] {
            if *b == b'\r' {
                *b = b'\n';
            }
        }
        Ok(n)
    }
}

fn read_in_chunks<T: Real, R: Read>(
    reader: R,
    path: &Path,
    chunk_bytes: usize,
    text: &[&str],
) -> Result<Table<T>, TableError> {
    let mut reader = BufReader::new(reader);
    let (names, line_end) = header_of(&mut reader, path)?;
    let body: Box<dyn Read> = match line_end {
        LineEnd::Newline => Box::new(reader),
        LineEnd::CarriageReturn => Box::new(CarriageReturns(reader)),
    };
    let table = read_body(body, path, names, chunk_bytes, text, 1)?;
    if table.rows == 0 {
        return Err(TableError::NoRows {
            path: path.to_owned(),
        });
    }
    Ok(table)
}

/// The column names of the header `reader` starts with (checked), and the
/// file's line-end convention.
pub(crate) fn header_of(
    reader: &mut impl std::io::BufRead,
    path: &Path,
) -> Result<(Vec<String>, LineEnd), TableError> {
    let Some((header, line_end)) = read_header(reader).map_err(|e| io_error(e, path))? else {
        return Err(TableError::Empty {
            path: path.to_owned(),
        });
    };
    Ok((parse_names(&header, path)?, line_end))
}

pub(crate) fn io_error(reason: std::io::Error, path: &Path) -> TableError {
    if reason.get_ref().is_some_and(|e| e.is::<HeaderTooLong>()) {
        TableError::HeaderTooLong {
            path: path.to_owned(),
            limit: MAX_HEADER_BYTES,
        }
    } else {
        TableError::Io {
            path: path.to_owned(),
            reason,
        }
    }
}

/// The data rows of `body` (`\n`-ended lines, the first being file line
/// `lines_before + 1`) under the columns `names`; no rows is not an error here.
pub(crate) fn read_body<T: Real>(
    mut body: impl Read,
    path: &Path,
    names: Vec<String>,
    chunk_bytes: usize,
    text: &[&str],
    first_lines: usize,
) -> Result<Table<T>, TableError> {
    let keep: Vec<bool> = names.iter().map(|n| text.contains(&n.as_str())).collect();
    let context = Context {
        path,
        names: &names,
        keep: &keep,
    };
    let mut columns: Vec<Column<T>> = keep
        .iter()
        .map(|&kept| Column {
            values: Vec::new(),
            cells: kept.then(Vec::new),
            text: None,
            invalid: None,
        })
        .collect();
    let mut blank_lines = Vec::new();
    let mut rows = 0;
    // Whole lines are taken a chunk at a time and parsed in parallel pieces;
    // memory is the columns plus one chunk, and the pieces join in file order.
    let mut buffer: Vec<u8> = Vec::with_capacity(chunk_bytes);
    let mut lines_before = first_lines;
    loop {
        let filled = buffer.len();
        buffer.resize(filled + chunk_bytes, 0);
        let got = read_fully(&mut body, &mut buffer[filled..]).map_err(|e| io_error(e, path))?;
        buffer.truncate(filled + got);
        let at_end = got < chunk_bytes;
        let complete = if at_end {
            buffer.len()
        } else {
            match buffer.iter().rposition(|&b| b == b'\n') {
                Some(i) => i + 1,
                // One line longer than a chunk: read on until it ends.
                None => continue,
            }
        };
        lines_before += parse_chunk(
            &buffer[..complete],
            lines_before,
            &context,
            &mut columns,
            &mut blank_lines,
            &mut rows,
        )?;
        buffer.drain(..complete);
        if at_end {
            break;
        }
    }
    for column in &mut columns {
        if column.text.is_some() {
            column.values = Vec::new();
        } else {
            // Growth left up to half of each column's capacity unused: give it back.
            column.values.shrink_to_fit();
        }
    }
    let positions = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.clone(), i))
        .collect();
    Ok(Table {
        path: path.to_owned(),
        positions,
        names,
        columns,
        rows,
        blank_lines,
        lines_before: first_lines,
    })
}

/// Bytes read per chunk, and the size of the pieces a chunk is parsed in.
pub(crate) const CHUNK_BYTES: usize = 8 << 20;
const PIECE_BYTES: usize = 256 << 10;

/// What every piece needs to parse and to name its errors.
struct Context<'a> {
    path: &'a Path,
    names: &'a [String],
    /// Per column: whether its cells are kept as text too.
    keep: &'a [bool],
}

/// Read until `buffer` is full or the input ends; the number of bytes read.
fn read_fully(reader: &mut impl Read, buffer: &mut [u8]) -> std::io::Result<usize> {
    let mut done = 0;
    while done < buffer.len() {
        match reader.read(&mut buffer[done..]) {
            Ok(0) => break,
            Ok(n) => done += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(done)
}

/// Parse the whole lines in `chunk` (whose first line is line `lines_before + 1`)
/// onto the end of `columns`; returns the number of lines it held.
fn parse_chunk<T: Real>(
    chunk: &[u8],
    lines_before: usize,
    context: &Context,
    columns: &mut [Column<T>],
    blank_lines: &mut Vec<usize>,
    rows: &mut usize,
) -> Result<usize, TableError> {
    use rayon::prelude::*;
    // Cut at line ends near every PIECE_BYTES.
    let mut bounds = vec![0];
    while let Some(&last) = bounds.last() {
        if last >= chunk.len() {
            break;
        }
        let nominal = (last + PIECE_BYTES).min(chunk.len());
        let cut = chunk[nominal..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(chunk.len(), |i| nominal + i + 1);
        bounds.push(cut);
    }
    let pieces: Vec<&[u8]> = bounds.windows(2).map(|w| &chunk[w[0]..w[1]]).collect();
    // Pieces count their own lines; line numbers are fixed up from the counts
    // of the pieces before, so nothing scans the chunk serially.
    let parsed: Vec<Result<Piece<T>, TableError>> = pieces
        .par_iter()
        .map(|piece| parse_piece(piece, context))
        .collect();
    let mut lines = lines_before;
    for part in parsed {
        let piece = part.map_err(|e| after_lines(e, lines))?;
        for (column, mut values) in columns.iter_mut().zip(piece.columns) {
            let moved = |cell: Option<BadCell>| {
                cell.map(|mut c| {
                    c.line += lines;
                    c
                })
            };
            if column.text.is_none() {
                column.text = moved(values.text);
            }
            if column.invalid.is_none() {
                column.invalid = moved(values.invalid);
            }
            if column.text.is_none() {
                column.values.append(&mut values.values);
            } else {
                column.values = Vec::new();
            }
            if let (Some(all), Some(more)) = (&mut column.cells, &mut values.cells) {
                all.append(more);
            }
        }
        blank_lines.extend(piece.blank_lines.iter().map(|b| b + lines));
        *rows += piece.lines - piece.blank_lines.len();
        lines += piece.lines;
    }
    Ok(lines - lines_before)
}

/// The same error with its line number moved down by `lines`.
fn after_lines(mut error: TableError, lines: usize) -> TableError {
    match &mut error {
        TableError::FieldCount { line, .. } | TableError::OpenQuote { line, .. } => *line += lines,
        TableError::Cell { cell, .. } => cell.line += lines,
        _ => {}
    }
    error
}

/// A parsed piece: its columns, its line count, and which of its lines were blank
/// (line numbers count from 1 within the piece).
struct Piece<T> {
    columns: Vec<Column<T>>,
    lines: usize,
    blank_lines: Vec<usize>,
}

/// One piece of whole lines. One pass over the bytes finds the cells (`,` and
/// `\n` are ASCII, so every cut is a character boundary) and most numbers take
/// [`parse_number`]'s fast path; a line with a quote takes the quoting path.
fn parse_piece<T: Real>(piece: &[u8], context: &Context) -> Result<Piece<T>, TableError> {
    // One UTF-8 check per piece; invalid bytes become U+FFFD, so the cell
    // holding them fails to parse and is named in the error.
    let text = match std::str::from_utf8(piece) {
        Ok(text) => std::borrow::Cow::Borrowed(text),
        Err(_) => String::from_utf8_lossy(piece),
    };
    let width = context.names.len();
    let mut columns: Vec<Column<T>> = (0..width)
        .map(|k| Column {
            values: Vec::with_capacity(piece.len() / (4 * width) + 1),
            cells: context.keep[k].then(Vec::new),
            text: None,
            invalid: None,
        })
        .collect();
    let mut blank_lines = Vec::new();
    let body = text.strip_suffix('\n').unwrap_or(&text);
    let bytes = body.as_bytes();
    let mut count = 0;
    let mut start = 0;
    while start <= bytes.len() {
        count += 1;
        let end = bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| start + i);
        let line = body[start..end]
            .strip_suffix('\r')
            .unwrap_or(&body[start..end]);
        start = end + 1;
        if line.trim().is_empty() {
            blank_lines.push(count);
            continue;
        }
        let mut found = 0;
        if line.contains('"') {
            let fields = split_fields(line).map_err(|()| TableError::OpenQuote {
                path: context.path.to_owned(),
                line: count,
            })?;
            for (k, cell) in fields.iter().enumerate() {
                found += 1;
                if k < width {
                    take_cell(&mut columns[k], cell.as_bytes(), count, &context.names[k]);
                }
            }
        } else {
            for (k, cell) in line.as_bytes().split(|&b| b == b',').enumerate() {
                found += 1;
                if k < width {
                    take_cell(&mut columns[k], cell.trim_ascii(), count, &context.names[k]);
                }
            }
        }
        if found != width {
            return Err(TableError::FieldCount {
                path: context.path.to_owned(),
                line: count,
                found,
                expected: width,
            });
        }
    }
    Ok(Piece {
        columns,
        lines: count,
        blank_lines,
    })
}

/// Parse one cell onto its column, noting the first cell of each kind of trouble.
#[inline]
fn take_cell<T: Real>(column: &mut Column<T>, cell: &[u8], line: usize, name: &str) {
    if let Some(cells) = &mut column.cells {
        cells.push(String::from_utf8_lossy(cell).into_owned());
    }
    if column.text.is_some() {
        return;
    }
    let note = |problem| BadCell {
        line,
        column: name.to_string(),
        shown: shown(&String::from_utf8_lossy(cell)),
        problem,
    };
    let value = match parse_number(cell) {
        Some(v) => v,
        None if cell.is_empty() => {
            if column.invalid.is_none() {
                column.invalid = Some(note(CellProblem::Empty));
            }
            f64::NAN
        }
        None => {
            column.text = Some(note(CellProblem::NotANumber));
            column.values = Vec::new();
            return;
        }
    };
    // Conversion to f32 saturates: a cell beyond its range is named, not clamped.
    let problem = if !value.is_finite() {
        Some(CellProblem::NotFinite)
    } else if value.abs() > T::MAX.to_f64() {
        Some(CellProblem::OutOfRange)
    } else {
        None
    };
    match problem {
        Some(problem) => {
            if column.invalid.is_none() {
                column.invalid = Some(note(problem));
            }
            column.values.push(T::from_f64(f64::NAN));
        }
        None => column.values.push(T::from_f64(value)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Dataset<f64>, TableError> {
        read_dataset_from(text.as_bytes(), Path::new("t.csv"))
    }

    fn table(text: &str) -> Table<f64> {
        read_table_from(text.as_bytes(), Path::new("t.csv")).unwrap()
    }

    #[test]
    fn text_columns_are_kept_as_written_when_asked() {
        let text = "x,marker,note\n1,A,hello\n2, \"B, left\" ,x\n3,7,y\n";
        let t: Table<f64> =
            read_table_keeping_text_from(text.as_bytes(), Path::new("t.csv"), &["marker"]).unwrap();
        let k = t.find("marker").unwrap();
        assert_eq!(t.text_cells(k).unwrap(), ["A", "B, left", "7"]);
        assert!(
            t.text_cells(t.find("note").unwrap()).is_none(),
            "only what was asked"
        );
        assert_eq!(t.column(0, Cells::Finite).unwrap(), [1.0, 2.0, 3.0]);
        // Kept across the parallel pieces and chunks of a long file.
        let long: String = std::iter::once("x,marker\n".to_string())
            .chain((0..200_000).map(|i| format!("{i},m{}\n", i % 3)))
            .collect();
        let t: Table<f64> =
            read_table_keeping_text_from(long.as_bytes(), Path::new("t.csv"), &["marker"]).unwrap();
        let cells = t.text_cells(1).unwrap();
        assert_eq!(cells.len(), 200_000);
        assert!(
            cells
                .iter()
                .enumerate()
                .all(|(i, c)| *c == format!("m{}", i % 3))
        );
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
            msg("a,b\n1,\n"),
            "t.csv, line 2, column `b`: the cell is empty"
        );
        assert_eq!(
            msg("a,a\n1,2\n"),
            "t.csv, header: column name `a` appears twice (positions 1 and 2)"
        );
        assert_eq!(
            msg("a,,c\n1,2,3\n"),
            "t.csv, header: empty column name in position 2"
        );
        assert_eq!(
            msg("a,\"b\n1,2\n"),
            "t.csv, line 1: a quoted field is not closed"
        );
    }

    #[test]
    fn unused_text_columns_are_not_errors_until_used() {
        let t = table("id,x,y\nA7,1,2\nB8,3,nan\n");
        assert!(!t.is_numeric(0));
        assert_eq!(t.rows(), 2);
        assert_eq!(t.named("x").unwrap(), [1.0, 3.0]);
        assert_eq!(
            t.named("id").unwrap_err().to_string(),
            "t.csv, line 2, column `id`: `A7` is not a number"
        );
        assert_eq!(
            t.named("y").unwrap_err().to_string(),
            "t.csv, line 3, column `y`: `nan` is not finite"
        );
        assert!(t.column(2, Cells::AllowInvalid).unwrap()[1].is_nan());
        assert_eq!(t.finite_rows(&[1, 2]), [true, false]);
        assert_eq!(
            t.named("z").unwrap_err().to_string(),
            "t.csv: no column `z` (columns: `id`, `x`, `y`)"
        );
    }

    #[test]
    fn excel_files_read_as_written() {
        // Byte-order mark, CRLF, quoted header fields and quoted numbers.
        let d = read("\u{feff}\"x\",\"aq(x, 1)\"\r\n1,\"2.5\"\r\n").unwrap();
        assert_eq!(d.names(), ["x", "aq(x, 1)"]);
        assert_eq!(d.column(1), [2.5]);
        // Lines ending in a lone carriage return.
        let d = read("a,b\r1,2\r3,4\r").unwrap();
        assert_eq!(d.column(1), [2.0, 4.0]);
    }

    #[test]
    fn line_numbers_count_blank_lines() {
        let t = table("a\n1\n\n\n2\n\n3\n\n");
        assert_eq!(t.rows(), 3);
        assert_eq!((t.line_of(0), t.line_of(1), t.line_of(2)), (2, 5, 7));
        let t = table("a\n1\n\nx\n");
        assert_eq!(
            t.named("a").unwrap_err().to_string(),
            "t.csv, line 4, column `a`: `x` is not a number"
        );
    }

    #[test]
    fn long_cells_and_names_are_cut_in_messages() {
        let long = "z".repeat(5000);
        let msg = read(&format!("a\n{long}\n")).unwrap_err().to_string();
        assert!(msg.len() < 120, "{msg}");
        assert!(msg.contains("(5000 bytes)"), "{msg}");
    }

    #[test]
    fn f32_tables_refuse_cells_beyond_their_range() {
        let t: Table<f32> =
            read_table_from("a,b\n1,1e39\n".as_bytes(), Path::new("t.csv")).unwrap();
        assert_eq!(t.named("a").unwrap(), [1.0]);
        let msg = t.named("b").unwrap_err().to_string();
        assert!(
            msg.contains("line 2, column `b`: `1e39` is beyond f32's range"),
            "{msg}"
        );
    }

    #[test]
    fn wide_headers_check_duplicates_in_linear_time() {
        let names: Vec<String> = (0..200_000).map(|i| format!("c{i}")).collect();
        let mut text = names.join(",");
        text.push('\n');
        text.push_str(&vec!["1"; names.len()].join(","));
        text.push('\n');
        let t = table(&text);
        assert_eq!(t.names().len(), 200_000);
        assert_eq!(t.find("c199998").unwrap(), 199_998);
        let data = t.into_dataset().unwrap();
        assert_eq!(data.num_vars(), 200_000);
        let dup = text.replacen("c199999", "c7", 1);
        let msg = read(&dup).unwrap_err().to_string();
        assert!(
            msg.contains("`c7` appears twice (positions 8 and 200000)"),
            "{msg}"
        );
    }

    #[test]
    fn large_files_keep_order_and_line_numbers_across_pieces() {
        // Several parse pieces (256 KB each), CRLF endings, no final newline.
        let rows = 60_000;
        let mut text = String::from("x,y\r\n");
        for r in 0..rows {
            text.push_str(&format!("{r},{}.25\r\n", r * 3));
        }
        text.push_str("7,8");
        let d = read(&text).unwrap();
        assert_eq!(d.rows(), rows + 1);
        assert!(
            (0..rows)
                .all(|r| d.column(0)[r] == r as f64 && d.column(1)[r] == r as f64 * 3.0 + 0.25)
        );
        assert_eq!(d.column(1)[rows], 8.0);
        let broken = text.replacen("45000,135000.25", "45000,oops", 1);
        assert_eq!(
            read(&broken).unwrap_err().to_string(),
            "t.csv, line 45002, column `y`: `oops` is not a number"
        );
        let f32s: Dataset<f32> = read_dataset_from(text.as_bytes(), Path::new("t.csv")).unwrap();
        assert_eq!(f32s.column(1)[2], 6.25);
        // Tiny chunks: lines cut at chunk ends, and lines longer than a chunk.
        for chunk in [7, 100, 4096] {
            let small = read_in_chunks::<f64, _>(text.as_bytes(), Path::new("t.csv"), chunk, &[])
                .unwrap()
                .into_dataset()
                .unwrap();
            assert_eq!(small, d);
            let err = read_in_chunks::<f64, _>(broken.as_bytes(), Path::new("t.csv"), chunk, &[])
                .unwrap()
                .into_dataset();
            assert!(err.unwrap_err().to_string().contains("line 45002"));
        }
    }
}
