//! The core error type of the planning library (scenario, model, bound,
//! plan, evaluate, optimize, planner, figures). Mission, link and flight
//! errors are their own types, downstream of this one; the binary's
//! `app::error::AppError` wraps them all and maps each to an exit code of
//! `shared/spec/cli.md`. [`Error::exit_code`] is the code of a core error.

use std::path::PathBuf;

use crate::util::IoError;

/// Everything that can go wrong in the planning library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A scenario file is not valid (syntax, unknown key, wrong type, bad value).
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// A plan file cannot be read as `isac-plan/1`.
    #[error("{}: not a valid plan: {message}", path.display())]
    BadPlan {
        /// The plan file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The plan does not belong to the scenario it is evaluated against, or is malformed.
    #[error("{0}")]
    BadInput(String),
    /// The scenario admits no feasible mission (or the planner proved it cannot find one).
    #[error("infeasible scenario: {0}")]
    Infeasible(String),
    /// A conic solve ended with a status other than Solved.
    #[error("solver: {0}")]
    Solver(String),
    /// A bug: something the code assumed did not hold.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// Exit code of `shared/spec/cli.md`: 2 bad input, 3 infeasible scenario,
    /// 1 anything else (a solver failure, a bug).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Io(_) | Error::Scenario(_) | Error::BadPlan { .. } | Error::BadInput(_) => 2,
            Error::Infeasible(_) => 3,
            Error::Solver(_) | Error::Internal(_) => 1,
        }
    }
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn core_exit_codes() {
        // 2 bad input (a file that cannot be read is one), 3 infeasible, 1 else.
        let io = Error::from(IoError::new(
            std::path::Path::new("x.toml"),
            std::io::Error::from(std::io::ErrorKind::NotFound),
        ));
        assert_eq!(io.exit_code(), 2);
        assert!(io.to_string().starts_with("x.toml: "), "{io}");
        assert_eq!(Error::BadInput("b".into()).exit_code(), 2);
        assert_eq!(Error::Infeasible("t1".into()).exit_code(), 3);
        assert_eq!(Error::Solver("s".into()).exit_code(), 1);
        assert_eq!(Error::Internal("i".into()).exit_code(), 1);
    }
}
