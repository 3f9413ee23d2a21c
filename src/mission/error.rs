//! [`MissionError`]: everything that can go wrong between a plan and the
//! mission files. Every variant is bad input (exit code 2).

use std::path::PathBuf;

/// The largest number of items one mission upload can carry: MISSION_COUNT's
/// `count` and every item's `seq` are `u16`, so seq runs 0..=65534 at most.
pub const MAX_MISSION_ITEMS: usize = u16::MAX as usize;

/// Why a plan could not be turned into a mission, or a mission file could not
/// be written or read back.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// `plan.feasible` is false or `violations` is not empty.
    #[error("the plan is not feasible ({}); refusing to make a mission of it", summarize(.violations))]
    Infeasible { violations: Vec<String> },

    /// The kinematics do not chain: `q[n] ≠ q[n−1] + v[n]·δt`, the first slot
    /// does not start at `start`, or the last one does not end at `end`.
    #[error("plan slot {slot}: {message}")]
    BrokenChain { slot: usize, message: String },

    /// A plan field that makes no mission (slot numbering, non-finite numbers,
    /// slot_s or altitude not positive, no slots, a sensing slot that moves).
    #[error("invalid plan: {0}")]
    InvalidPlan(String),

    /// The origin is missing, not finite, or outside latitude [−90, 90] /
    /// longitude [−180, 180].
    #[error("invalid origin: {0}")]
    BadOrigin(String),

    /// A local position that does not map to a valid WGS84 coordinate (too far
    /// from the origin for a tangent plane, or past a pole).
    #[error("plan slot {slot}: position ({east:.3}, {north:.3}) m {message}")]
    OutOfRange {
        slot: usize,
        east: f64,
        north: f64,
        message: String,
    },

    /// More items than MISSION_COUNT (u16) can carry.
    #[error(
        "the mission has {count} items, more than the {max} a MAVLink mission can carry \
         (MISSION_COUNT and seq are 16-bit); merge legs with --merge-tolerance M/S \
         (e.g. --merge-tolerance 0.1)"
    )]
    TooManyItems { count: usize, max: usize },

    /// An option out of range (negative tolerance, non-finite radius, ...).
    #[error("invalid mission option: {0}")]
    BadOptions(String),

    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// A mission file (.plan, .waypoints, .mission.json) or plan file that
    /// cannot be parsed or does not describe a valid mission.
    #[error("{}: {message}", path.display())]
    BadFile { path: PathBuf, message: String },
}

impl MissionError {
    /// Exit code of `shared/spec/cli.md`: every mission error is bad input (2).
    pub fn exit_code(&self) -> i32 {
        2
    }

    /// Maps an error of [`crate::util::write_atomic`] (or another library call
    /// on `path`) into this type, keeping the I/O error where there is one.
    pub(crate) fn from_crate(
        path: &std::path::Path,
        e: impl Into<crate::error::Error>,
    ) -> MissionError {
        match e.into() {
            crate::error::Error::Io(crate::util::IoError { path, source }) => {
                MissionError::Io { path, source }
            }
            other => MissionError::BadFile {
                path: path.to_path_buf(),
                message: other.to_string(),
            },
        }
    }
}

fn summarize(violations: &[String]) -> String {
    match violations.len() {
        0 => "feasible = false".to_string(),
        1 => violations[0].clone(),
        n => format!("{}; and {} more", violations[0], n - 1),
    }
}
