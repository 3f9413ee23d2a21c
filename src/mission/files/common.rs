//! What every mission file reader and writer shares: atomic writes, reads,
//! the bad-file error, and the home item the files list.

use std::path::Path;

use crate::mission::error::MissionError;
use crate::mission::geodesy::deg_to_e7;
use crate::mission::item::MissionItem;
use crate::scenario::Origin;

/// The mission error for a failed library call on `path`: its I/O error
/// kept as [`MissionError::Io`], anything else as a bad file. The one place
/// that reads the core error's fields.
pub(crate) fn core_error(path: &Path, e: crate::error::Error) -> MissionError {
    match e {
        crate::error::Error::Io(crate::util::IoError { path, source }) => {
            MissionError::Io { path, source }
        }
        other => MissionError::BadFile {
            path: path.to_path_buf(),
            message: other.to_string(),
        },
    }
}

/// Writes `text` to `path` atomically ([`crate::util::write_atomic`]).
pub(crate) fn write(path: &Path, text: &str) -> Result<(), MissionError> {
    crate::util::write_atomic(path, text.as_bytes()).map_err(|e| MissionError::Io {
        path: e.path,
        source: e.source,
    })
}

/// The largest mission file (`.plan`, `.waypoints`, `.mission.json`) this
/// tool reads: 64 MiB. A mission has at most 65 535 items
/// ([`MAX_MISSION_ITEMS`](crate::mission::MAX_MISSION_ITEMS)), about 450
/// bytes each in the pretty-printed JSON files (30 MB), 100 in WPL.
pub const MAX_MISSION_FILE_BYTES: u64 = 64 * crate::util::MIB;

/// The whole file as text, at most `limit` bytes.
pub(crate) fn read_text_capped(path: &Path, limit: u64) -> Result<String, MissionError> {
    crate::util::read_to_string_capped(path, limit, "a mission file").map_err(|e| {
        MissionError::Io {
            path: e.path,
            source: e.source,
        }
    })
}

/// The whole mission file as text (at most [`MAX_MISSION_FILE_BYTES`]).
pub(crate) fn read_text(path: &Path) -> Result<String, MissionError> {
    read_text_capped(path, MAX_MISSION_FILE_BYTES)
}

/// [`MissionError::BadFile`] for `path`.
pub(crate) fn bad(path: &Path, message: impl Into<String>) -> MissionError {
    MissionError::BadFile {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The home position as an item: seq 0, current 1, `NAV_WAYPOINT` in
/// `MAV_FRAME_GLOBAL` with the AMSL altitude (0 for a coordinate out of range).
pub(crate) fn home_item(home: &Origin) -> MissionItem {
    let mut it = crate::mission::commands::home(
        deg_to_e7(home.lat_deg).unwrap_or(0),
        deg_to_e7(home.lon_deg).unwrap_or(0),
        home.alt_amsl_m as f32,
    );
    it.current = 1;
    it
}
