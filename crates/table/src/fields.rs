//! The first line of a file and the fields of a line: byte-order marks, the
//! three line-end conventions, and RFC 4180 quoting.

use std::borrow::Cow;
use std::io::BufRead;

/// How the file ends its lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineEnd {
    /// `\n` or `\r\n` (a `\r` before the `\n` is dropped).
    Newline,
    /// A lone `\r` (classic Mac OS, some spreadsheet exports).
    CarriageReturn,
}

/// Longest header accepted: 200,000 columns of 20-character names fit easily.
pub const MAX_HEADER_BYTES: usize = 64 << 20;

/// The header line's bytes (without its line end or a UTF-8 byte-order mark)
/// and the line-end convention it shows; `None` for an empty input. Reads at
/// most `MAX_HEADER_BYTES` (more is `Err(None)`).
pub fn read_header(reader: &mut impl BufRead) -> std::io::Result<Option<(Vec<u8>, LineEnd)>> {
    let mut line = Vec::new();
    let mut end = LineEnd::Newline;
    loop {
        let buffer = match reader.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buffer.is_empty() {
            break;
        }
        match buffer.iter().position(|&b| b == b'\n' || b == b'\r') {
            Some(i) => {
                let stop = buffer[i];
                line.extend_from_slice(&buffer[..i]);
                reader.consume(i + 1);
                if stop == b'\r' {
                    // `\r\n` is a Newline file; a lone `\r` a CarriageReturn one.
                    let next = reader.fill_buf()?;
                    if next.first() == Some(&b'\n') {
                        reader.consume(1);
                    } else {
                        end = LineEnd::CarriageReturn;
                    }
                }
                return Ok(Some((strip_bom(line), end)));
            }
            None => {
                let n = buffer.len();
                line.extend_from_slice(buffer);
                reader.consume(n);
                if line.len() > MAX_HEADER_BYTES {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        HeaderTooLong,
                    ));
                }
            }
        }
    }
    if line.is_empty() {
        Ok(None)
    } else {
        Ok(Some((strip_bom(line), end)))
    }
}

/// The marker error [`read_header`] wraps when the header has no end in sight.
#[derive(Debug)]
pub struct HeaderTooLong;

impl std::fmt::Display for HeaderTooLong {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "header too long")
    }
}

impl std::error::Error for HeaderTooLong {}

fn strip_bom(mut line: Vec<u8>) -> Vec<u8> {
    if line.starts_with(b"\xEF\xBB\xBF") {
        line.drain(..3);
    }
    line
}

/// The fields of one line (without its line end), trimmed of surrounding
/// spaces; a field in double quotes may hold commas and `""` for a quote.
/// `Err(())` when a quote is opened and not closed.
pub fn split_fields(line: &str) -> Result<Vec<Cow<'_, str>>, ()> {
    if !line.contains('"') {
        return Ok(line.split(',').map(|f| Cow::Borrowed(f.trim())).collect());
    }
    let mut fields = Vec::new();
    let mut rest = line;
    loop {
        let trimmed = rest.trim_start();
        if let Some(quoted) = trimmed.strip_prefix('"') {
            let mut value = String::new();
            let mut chars = quoted.char_indices();
            let after = loop {
                match chars.next() {
                    None => return Err(()),
                    Some((i, '"')) => {
                        if quoted[i + 1..].starts_with('"') {
                            value.push('"');
                            chars.next();
                        } else {
                            break &quoted[i + 1..];
                        }
                    }
                    Some((_, c)) => value.push(c),
                }
            };
            // Text between the closing quote and the comma is kept, as spreadsheets do.
            let (tail, next) = match after.find(',') {
                Some(i) => (&after[..i], Some(&after[i + 1..])),
                None => (after, None),
            };
            value.push_str(tail.trim_end());
            fields.push(Cow::Owned(value));
            match next {
                Some(next) => rest = next,
                None => return Ok(fields),
            }
        } else {
            match rest.find(',') {
                Some(i) => {
                    fields.push(Cow::Borrowed(rest[..i].trim()));
                    rest = &rest[i + 1..];
                }
                None => {
                    fields.push(Cow::Borrowed(rest.trim()));
                    return Ok(fields);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(text: &[u8]) -> Option<(String, LineEnd)> {
        read_header(&mut &text[..])
            .unwrap()
            .map(|(l, e)| (String::from_utf8(l).unwrap(), e))
    }

    #[test]
    fn headers_end_at_any_line_end_and_lose_their_byte_order_mark() {
        assert_eq!(
            header(b"a,b\n1,2\n"),
            Some(("a,b".into(), LineEnd::Newline))
        );
        assert_eq!(
            header(b"a,b\r\n1,2\r\n"),
            Some(("a,b".into(), LineEnd::Newline))
        );
        assert_eq!(
            header(b"a,b\r1,2\r"),
            Some(("a,b".into(), LineEnd::CarriageReturn))
        );
        assert_eq!(
            header(b"\xEF\xBB\xBFx,y\n"),
            Some(("x,y".into(), LineEnd::Newline))
        );
        assert_eq!(header(b"x"), Some(("x".into(), LineEnd::Newline)));
        assert_eq!(header(b""), None);
    }

    #[test]
    fn quoted_fields_hold_commas_and_quotes() {
        let f = |line: &str| {
            split_fields(line).map(|v| v.into_iter().map(|c| c.into_owned()).collect::<Vec<_>>())
        };
        assert_eq!(f("a, b ,c").unwrap(), ["a", "b", "c"]);
        assert_eq!(f(r#""aq(x, 1)",y"#).unwrap(), ["aq(x, 1)", "y"]);
        assert_eq!(f(r#" "say ""hi""" , "" "#).unwrap(), [r#"say "hi""#, ""]);
        assert_eq!(f(r#"x,"1.5""#).unwrap(), ["x", "1.5"]);
        assert!(f(r#"x,"open"#).is_err());
    }
}
