//! [`AppError`]: what a command can fail with — a core, mission or link
//! error, or an outcome that only a command has (a rejected plan, a flight
//! short of its plan) — and the exit code of each (`shared/spec/cli.md`).

use crate::error::Error;
use crate::link::LinkError;
use crate::mission::MissionError;
use crate::scenario::ScenarioError;
use crate::util::IoError;

/// Everything a command of the binary can fail with.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// The planning library's error (scenario, plan, solver, I/O, …).
    #[error(transparent)]
    Core(#[from] Error),
    /// A plan cannot be turned into a mission, or a mission file is bad.
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// The MAVLink link: bad URL, link lost or timeout, the vehicle refused.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// `evaluate`: the plan is infeasible or its stated figures do not match.
    #[error("plan rejected: {0}")]
    PlanRejected(String),
    /// `fly`: a target got less sensing time than planned, or the flight
    /// was interrupted.
    #[error("flight fell short of its plan: {0}")]
    FlightShort(String),
}

impl From<IoError> for AppError {
    fn from(e: IoError) -> Self {
        AppError::Core(Error::Io(e))
    }
}

impl From<ScenarioError> for AppError {
    fn from(e: ScenarioError) -> Self {
        AppError::Core(Error::Scenario(e))
    }
}

impl AppError {
    /// Exit code of `shared/spec/cli.md`: 2 bad input, 3 infeasible scenario,
    /// 4 link or timeout failure, 5 vehicle rejected, 6 flight fell short,
    /// 1 anything else (a rejected plan, a solver failure, a cancelled solve).
    pub fn exit_code(&self) -> i32 {
        match self {
            AppError::Core(e) => e.exit_code(),
            AppError::Mission(e) => e.exit_code(),
            AppError::Link(e) => e.exit_code(),
            AppError::PlanRejected(_) => 1,
            AppError::FlightShort(_) => 6,
        }
    }

    /// A bad-input error (exit 2) with this message.
    pub fn bad_input(message: impl Into<String>) -> AppError {
        AppError::Core(Error::BadInput(message.into()))
    }

    /// A bug (exit 1) with this message.
    pub fn internal(message: impl Into<String>) -> AppError {
        AppError::Core(Error::Internal(message.into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_of_cli_md() {
        // The link error decides: 2 bad URL, 4 no heartbeat, 5 refused command.
        let bad_url = AppError::from(LinkError::BadUrl {
            url: "x".into(),
            reason: "y".into(),
        });
        assert_eq!(bad_url.exit_code(), 2);
        let silent = AppError::from(LinkError::NoHeartbeat {
            url: "u".into(),
            secs: 1.0,
            hint: String::new(),
        });
        assert_eq!(silent.exit_code(), 4);
        let refused = AppError::from(LinkError::CommandRejected {
            command: "MAV_CMD_COMPONENT_ARM_DISARM".into(),
            result: "MAV_RESULT_DENIED".into(),
        });
        assert_eq!(refused.exit_code(), 5);
        assert_eq!(
            AppError::from(LinkError::TelemetryLost { secs: 5.0 }).exit_code(),
            4
        );
        assert_eq!(AppError::FlightShort("t1".into()).exit_code(), 6);
        assert_eq!(AppError::PlanRejected("p".into()).exit_code(), 1);
        // Core and mission errors keep theirs: 2 bad input, 3 infeasible, 1 solver.
        assert_eq!(AppError::bad_input("b").exit_code(), 2);
        assert_eq!(
            AppError::from(Error::Infeasible("t1".into())).exit_code(),
            3
        );
        assert_eq!(AppError::from(Error::Cancelled).exit_code(), 1);
        assert_eq!(AppError::internal("i").exit_code(), 1);
        let m = AppError::from(MissionError::InvalidPlan("no slots".into()));
        assert_eq!(m.exit_code(), 2);
        assert_eq!(m.to_string(), "invalid plan: no slots");
    }

    #[test]
    fn io_errors_keep_their_text_and_cause() {
        // "{path}: {source}", and the chain's next link is the OS error itself
        // (main prints it as "caused by:").
        let e = AppError::from(IoError::new(
            std::path::Path::new("/x/plan.json"),
            std::io::Error::from(std::io::ErrorKind::NotFound),
        ));
        assert_eq!(e.exit_code(), 2);
        let source = std::error::Error::source(&e).expect("a cause");
        assert_eq!(e.to_string(), format!("/x/plan.json: {source}"));
        assert!(source.source().is_none());
    }
}
