//! Writing results without ever leaving a half-written file behind.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Write `bytes` to `path` atomically: a temporary file beside it, flushed, then renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let temporary = temporary_name(path);
    let result = (|| -> io::Result<()> {
        let mut file = fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&temporary);
    }
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// Write to `path` atomically, or to standard output when there is no path.
pub fn write_or_print(path: Option<&Path>, bytes: &[u8]) -> Result<()> {
    match path {
        Some(path) => write_atomic(path, bytes),
        None => io::stdout()
            .lock()
            .write_all(bytes)
            .context("cannot write to standard output"),
    }
}

fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// A CSV field, quoted when it holds a comma, quote or newline.
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A dataset as CSV text: a header of names, then one line per row.
pub fn dataset_csv<T: gpcal_vm::Real>(data: &gpcal_vm::Dataset<T>) -> String {
    let mut text: String = data
        .names()
        .iter()
        .map(|n| csv_field(n))
        .collect::<Vec<_>>()
        .join(",");
    text.push('\n');
    for row in 0..data.rows() {
        for k in 0..data.num_vars() {
            if k > 0 {
                text.push(',');
            }
            text.push_str(&data.column(k)[row].to_f64().to_string());
        }
        text.push('\n');
    }
    text
}
