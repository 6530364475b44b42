//! Reading the files a user names (plugins, graphs, scenarios, verb models), bounded: only
//! regular files, and never more than a stated size, so that `/dev/zero`, a FIFO or a huge
//! file is refused at once instead of read without end or waited on.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// The largest plugin component read (our largest is under 10 MiB).
pub const MAX_PLUGIN_BYTES: u64 = 256 << 20;

/// The largest text file read whole (a trace of 10^6 steps is about 60 MB).
pub const MAX_TEXT_BYTES: u64 = 1 << 30;

/// The bytes of a regular file of at most `limit` bytes. A device, a pipe or a folder is refused
/// without being opened for reading, and a file that grows past `limit` while read is refused.
pub fn read_bounded(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "not a regular file (a device, a pipe or a folder is not read)",
        ));
    }
    if meta.len() > limit {
        return Err(too_large(meta.len(), limit));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64, limit));
    }
    Ok(bytes)
}

/// The 1-based line and column of byte `at` of a text.
pub fn line_and_column(bytes: &[u8], at: usize) -> (usize, usize) {
    let before = &bytes[..at.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = before.len()
        - before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1)
        + 1;
    (line, column)
}

/// [`read_bounded`] as UTF-8 text; a file that is not names the line and column of the first
/// byte that is not.
pub fn read_text_bounded(path: &Path, limit: u64) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path, limit)?).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let (line, column) = line_and_column(e.as_bytes(), at);
        Error::new(
            ErrorKind::InvalidData,
            format!(
                "line {line}, column {column}: not valid UTF-8 (byte 0x{:02x}); the file must be UTF-8 text",
                e.as_bytes()[at]
            ),
        )
    })
}

fn too_large(size: u64, limit: u64) -> Error {
    Error::new(
        ErrorKind::InvalidInput,
        format!("{size} bytes, more than the {limit} a file of this kind may have"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_folders_and_oversized_files_are_refused_at_once() {
        for path in ["/dev/zero", "/dev/null", "/tmp"] {
            let e = read_bounded(Path::new(path), 1 << 20).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{path}: {e}");
        }
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big");
        std::fs::write(&big, vec![b'x'; 2048]).unwrap();
        let e = read_bounded(&big, 1024).unwrap_err();
        assert!(
            e.to_string().contains("2048 bytes, more than the 1024"),
            "{e}"
        );
        assert_eq!(read_bounded(&big, 4096).unwrap().len(), 2048);
        std::fs::write(&big, b"ok\n\xff").unwrap();
        let e = read_text_bounded(&big, 4096).unwrap_err();
        assert!(e.to_string().contains("line 2, column 1"), "{e}");
    }
}
