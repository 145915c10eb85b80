//! Reading whole files with a bound, so a device that never ends
//! (`/dev/zero`, `/dev/urandom`) or a file far beyond what it should be is an
//! error instead of memory without end.

use std::io::Read;
use std::path::Path;

/// At most `limit` bytes of `path`: an error naming the limit when there are more.
pub fn read_bytes(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "it is a directory",
        ));
    }
    let too_large = || {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {limit} bytes, more than such a file holds"),
        )
    };
    if meta.is_file() && meta.len() > limit {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

/// [`read_bytes`] as UTF-8 text (a leading byte-order mark dropped).
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    let bytes = read_bytes(path, limit)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_devices_and_large_files_are_refused() {
        let e = read_bytes(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("larger than 1048576 bytes"), "{e}");
        let dir = std::env::temp_dir().join(format!("gpcal-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("f.txt");
        std::fs::write(&file, "\u{feff}hello").unwrap();
        assert_eq!(read_text(&file, 100).unwrap(), "hello");
        assert!(read_text(&file, 3).is_err());
        std::fs::write(&file, b"\xff\xfe").unwrap();
        assert!(
            read_text(&file, 100)
                .unwrap_err()
                .to_string()
                .contains("not UTF-8")
        );
        assert!(
            read_bytes(&dir, 100)
                .unwrap_err()
                .to_string()
                .contains("directory")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
