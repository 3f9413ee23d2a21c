//! The track CSV of `fly` ([`TrackFile`]): checked before any link traffic
//! (its directory must take a new file), and created — header and first
//! sample at once — only when the first position sample arrives. An upload
//! that fails, an arming the vehicle refuses or a flight that never reports
//! a position leaves no 0-byte or header-only file behind, and an existing
//! file of that name untouched (issue 18). From the first sample on, rows
//! are written as they arrive, so an interrupted flight keeps its track.
//!
//! The path is resolved as every output is ([`crate::util::output_target`]):
//! a symbolic link's target is the file, a FIFO or device is opened at the
//! first sample and written in place; `-` is refused (the report goes to
//! standard output).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::app::error::AppError;
use crate::flight::TrackSample;
use crate::util::{output_target, IoError, OutputTarget};

/// The header of the track CSV (`shared/spec/cli.md`).
pub const TRACK_HEADER: [&str; 8] = [
    "time_s",
    "lat",
    "lon",
    "alt_m",
    "x_m",
    "y_m",
    "speed_mps",
    "item",
];

/// Where the rows go.
enum State {
    /// A regular file (or none yet) at `target`: the rows start in `tmp`,
    /// a temporary file in the target's directory, renamed over the target
    /// at the first sample.
    Pending {
        tmp: tempfile::NamedTempFile,
        target: PathBuf,
    },
    /// A FIFO or a device, opened at the first sample.
    Device(PathBuf),
    /// The track file, header written.
    Open(Box<csv::Writer<Box<dyn Write>>>),
}

/// The track CSV of one flight (see the module documentation).
pub struct TrackFile {
    path: PathBuf,
    state: State,
}

impl TrackFile {
    /// Checks `path` before the flight: `-` is refused, a directory that
    /// takes no new file is an I/O error (exit 2). Creates nothing visible.
    pub fn prepare(path: &Path) -> Result<TrackFile, AppError> {
        let state =
            match output_target(path)? {
                OutputTarget::Stdout => return Err(AppError::bad_input(
                    "--track -: the track needs a file (the flight report goes to standard output)",
                )),
                OutputTarget::InPlace(p) => State::Device(p),
                OutputTarget::Replace(target) => {
                    let dir = match target.parent() {
                        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                        _ => PathBuf::from("."),
                    };
                    let mut b = tempfile::Builder::new();
                    b.prefix(".track-");
                    #[cfg(unix)]
                    {
                        use std::os::unix::fs::PermissionsExt;
                        b.permissions(std::fs::Permissions::from_mode(0o644));
                    }
                    let tmp = b.tempfile_in(&dir).map_err(|e| IoError::new(path, e))?;
                    State::Pending { tmp, target }
                }
            };
        Ok(TrackFile {
            path: path.to_path_buf(),
            state,
        })
    }

    fn io(&self, e: impl Into<std::io::Error>) -> AppError {
        IoError::new(&self.path, e.into()).into()
    }

    /// Whether the file exists (the first sample was written).
    pub fn is_written(&self) -> bool {
        matches!(self.state, State::Open(_))
    }

    /// Appends a sample; the first one creates the file with its header.
    pub fn write(&mut self, s: &TrackSample) -> Result<(), AppError> {
        if let State::Open(w) = &mut self.state {
            return w
                .serialize(s)
                .map_err(|e| IoError::new(&self.path, e.into()).into());
        }
        let pending = std::mem::replace(&mut self.state, State::Device(PathBuf::new()));
        let mut w = match pending {
            State::Pending { tmp, target } => {
                let file = tmp.as_file().try_clone().map_err(|e| self.io(e))?;
                let mut w = csv_writer(Box::new(file));
                w.write_record(TRACK_HEADER).map_err(|e| self.io(e))?;
                w.serialize(s).map_err(|e| self.io(e))?;
                w.flush().map_err(|e| self.io(e))?;
                // The rows are in the file; now it gets its name.
                tmp.persist(&target).map_err(|e| self.io(e.error))?;
                w
            }
            State::Device(p) => {
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&p)
                    .map_err(|e| self.io(e))?;
                let mut w = csv_writer(Box::new(f));
                w.write_record(TRACK_HEADER).map_err(|e| self.io(e))?;
                w.serialize(s).map_err(|e| self.io(e))?;
                w
            }
            State::Open(_) => unreachable!("handled above"),
        };
        w.flush().map_err(|e| self.io(e))?;
        self.state = State::Open(Box::new(w));
        Ok(())
    }

    /// Flushes the rows written so far (nothing to do before the first).
    pub fn flush(&mut self) -> Result<(), AppError> {
        match &mut self.state {
            State::Open(w) => w.flush().map_err(|e| IoError::new(&self.path, e).into()),
            _ => Ok(()),
        }
    }
}

fn csv_writer(out: Box<dyn Write>) -> csv::Writer<Box<dyn Write>> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64) -> TrackSample {
        TrackSample {
            time_s: t,
            lat: 49.573,
            lon: 11.027,
            alt_m: 40.0,
            x_m: 1.0,
            y_m: 2.0,
            speed_mps: 3.0,
            item: 4,
        }
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn nothing_is_left_without_a_sample_and_an_old_track_stays() {
        let dir = tempfile::tempdir().unwrap();
        let track = dir.path().join("track.csv");
        // No sample (the upload failed): no file, no temporary file.
        drop(TrackFile::prepare(&track).unwrap());
        assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
        // An old track of that name is not touched by a flight without samples.
        std::fs::write(&track, "old\n").unwrap();
        drop(TrackFile::prepare(&track).unwrap());
        assert_eq!(std::fs::read_to_string(&track).unwrap(), "old\n");
        assert_eq!(names(dir.path()), ["track.csv"]);
    }

    #[test]
    fn the_first_sample_creates_the_file_with_its_header() {
        let dir = tempfile::tempdir().unwrap();
        let track = dir.path().join("track.csv");
        let mut t = TrackFile::prepare(&track).unwrap();
        assert!(!t.is_written() && !track.exists());
        t.write(&sample(0.0)).unwrap();
        assert!(t.is_written());
        // Visible at once with the header and the first row.
        let text = std::fs::read_to_string(&track).unwrap();
        assert_eq!(
            text,
            "time_s,lat,lon,alt_m,x_m,y_m,speed_mps,item\n0.0,49.573,11.027,40.0,1.0,2.0,3.0,4\n"
        );
        t.write(&sample(0.1)).unwrap();
        t.flush().unwrap();
        drop(t);
        let text = std::fs::read_to_string(&track).unwrap();
        assert_eq!(text.lines().count(), 3, "{text}");
        assert_eq!(names(dir.path()), ["track.csv"]);
    }

    #[test]
    fn dash_and_a_missing_directory_are_refused_before_the_flight() {
        assert_eq!(
            TrackFile::prepare(Path::new("-"))
                .err()
                .unwrap()
                .exit_code(),
            2
        );
        let dir = tempfile::tempdir().unwrap();
        let e = TrackFile::prepare(&dir.path().join("no/such/dir/track.csv"))
            .err()
            .unwrap();
        assert_eq!(e.exit_code(), 2);
    }
}
