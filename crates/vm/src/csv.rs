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
    read_in_chunks(reader, path, allow_non_finite, CHUNK_BYTES)
}

fn read_in_chunks<T: Real, R: Read>(
    reader: R,
    path: &Path,
    allow_non_finite: bool,
    chunk_bytes: usize,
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
    let context = Context {
        path,
        names: &names,
        allow_non_finite,
    };
    // Whole lines are taken a chunk at a time and parsed in parallel pieces;
    // memory is the columns plus one chunk, and the pieces join in file order.
    let mut buffer: Vec<u8> = Vec::with_capacity(chunk_bytes);
    let mut lines_before = 1; // the header
    loop {
        let filled = buffer.len();
        buffer.resize(filled + chunk_bytes, 0);
        let got = read_fully(&mut reader, &mut buffer[filled..]).map_err(io_error)?;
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
        lines_before += parse_chunk(&buffer[..complete], lines_before, &context, &mut columns)?;
        buffer.drain(..complete);
        if at_end {
            break;
        }
    }
    // Growth left up to half of each column's capacity unused: give it back.
    for column in &mut columns {
        column.shrink_to_fit();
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

/// Bytes read per chunk, and the size of the pieces a chunk is parsed in.
const CHUNK_BYTES: usize = 8 << 20;
const PIECE_BYTES: usize = 256 << 10;

/// What every piece needs to parse and to name its errors.
struct Context<'a> {
    path: &'a Path,
    names: &'a [String],
    allow_non_finite: bool,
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
    columns: &mut [Vec<T>],
) -> Result<usize, CsvError> {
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
    // Pieces count their own lines; an error's line number is fixed up from the
    // counts of the pieces before it, so nothing scans the chunk serially.
    let parsed: Vec<Result<Piece<T>, CsvError>> = pieces
        .par_iter()
        .map(|piece| parse_piece(piece, context))
        .collect();
    let mut lines = lines_before;
    for part in parsed {
        let (values, count) = part.map_err(|e| e.after_lines(lines))?;
        for (column, values) in columns.iter_mut().zip(values) {
            column.extend_from_slice(&values);
        }
        lines += count;
    }
    Ok(lines - lines_before)
}

impl CsvError {
    /// The same error with its line number moved down by `lines`.
    fn after_lines(mut self, lines: usize) -> Self {
        match &mut self {
            CsvError::FieldCount { line, .. }
            | CsvError::NotANumber { line, .. }
            | CsvError::NotFinite { line, .. } => *line += lines,
            _ => {}
        }
        self
    }
}

/// A parsed piece: values per column, and how many lines it held.
type Piece<T> = (Vec<Vec<T>>, usize);

/// One piece of whole lines: its values per column and its line count. Line
/// numbers in errors count from 1 within the piece.
///
/// One pass over the bytes finds the cells (`,` and `\n` are ASCII, so every
/// cut is a character boundary) and most numbers take [`parse_number`]'s fast path.
fn parse_piece<T: Real>(piece: &[u8], context: &Context) -> Result<Piece<T>, CsvError> {
    // One UTF-8 check per piece; invalid bytes become U+FFFD, so the cell
    // holding them fails to parse and is named in the error.
    let text = match std::str::from_utf8(piece) {
        Ok(text) => std::borrow::Cow::Borrowed(text),
        Err(_) => String::from_utf8_lossy(piece),
    };
    let width = context.names.len();
    let mut columns: Vec<Vec<T>> = (0..width)
        .map(|_| Vec::with_capacity(piece.len() / (4 * width) + 1))
        .collect();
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
            continue;
        }
        let mut found = 0;
        for (k, cell) in line.as_bytes().split(|&b| b == b',').enumerate() {
            found += 1;
            if k >= width {
                continue;
            }
            let cell = cell.trim_ascii();
            let shown = || String::from_utf8_lossy(cell).into_owned();
            let value = parse_number(cell).ok_or_else(|| CsvError::NotANumber {
                path: context.path.to_owned(),
                line: count,
                column: context.names[k].clone(),
                cell: shown(),
            })?;
            if !value.is_finite() && !context.allow_non_finite {
                return Err(CsvError::NotFinite {
                    path: context.path.to_owned(),
                    line: count,
                    column: context.names[k].clone(),
                    cell: shown(),
                });
            }
            columns[k].push(T::from_f64(value));
        }
        if found != width {
            return Err(CsvError::FieldCount {
                path: context.path.to_owned(),
                line: count,
                found,
                expected: width,
            });
        }
    }
    Ok((columns, count))
}

/// Parse a decimal number, correctly rounded (the same bits as `str::parse`).
///
/// Fast path (Clinger): up to 19 significant digits with a value below 2^53 and
/// a decimal exponent within +-22 are exact as f64, so one multiplication or
/// division by an exact power of ten rounds correctly. Everything else (more
/// digits, large exponents, `inf`, `NaN`, malformed text) goes to std.
fn parse_number(cell: &[u8]) -> Option<f64> {
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    // Cells are cut at ASCII commas of valid UTF-8, so they are valid UTF-8 too.
    let slow = || std::str::from_utf8(cell).ok()?.parse().ok();
    let (negative, digits) = match cell.first() {
        Some(b'-') => (true, &cell[1..]),
        Some(b'+') => (false, &cell[1..]),
        _ => (false, cell),
    };
    let mut mantissa: u64 = 0;
    let mut significant = 0;
    let mut exponent: i64 = 0;
    let mut i = 0;
    let mut seen_digit = false;
    while i < digits.len() && digits[i].is_ascii_digit() {
        mantissa = mantissa
            .wrapping_mul(10)
            .wrapping_add(u64::from(digits[i] - b'0'));
        significant += usize::from(mantissa != 0);
        seen_digit = true;
        i += 1;
    }
    if i < digits.len() && digits[i] == b'.' {
        i += 1;
        while i < digits.len() && digits[i].is_ascii_digit() {
            mantissa = mantissa
                .wrapping_mul(10)
                .wrapping_add(u64::from(digits[i] - b'0'));
            significant += usize::from(mantissa != 0);
            exponent -= 1;
            seen_digit = true;
            i += 1;
        }
    }
    if i < digits.len() && (digits[i] == b'e' || digits[i] == b'E') {
        i += 1;
        let (sign, start) = match digits.get(i) {
            Some(b'-') => (-1, i + 1),
            Some(b'+') => (1, i + 1),
            _ => (1, i),
        };
        let mut e: i64 = 0;
        let mut j = start;
        while j < digits.len() && digits[j].is_ascii_digit() && e < 100_000 {
            e = e * 10 + i64::from(digits[j] - b'0');
            j += 1;
        }
        if j == start {
            return slow();
        }
        exponent += sign * e;
        i = j;
    }
    if !seen_digit
        || i != digits.len()
        || significant > 19
        || mantissa >= 1 << 53
        || exponent.abs() > 22
    {
        return slow();
    }
    let magnitude = mantissa as f64;
    let value = if exponent >= 0 {
        magnitude * POW10[exponent as usize]
    } else {
        magnitude / POW10[(-exponent) as usize]
    };
    Some(if negative { -value } else { value })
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
        let f32s: Dataset<f32> = read_csv_from(text.as_bytes(), Path::new("t.csv")).unwrap();
        assert_eq!(f32s.column(1)[2], 6.25);
        // Tiny chunks: lines cut at chunk ends, and lines longer than a chunk.
        for chunk in [7, 100, 4096] {
            let small: Dataset<f64> =
                read_in_chunks(text.as_bytes(), Path::new("t.csv"), false, chunk).unwrap();
            assert_eq!(small, d);
            let err = read_in_chunks::<f64, _>(broken.as_bytes(), Path::new("t.csv"), false, chunk);
            assert!(err.unwrap_err().to_string().contains("line 45002"));
        }
    }

    #[test]
    fn fast_number_parsing_matches_std_bit_for_bit() {
        let mut cases: Vec<String> = [
            "0",
            "-0",
            "+1",
            "1.",
            ".5",
            "-.5",
            "1e5",
            "1E-5",
            "2.5e+3",
            "123456789012345678",
            "9007199254740993",
            "1e22",
            "1e23",
            "4.9e-324",
            "1.7976931348623157e308",
            "0.1",
            "-3.0000001",
            "1e",
            "e5",
            ".",
            "-",
            "",
            "1.2.3",
            "1e5x",
            "inf",
            "-infinity",
            "NaN",
            "00012.50",
            "1_000",
            "0x10",
            "12345678901234567890123",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = (x % 17) as usize + 1;
            let mantissa = x >> 11;
            let point = (x >> 5) as usize % (digits + 1);
            let mut text: String = format!("{mantissa:019}")[..digits].to_string();
            text.insert(point, '.');
            if x.is_multiple_of(3) {
                text = format!("-{text}e{}", (x >> 40) as i64 % 30 - 15);
            }
            cases.push(text);
        }
        for case in &cases {
            let want: Option<f64> = case.parse().ok();
            let got = parse_number(case.as_bytes());
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "`{case}`");
        }
    }
}
