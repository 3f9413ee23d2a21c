//! What the link is doing: the [`Operation`] a progress report or an error is
//! about, and the [`Progress`] reports of a transfer.

use std::fmt;

/// Which operation a progress report or an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Operation {
    /// Mission upload.
    Upload,
    /// Mission download.
    Download,
    /// Mission clear.
    Clear,
    /// The download that checks an upload.
    VerifyDownload,
    /// A `COMMAND_LONG` (arm, mode, mission start).
    Command,
}

impl fmt::Display for Operation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Upload => "mission upload",
            Self::Download => "mission download",
            Self::Clear => "mission clear",
            Self::VerifyDownload => "verification download",
            Self::Command => "command",
        })
    }
}

/// A progress report: `done` of `total` items (requested by the vehicle during an
/// upload, received during a download).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// The operation under way.
    pub op: Operation,
    /// Items done so far.
    pub done: usize,
    /// Items in the mission.
    pub total: usize,
}
