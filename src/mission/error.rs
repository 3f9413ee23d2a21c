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
    Infeasible {
        /// The plan's `violations`.
        violations: Vec<String>,
    },

    /// The kinematics do not chain: `q[n] ≠ q[n−1] + v[n]·δt`, the first slot
    /// does not start at `start`, or the last one does not end at `end`.
    #[error("plan slot {slot}: {message}")]
    BrokenChain {
        /// The slot (1-based).
        slot: usize,
        /// What does not chain.
        message: String,
    },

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
        /// The slot (1-based).
        slot: usize,
        /// East of the origin, m.
        east: f64,
        /// North of the origin, m.
        north: f64,
        /// Why it does not map.
        message: String,
    },

    /// More items than MISSION_COUNT (u16) can carry.
    #[error(
        "the mission has {count} items, more than the {max} a MAVLink mission can carry \
         (MISSION_COUNT and seq are 16-bit); merge legs with --merge-tolerance M/S \
         (e.g. --merge-tolerance 0.1)"
    )]
    TooManyItems {
        /// Items the mission would have.
        count: usize,
        /// [`MAX_MISSION_ITEMS`].
        max: usize,
    },

    /// An option out of range (negative tolerance, non-finite radius, ...).
    #[error("invalid mission option: {0}")]
    BadOptions(String),

    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },

    /// A mission file (.plan, .waypoints, .mission.json) or plan file that
    /// cannot be parsed or does not describe a valid mission.
    #[error("{}: {message}", path.display())]
    BadFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

impl MissionError {
    /// Exit code of `shared/spec/cli.md`: every mission error is bad input (2).
    pub fn exit_code(&self) -> i32 {
        2
    }
}

fn summarize(violations: &[String]) -> String {
    match violations.len() {
        0 => "feasible = false".to_string(),
        1 => violations[0].clone(),
        n => format!("{}; and {} more", violations[0], n - 1),
    }
}
