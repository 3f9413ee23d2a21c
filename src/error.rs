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
    /// The scenario admits no feasible mission, and the message is the
    /// proof: a claim about every possible plan (exit 3), made only by the
    /// lower-bound machinery ([`crate::bound`]) or by an argument of the same
    /// kind (a target's SNR threshold no slot count allows, C4 and C6).
    #[error("infeasible scenario: {0}")]
    Infeasible(String),
    /// A step of a scheme's search found no feasible point (the heuristic's
    /// beams fall short of a rate, P2 at a fixed trajectory is infeasible, no
    /// zero-forcing allocation): NOT a proof about the scenario. The planner
    /// turns it into [`Error::NoPlanFound`] unless the bound proves the
    /// scenario infeasible.
    #[error("{0}")]
    NotFound(String),
    /// The scheme found no feasible plan, and the scenario is not proven
    /// infeasible (exit 1): `reason` is what its search ran into.
    #[error("no feasible plan found by {scheme}: {reason} (the scenario is not proven infeasible; another scheme may plan it)")]
    NoPlanFound {
        /// The scheme that was run.
        scheme: crate::scheme::Scheme,
        /// The search's failure, as [`Error::NotFound`] stated it.
        reason: String,
    },
    /// A conic solve ended with a status other than Solved, or P2 ended
    /// without a usable answer; what failed is [`SolverFailure`]'s data.
    #[error("solver: {0}")]
    Solver(#[from] SolverFailure),
    /// The observer asked the solve to stop ([`crate::observe::checkpoint`]);
    /// no partial result is returned.
    #[error("cancelled")]
    Cancelled,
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
            Error::NotFound(_)
            | Error::NoPlanFound { .. }
            | Error::Solver(_)
            | Error::Cancelled
            | Error::Internal(_) => 1,
        }
    }
}

impl From<crate::observe::Cancelled> for Error {
    fn from(_: crate::observe::Cancelled) -> Error {
        Error::Cancelled
    }
}

/// How a conic solve ended: Clarabel's `SolverStatus`, as this crate's own
/// type (so callers match on it without depending on the solver crate).
/// Displayed as the status's name (`PrimalInfeasible`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolveStatus {
    /// Optimal to the requested tolerance.
    Solved,
    /// Optimal to the reduced tolerance only.
    AlmostSolved,
    /// A certificate that the constraints admit no point.
    PrimalInfeasible,
    /// A certificate that the objective is unbounded below.
    DualInfeasible,
    /// Primal infeasible to the reduced tolerance.
    AlmostPrimalInfeasible,
    /// Dual infeasible to the reduced tolerance.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// The factorisation or a step failed numerically.
    NumericalError,
    /// The iterates stopped improving.
    InsufficientProgress,
    /// A user callback stopped the solve.
    CallbackTerminated,
    /// The solver did not run.
    Unsolved,
}

impl SolveStatus {
    /// A (possibly approximate) certificate of primal infeasibility: the
    /// problem's constraints admit no point.
    pub fn is_primal_infeasible(self) -> bool {
        matches!(
            self,
            SolveStatus::PrimalInfeasible | SolveStatus::AlmostPrimalInfeasible
        )
    }
    /// An exact infeasibility certificate (primal or dual): no other solver
    /// setting can help.
    pub fn is_certificate(self) -> bool {
        matches!(
            self,
            SolveStatus::PrimalInfeasible | SolveStatus::DualInfeasible
        )
    }
}

impl std::fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self, f)
    }
}

/// Which sparse LDL factorisation Clarabel uses for its KKT systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KktSolver {
    /// faer's supernodal LDL (the default).
    Faer,
    /// QDLDL, Clarabel's own.
    Qdldl,
}

/// The solver settings of one attempt (what differs between the fallbacks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttemptSettings {
    /// The KKT factorisation.
    pub kkt: KktSolver,
    /// Gap and feasibility tolerance.
    pub tolerance: f64,
    /// Fraction of the step to the cone's boundary.
    pub max_step_fraction: f64,
}

impl std::fmt::Display for AttemptSettings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:?} LDL, tolerance {:e}, step fraction {}",
            self.kkt, self.tolerance, self.max_step_fraction
        )
    }
}

/// One conic solve that ended with a status other than Solved.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverAttempt {
    /// The problem solved ("P2 round 3", "P4", "P2 master", …).
    pub what: String,
    /// How it ended.
    pub status: SolveStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time, s.
    pub seconds: f64,
    /// The settings of the attempt.
    pub settings: AttemptSettings,
}

impl std::fmt::Display for SolverAttempt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: Clarabel ended with status {} after {} iterations ({:.2} s; {})",
            self.what, self.status, self.iterations, self.seconds, self.settings
        )
    }
}

/// A sensing indicator α_{e,n} left fractional by P2's SCA (C11).
#[derive(Debug, Clone, PartialEq)]
pub struct FractionalAlpha {
    /// The slot, from 1.
    pub slot: usize,
    /// The target's name.
    pub target: String,
    /// α's value, in (0, 1).
    pub alpha: f64,
}

/// One form of P2 (of the fallback chain) that failed, and how.
#[derive(Debug)]
pub struct FormFailure {
    /// The form kept the rate rows of the sensing-candidate slots.
    pub sensing_rates: bool,
    /// The form fixed the presolve's α = 1.
    pub force_alpha: bool,
    /// Why it failed.
    pub error: Error,
}

impl std::fmt::Display for FormFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let label = match (self.sensing_rates, self.force_alpha) {
            (false, false) => "P2",
            (false, true) => "P2 with the presolve's α = 1",
            (true, false) => "P2 with the sensing slots' rate rows",
            (true, true) => "P2 with the sensing slots' rate rows and α = 1",
        };
        let kind = if matches!(self.error, Error::NotFound(_)) {
            "infeasible"
        } else {
            "failed"
        };
        write!(f, "{label} {kind}: {}", self.error)
    }
}

/// What failed in a solve, as data (see [`Error::Solver`]).
#[derive(Debug, thiserror::Error)]
pub enum SolverFailure {
    /// Every attempt (the settings and their fallbacks) ended with a status
    /// other than Solved.
    #[error("{}", join(attempts))]
    Status {
        /// The attempts, in order.
        attempts: Vec<SolverAttempt>,
    },
    /// Clarabel rejected the problem data before solving.
    #[error("problem data rejected by Clarabel: {reason}")]
    DataRejected {
        /// Clarabel's error, as it printed it.
        reason: String,
    },
    /// P2's sensing indicators are not binary after the SCA (C11): rounding
    /// them would drop (or keep) a sensing slot the SDP only partly paid for.
    #[error("P2: sensing indicators not binary after {rounds} SCA round(s) ({}); the SCA start point's schedule αᵗ decides which slots the penalty drives to 1", fractional_list(fractional))]
    FractionalSchedule {
        /// SCA rounds run.
        rounds: usize,
        /// The fractional indicators.
        fractional: Vec<FractionalAlpha>,
    },
    /// P2's slot decomposition still needed its elastic rate slack at its
    /// iteration limit.
    #[error("P2 (slot decomposition): no feasible master after {iterations} iterations (rate shortfall {shortfall_nats:?})")]
    NoConvergence {
        /// Master/pricing iterations run.
        iterations: usize,
        /// Each user's remaining rate shortfall, nats over the mission.
        shortfall_nats: Vec<f64>,
    },
    /// Every form of P2's fallback chain failed.
    #[error("{}", join(failures))]
    Forms {
        /// The forms tried, in order.
        failures: Vec<FormFailure>,
    },
}

impl SolverFailure {
    /// Whether some solve ended with a (possibly approximate) certificate of
    /// primal infeasibility.
    pub fn is_primal_infeasible(&self) -> bool {
        match self {
            SolverFailure::Status { attempts } => {
                attempts.iter().any(|a| a.status.is_primal_infeasible())
            }
            _ => false,
        }
    }
}

fn join<T: std::fmt::Display>(items: &[T]) -> String {
    items
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; then ")
}

fn fractional_list(fr: &[FractionalAlpha]) -> String {
    fr.iter()
        .map(|a| format!("slot {} target {} α = {:.4}", a.slot, a.target, a.alpha))
        .collect::<Vec<_>>()
        .join(", ")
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
        // A search that found nothing is not a proof: exit 1.
        assert_eq!(Error::NotFound("u2 short".into()).exit_code(), 1);
        let e = Error::NoPlanFound {
            scheme: crate::scheme::Scheme::Proposed,
            reason: "u2 short".into(),
        };
        assert_eq!(e.exit_code(), 1);
        assert!(
            e.to_string()
                .starts_with("no feasible plan found by proposed: u2 short"),
            "{e}"
        );
        assert_eq!(Error::Cancelled.exit_code(), 1);
        assert_eq!(Error::Internal("i".into()).exit_code(), 1);
    }

    #[test]
    fn solver_failures_read_as_before() {
        // The texts of the string-based Error::Solver, field by field.
        let attempt = |status, kkt| SolverAttempt {
            what: "P2 round 2".into(),
            status,
            iterations: 37,
            seconds: 1.234,
            settings: AttemptSettings {
                kkt,
                tolerance: 1e-7,
                max_step_fraction: 0.99,
            },
        };
        let f = SolverFailure::Status {
            attempts: vec![
                attempt(SolveStatus::NumericalError, KktSolver::Faer),
                attempt(SolveStatus::AlmostPrimalInfeasible, KktSolver::Qdldl),
            ],
        };
        assert!(f.is_primal_infeasible());
        let e = Error::from(f);
        assert_eq!(e.exit_code(), 1);
        assert_eq!(
            e.to_string(),
            "solver: P2 round 2: Clarabel ended with status NumericalError after 37 iterations (1.23 s; Faer LDL, tolerance 1e-7, step fraction 0.99); then P2 round 2: Clarabel ended with status AlmostPrimalInfeasible after 37 iterations (1.23 s; Qdldl LDL, tolerance 1e-7, step fraction 0.99)"
        );
        let frac = SolverFailure::FractionalSchedule {
            rounds: 3,
            fractional: vec![FractionalAlpha {
                slot: 4,
                target: "t1".into(),
                alpha: 0.19512,
            }],
        };
        assert!(!frac.is_primal_infeasible());
        let forms = SolverFailure::Forms {
            failures: vec![
                FormFailure {
                    sensing_rates: false,
                    force_alpha: false,
                    error: Error::Solver(frac),
                },
                FormFailure {
                    sensing_rates: true,
                    force_alpha: true,
                    error: Error::NotFound("x".into()),
                },
            ],
        };
        assert_eq!(
            forms.to_string(),
            "P2 failed: solver: P2: sensing indicators not binary after 3 SCA round(s) (slot 4 target t1 α = 0.1951); the SCA start point's schedule αᵗ decides which slots the penalty drives to 1; then P2 with the sensing slots' rate rows and α = 1 infeasible: x"
        );
        let nc = SolverFailure::NoConvergence {
            iterations: 60,
            shortfall_nats: vec![0.5, 0.0],
        };
        assert_eq!(
            nc.to_string(),
            "P2 (slot decomposition): no feasible master after 60 iterations (rate shortfall [0.5, 0.0])"
        );
        assert_eq!(
            Error::from(crate::observe::Cancelled).to_string(),
            "cancelled"
        );
        assert_eq!(Error::Cancelled.exit_code(), 1);
    }
}
