//! Small file helpers shared by every module (layer 0: uses nothing of the
//! crate). Their error is [`IoError`], the path and the operating system's
//! error; every layer's own error type wraps it.
//!
//! - Output ([`write_atomic`], [`output_target`]): `-` is standard output;
//!   an existing character or block device or FIFO is written in place; a
//!   symbolic link is followed and its final target replaced; anything
//!   else is written to a temporary file in the (final) directory and
//!   renamed over the path, so a reader never sees half a file.
//! - Input ([`read_capped`], [`read_to_string_capped`]): every file is read
//!   through [`std::io::Read::take`] and refused once it is larger than its
//!   format's limit, so `/dev/zero` or a huge file ends the read at once.

mod input;
mod output;

use std::path::{Path, PathBuf};

pub use input::{read_capped, read_to_string_capped, size_text};
pub use output::{output_target, write_atomic, OutputTarget};

/// One mebibyte, for the input limits.
pub const MIB: u64 = 1024 * 1024;

/// A file or directory could not be read, written, created or removed.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct IoError {
    /// The file or directory.
    pub path: PathBuf,
    /// What the operating system said.
    #[source]
    pub source: std::io::Error,
}

impl IoError {
    /// The error `source` of an operation on `path`.
    pub fn new(path: &Path, source: std::io::Error) -> IoError {
        IoError {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Whether the read stopped because the file is larger than its limit
    /// ([`read_capped`]).
    pub fn is_too_large(&self) -> bool {
        self.source.kind() == std::io::ErrorKind::FileTooLarge
    }
}

/// Creates `dir` and its missing parents (nothing to do when it exists).
pub fn create_dir_all(dir: &Path) -> Result<(), IoError> {
    std::fs::create_dir_all(dir).map_err(|e| IoError::new(dir, e))
}

/// Removes the file at `path`; a file that is not there is no error.
pub fn remove_file_if_exists(path: &Path) -> Result<(), IoError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(IoError::new(path, e)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests;
