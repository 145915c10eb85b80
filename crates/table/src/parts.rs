//! A share of a CSV file's rows, for processes that each read only theirs
//! (the ranks of a data-parallel run): the file's body cut into byte ranges
//! at line starts, each range's lines counted so every process names its
//! lines as the whole file would, then read like the whole file.
//!
//! ```
//! use gpcal_table::parts::{read_table_part, table_part};
//!
//! let dir = std::env::temp_dir().join(format!("gpcal-parts-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("t.csv");
//! std::fs::write(&path, "x,y\n1,2\n3,4\n5,6\n").unwrap();
//! let (first, second) = (table_part(&path, 0, 2).unwrap(), table_part(&path, 1, 2).unwrap());
//! let a = read_table_part::<f64>(&path, &first, 1, &[]).unwrap();
//! let b = read_table_part::<f64>(&path, &second, 1 + first.lines, &[]).unwrap();
//! assert_eq!(a.rows() + b.rows(), 3);
//! assert_eq!(b.line_of(b.rows() - 1), 4);
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use gpcal_vm::Real;

use crate::error::TableError;
use crate::fields::LineEnd;
use crate::read::{CHUNK_BYTES, CarriageReturns, Table, header_of, io_error, read_body};

/// One share of a file's body: bytes `start..end` (whole lines) and how many
/// lines they hold.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TablePart {
    pub start: u64,
    pub end: u64,
    /// Line ends in the range (and one more for a last line without one).
    pub lines: usize,
    line_end: LineEnd,
}

fn open(path: &Path) -> Result<File, TableError> {
    let io = |reason| TableError::Io {
        path: path.to_owned(),
        reason,
    };
    let file = File::open(path).map_err(io)?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "it is a directory",
        )));
    }
    Ok(file)
}

/// Counts the bytes read through it: where the header ends.
struct Counting<R> {
    inner: R,
    read: u64,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buffer: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buffer)?;
        self.read += n as u64;
        Ok(n)
    }
}

/// Share `part` of `parts` of the body of the CSV file at `path`: the body
/// (after the header) cut into `parts` nearly equal byte ranges, each moved
/// to the next line start, so every line is in exactly one share. Shares
/// may be empty (more parts than lines).
pub fn table_part(path: &Path, part: usize, parts: usize) -> Result<TablePart, TableError> {
    assert!(part < parts, "part {part} of {parts}");
    let file = open(path)?;
    let size = file
        .metadata()
        .map_err(|reason| TableError::Io {
            path: path.to_owned(),
            reason,
        })?
        .len();
    let mut reader = BufReader::new(Counting {
        inner: file,
        read: 0,
    });
    let (_, line_end) = header_of(&mut reader, path)?;
    let body = reader.get_ref().read - reader.buffer().len() as u64;
    let mut file = reader.into_inner().inner;
    let terminator = match line_end {
        LineEnd::Newline => b'\n',
        LineEnd::CarriageReturn => b'\r',
    };
    let nominal = |k: usize| body + ((size - body) as u128 * k as u128 / parts as u128) as u64;
    let mut line_start = |at: u64| -> Result<u64, TableError> {
        if at <= body || at >= size {
            return Ok(at.clamp(body, size));
        }
        // The line holding byte `at - 1` ends this share.
        next_line_start(&mut file, at - 1, terminator, size).map_err(|e| io_error(e, path))
    };
    let start = line_start(nominal(part))?;
    let end = line_start(nominal(part + 1))?.max(start);
    let lines = count_lines(&mut file, start, end, terminator, end == size)
        .map_err(|e| io_error(e, path))?;
    Ok(TablePart {
        start,
        end,
        lines,
        line_end,
    })
}

/// The offset just after the first `terminator` at or after `from` (or the file's end).
fn next_line_start(file: &mut File, from: u64, terminator: u8, size: u64) -> std::io::Result<u64> {
    file.seek(SeekFrom::Start(from))?;
    let mut buffer = vec![0u8; 64 << 10];
    let mut at = from;
    while at < size {
        let n = file.read(&mut buffer)?;
        if n == 0 {
            break;
        }
        if let Some(i) = buffer[..n].iter().position(|&b| b == terminator) {
            return Ok(at + i as u64 + 1);
        }
        at += n as u64;
    }
    Ok(size)
}

/// Lines in bytes `start..end`: their terminators, and one more for a last
/// line without one at the file's end.
fn count_lines(
    file: &mut File,
    start: u64,
    end: u64,
    terminator: u8,
    at_file_end: bool,
) -> std::io::Result<usize> {
    file.seek(SeekFrom::Start(start))?;
    let mut reader = file.take(end - start);
    let mut buffer = vec![0u8; CHUNK_BYTES];
    let (mut lines, mut last) = (0, None);
    loop {
        let n = reader.read(&mut buffer)?;
        if n == 0 {
            break;
        }
        lines += buffer[..n].iter().filter(|&&b| b == terminator).count();
        last = Some(buffer[n - 1]);
    }
    if at_file_end && last.is_some_and(|b| b != terminator) {
        lines += 1;
    }
    Ok(lines)
}

/// The rows of `part` of the file at `path`, as a table of the file's
/// columns whose lines are numbered as in the whole file: `lines_before` is
/// the header's line plus every earlier part's [`TablePart::lines`]. A part
/// without rows is an empty table; `text` as for
/// [`crate::read_table_keeping_text`].
pub fn read_table_part<T: Real>(
    path: &Path,
    part: &TablePart,
    lines_before: usize,
    text: &[&str],
) -> Result<Table<T>, TableError> {
    let mut reader = BufReader::new(open(path)?);
    let (names, _) = header_of(&mut reader, path)?;
    let mut file = reader.into_inner();
    file.seek(SeekFrom::Start(part.start))
        .map_err(|e| io_error(e, path))?;
    let range = file.take(part.end - part.start);
    let body: Box<dyn Read> = match part.line_end {
        LineEnd::Newline => Box::new(range),
        LineEnd::CarriageReturn => Box::new(CarriageReturns(range)),
    };
    read_body(body, path, names, CHUNK_BYTES, text, lines_before)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read::read_table;

    fn file(name: &str, text: &[u8]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("gpcal-parts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    /// Every cut of a file into parts gives its rows once each, in order,
    /// with the whole file's line numbers: line ends of all three kinds, a
    /// byte-order mark, blank lines, no final line end, more parts than lines.
    #[test]
    fn parts_hold_every_row_once_with_the_files_line_numbers() {
        let mut body = String::from("\u{feff}a,b\n");
        for i in 0..200 {
            body += &format!("{i},{}\n", i * 3);
            if i % 37 == 5 {
                body += "\n";
            }
        }
        body += "200,600";
        let texts = [
            body.clone(),
            body.replace('\n', "\r\n"),
            body.replace('\n', "\r"),
        ];
        for (kind, text) in texts.iter().enumerate() {
            let path = file(&format!("t{kind}.csv"), text.as_bytes());
            let whole = read_table::<f64>(&path).unwrap();
            for parts in [1, 2, 3, 7, 300] {
                let mut lines_before = 1;
                let (mut a, mut b, mut lines) = (Vec::new(), Vec::new(), Vec::new());
                for k in 0..parts {
                    let part = table_part(&path, k, parts).unwrap();
                    let table = read_table_part::<f64>(&path, &part, lines_before, &[]).unwrap();
                    a.extend_from_slice(table.named("a").unwrap());
                    b.extend_from_slice(table.named("b").unwrap());
                    lines.extend((0..table.rows()).map(|r| table.line_of(r)));
                    lines_before += part.lines;
                }
                assert_eq!(a, whole.named("a").unwrap(), "kind {kind}, {parts} parts");
                assert_eq!(b, whole.named("b").unwrap(), "kind {kind}, {parts} parts");
                let expected: Vec<usize> = (0..whole.rows()).map(|r| whole.line_of(r)).collect();
                assert_eq!(lines, expected, "kind {kind}, {parts} parts");
            }
        }
    }

    /// A bad cell is named by its line in the whole file, from whichever part holds it.
    #[test]
    fn a_bad_cell_names_its_line_in_the_file() {
        let mut text = String::from("x,y\n");
        for i in 0..100 {
            text += &if i == 70 {
                "7,oops\n".to_string()
            } else {
                format!("{i},{i}\n")
            };
        }
        let path = file("bad.csv", text.as_bytes());
        let whole = read_table::<f64>(&path)
            .unwrap()
            .named("y")
            .unwrap_err()
            .to_string();
        let mut lines_before = 1;
        let mut errors = Vec::new();
        for k in 0..3 {
            let part = table_part(&path, k, 3).unwrap();
            let table = read_table_part::<f64>(&path, &part, lines_before, &[]).unwrap();
            if let Err(e) = table.named("y") {
                errors.push(e.to_string());
            }
            lines_before += part.lines;
        }
        assert_eq!(errors.len(), 1);
        assert_eq!(errors[0], whole);
        assert!(whole.contains("line 72"), "{whole}");
    }
}
