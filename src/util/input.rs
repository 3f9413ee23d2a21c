//! Capped input: every file is read through [`Read::take`] and refused
//! beyond its format's limit.

use std::io::Read;
use std::path::Path;

use super::{IoError, MIB};

/// `limit` bytes as text: "16 MiB", "64 bytes".
pub fn size_text(limit: u64) -> String {
    if limit >= MIB && limit.is_multiple_of(MIB) {
        format!("{} MiB", limit / MIB)
    } else {
        format!("{limit} bytes")
    }
}

/// Reads at most `limit` bytes of the file at `path` (a regular file, a
/// FIFO or a device alike, through [`Read::take`]); a file with more is
/// refused without reading further (an [`IoError`] of kind `FileTooLarge`
/// naming the limit and `what` the file is, e.g. "a scenario").
pub fn read_capped(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, IoError> {
    let io = |e: std::io::Error| IoError::new(path, e);
    let f = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    f.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!(
                "larger than {}, the limit for {what}; not read further",
                size_text(limit)
            ),
        )));
    }
    Ok(bytes)
}

/// [`read_capped`] as UTF-8 text.
pub fn read_to_string_capped(path: &Path, limit: u64, what: &str) -> Result<String, IoError> {
    let bytes = read_capped(path, limit, what)?;
    String::from_utf8(bytes).map_err(|e| {
        IoError::new(
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "not UTF-8 text (invalid byte at offset {})",
                    e.utf8_error().valid_up_to()
                ),
            ),
        )
    })
}
