//! Output paths: standard output, devices and FIFOs in place, symbolic
//! links followed, regular files replaced atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::IoError;

/// Where [`write_atomic`] writes an output path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputTarget {
    /// `-`: standard output.
    Stdout,
    /// An existing character or block device or FIFO (the path itself, or
    /// the final target of a symbolic link): opened for writing and written
    /// in place, never replaced.
    InPlace(PathBuf),
    /// A regular file (or none yet) at this path, the final target of a
    /// symbolic link when the path was one: written to a temporary file in
    /// its directory and renamed over it.
    Replace(PathBuf),
}

/// Longest chain of symbolic links [`output_target`] follows (Linux's own
/// limit, `MAXSYMLINKS`).
const MAX_LINKS: usize = 40;

/// Where an output `path` leads (see [`OutputTarget`]). A symbolic link is
/// resolved to its final target, which need not exist yet (its directory
/// must). A directory or a socket is an error.
pub fn output_target(path: &Path) -> Result<OutputTarget, IoError> {
    if path.as_os_str() == "-" {
        return Ok(OutputTarget::Stdout);
    }
    let mut p = path.to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(OutputTarget::Replace(p));
            }
            Err(e) => return Err(IoError::new(path, e)),
        };
        let ft = meta.file_type();
        if ft.is_symlink() {
            let link = std::fs::read_link(&p).map_err(|e| IoError::new(path, e))?;
            p = match p.parent() {
                Some(dir) if link.is_relative() => dir.join(link),
                _ => link,
            };
            continue;
        }
        if ft.is_dir() {
            return Err(IoError::new(
                path,
                std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"),
            ));
        }
        if is_special(&ft) {
            return Ok(OutputTarget::InPlace(p));
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if ft.is_socket() {
                return Err(IoError::new(
                    path,
                    std::io::Error::new(std::io::ErrorKind::InvalidInput, "is a socket"),
                ));
            }
        }
        return Ok(OutputTarget::Replace(p));
    }
    Err(IoError::new(
        path,
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("more than {MAX_LINKS} symbolic links in a chain"),
        ),
    ))
}

/// A character or block device or a FIFO.
#[cfg(unix)]
fn is_special(ft: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    ft.is_char_device() || ft.is_block_device() || ft.is_fifo()
}

#[cfg(not(unix))]
fn is_special(_: &std::fs::FileType) -> bool {
    false
}

/// Writes `bytes` to `path` ([`output_target`]): to standard output for
/// `-`, in place into a device or FIFO, and otherwise through a temporary
/// file in the (link target's) directory and a rename, so a reader never
/// sees a half-written file and a failure leaves nothing behind. A replaced
/// file keeps its permissions; a new one gets rw-r--r-- less the umask.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let io = |e: std::io::Error| IoError::new(path, e);
    let target = match output_target(path)? {
        OutputTarget::Stdout => {
            let mut out = std::io::stdout().lock();
            return out.write_all(bytes).and_then(|()| out.flush()).map_err(io);
        }
        OutputTarget::InPlace(p) => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&p)
                .map_err(io)?;
            return f.write_all(bytes).and_then(|()| f.flush()).map_err(io);
        }
        OutputTarget::Replace(p) => p,
    };
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        // A new file's usual mode, rw-r--r-- less the umask (tempfile's
        // default is 0600, which would hide plans and exports from other
        // users' tools); a replaced file keeps its own.
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&target).map_or(0o644, |m| m.permissions().mode() & 0o7777);
        builder.permissions(std::fs::Permissions::from_mode(mode));
    }
    let mut tmp = builder.tempfile_in(&dir).map_err(io)?;
    tmp.write_all(bytes).map_err(io)?;
    tmp.flush().map_err(io)?;
    tmp.persist(&target).map_err(|e| io(e.error))?;
    Ok(())
}
