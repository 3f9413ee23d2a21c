//! What the link is doing: the [`Operation`] a progress report or an error is
//! about, and the [`Progress`] reports of a transfer.

use std::fmt;

pub use crate::link::transfer::Restart;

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

/// A progress report: `done` of `total` items (sent to the vehicle during an
/// upload, received during a download), and what just happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// The operation under way.
    pub op: Operation,
    /// Items done so far.
    pub done: usize,
    /// Items in the mission.
    pub total: usize,
    /// What this report is about.
    pub event: ProgressEvent,
}

/// What a [`Progress`] report is about.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProgressEvent {
    /// More items done (or the transfer opened).
    Items,
    /// The vehicle ended the transfer (its own timeouts ran out) and the whole
    /// transfer was opened again.
    Restarted(Restart),
}
