//! Writing CSV that gpcal's reader (and a spreadsheet) reads back unchanged.

/// A CSV field, quoted when it holds a comma, quote, line end or surrounding
/// spaces (which the reader would otherwise trim), or starts with a byte-order
/// mark (which the reader would take for the file's).
pub fn csv_field(text: &str) -> String {
    let needs_quotes = text.contains([',', '"', '\n', '\r'])
        || text.starts_with(char::is_whitespace)
        || text.ends_with(char::is_whitespace)
        || text.starts_with('\u{feff}');
    if needs_quotes {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A header line of names (quoted where needed), without the line end.
pub fn header_line<S: AsRef<str>>(names: &[S]) -> String {
    names
        .iter()
        .map(|n| csv_field(n.as_ref()))
        .collect::<Vec<_>>()
        .join(",")
}

/// One line of numbers in the shortest text that reads back to the same bits.
pub fn number_line(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// A dataset as CSV text: a header of names, then one line per row.
pub fn dataset_csv<T: gpcal_vm::Real>(data: &gpcal_vm::Dataset<T>) -> String {
    use std::fmt::Write as _;
    let mut text = header_line(data.names());
    text.push('\n');
    for row in 0..data.rows() {
        for k in 0..data.num_vars() {
            if k > 0 {
                text.push(',');
            }
            write!(text, "{}", data.column(k)[row].to_f64()).expect("writing to a String");
        }
        text.push('\n');
    }
    text
}
