//! Small file helpers shared by every module (layer 0: uses nothing of the
//! crate). Their error is [`IoError`], the path and the operating system's
//! error; every layer's own error type wraps it.

use std::io::Write;
use std::path::{Path, PathBuf};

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
}

/// Writes `bytes` to `path` through a temporary file in the same directory and
/// a rename, so a reader never sees a half-written file and a failure leaves
/// nothing behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let io = |e: std::io::Error| IoError::new(path, e);
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // A new file's usual mode, rw-r--r-- less the umask (tempfile's default
    // is 0600, which would hide plans and exports from other users' tools).
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = builder.tempfile_in(&dir).map_err(io)?;
    tmp.write_all(bytes).map_err(io)?;
    tmp.flush().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// Reads a whole file as UTF-8 text.
pub fn read_to_string(path: &Path) -> Result<String, IoError> {
    std::fs::read_to_string(path).map_err(|e| IoError::new(path, e))
}

/// Reads a whole file as bytes.
pub fn read(path: &Path) -> Result<Vec<u8>, IoError> {
    std::fs::read(path).map_err(|e| IoError::new(path, e))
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
mod tests {
    use super::*;

    #[test]
    #[cfg(unix)]
    fn written_files_are_readable_by_others_unless_the_umask_says_no() {
        // Mode 0644 at creation, less the process umask: with umask 022,
        // 0666 & !022 = 0644 for a plain file and 0644 for ours.
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("x.json");
        write_atomic(&f, b"{}").unwrap();
        let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
        // What the umask leaves of 0666 for a plainly created file.
        let plain = dir.path().join("plain");
        std::fs::File::create(&plain).unwrap();
        let umasked = std::fs::metadata(&plain).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, umasked & 0o644, "{mode:o} vs {umasked:o}");
        assert_eq!(std::fs::read(&f).unwrap(), b"{}");
    }

    #[test]
    fn io_errors_name_the_path_and_keep_the_cause() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.json");
        let e = read_to_string(&missing).unwrap_err();
        assert_eq!(e.path, missing);
        assert_eq!(e.source.kind(), std::io::ErrorKind::NotFound);
        assert_eq!(
            e.to_string(),
            format!("{}: {}", missing.display(), e.source)
        );
        assert!(std::error::Error::source(&e).is_some());
        // Removing what is not there is fine.
        assert!(remove_file_if_exists(&missing).is_ok());
    }
}
