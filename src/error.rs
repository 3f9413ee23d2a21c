//! The library's error type. Each variant belongs to one of the exit codes of
//! `shared/spec/cli.md`; [`Error::exit_code`] is the one place that maps them.

use std::path::PathBuf;

/// Everything that can go wrong in the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A scenario file is not valid (syntax, unknown key, wrong type, bad value).
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// A plan file cannot be read as `isac-plan/1`.
    #[error("{}: not a valid plan: {message}", path.display())]
    BadPlan { path: PathBuf, message: String },
    /// The plan does not belong to the scenario it is evaluated against, or is malformed.
    #[error("{0}")]
    BadInput(String),
    /// The scenario admits no feasible mission (or the planner proved it cannot find one).
    #[error("infeasible scenario: {0}")]
    Infeasible(String),
    /// A conic solve ended with a status other than Solved.
    #[error("solver: {0}")]
    Solver(String),
    /// A plan cannot be turned into a mission, or a mission file is bad (exit 2).
    #[error(transparent)]
    Mission(#[from] crate::mission::MissionError),
    /// `evaluate`: the plan is infeasible or its stated figures do not match.
    #[error("plan rejected: {0}")]
    PlanRejected(String),
    /// The MAVLink link: bad URL (2), link lost or timeout (4), the vehicle
    /// rejected the mission or a command (5); [`crate::link::LinkError::exit_code`] decides.
    #[error(transparent)]
    Link(#[from] crate::link::LinkError),
    /// `fly`: a target got less sensing time than planned (exit 6).
    #[error("flight fell short of its plan: {0}")]
    FlightShort(String),
    /// A bug: something the code assumed did not hold.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// Exit code of `shared/spec/cli.md`: 2 bad input, 3 infeasible scenario,
    /// 4 link or timeout failure, 5 vehicle rejected, 6 flight fell short,
    /// 1 anything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Io { .. }
            | Error::Scenario(_)
            | Error::BadPlan { .. }
            | Error::BadInput(_)
            | Error::Mission(_) => 2,
            Error::Infeasible(_) => 3,
            Error::Link(e) => e.exit_code(),
            Error::FlightShort(_) => 6,
            Error::PlanRejected(_) | Error::Solver(_) | Error::Internal(_) => 1,
        }
    }
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::LinkError;

    #[test]
    fn link_and_flight_exit_codes() {
        // The link error decides: 2 bad URL, 4 no heartbeat, 5 refused command.
        let bad_url = Error::from(LinkError::BadUrl {
            url: "x".into(),
            reason: "y".into(),
        });
        assert_eq!(bad_url.exit_code(), 2);
        let silent = Error::from(LinkError::NoHeartbeat {
            url: "u".into(),
            secs: 1.0,
            hint: String::new(),
        });
        assert_eq!(silent.exit_code(), 4);
        let refused = Error::from(LinkError::CommandRejected {
            command: "MAV_CMD_COMPONENT_ARM_DISARM".into(),
            result: "MAV_RESULT_DENIED".into(),
        });
        assert_eq!(refused.exit_code(), 5);
        assert_eq!(
            Error::from(LinkError::TelemetryLost { secs: 5.0 }).exit_code(),
            4
        );
        assert_eq!(Error::FlightShort("t1".into()).exit_code(), 6);
    }
}
