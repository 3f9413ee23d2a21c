//! What P4 returns: one typed outcome per trust-region step and why the
//! loop stopped.

use std::fmt;

use crate::decision::Decision;
use crate::evaluate::Violation;

/// The outcome of one trust-region step of P4.
#[derive(Debug, Clone)]
pub enum StepOutcome {
    /// The candidate is feasible and not worse: it became the current plan.
    Accepted {
        /// Its exact objective, W.
        objective_w: f64,
        /// The gain against the previous plan, W (≥ 0).
        gain_w: f64,
    },
    /// The candidate is feasible but its exact objective is larger.
    Worse {
        /// Its exact objective, W.
        objective_w: f64,
    },
    /// The exact evaluator found the candidate infeasible.
    Infeasible {
        /// The first violated constraint.
        violation: Violation,
    },
    /// The candidate could not be evaluated.
    EvaluationFailed {
        /// The evaluator's error, for reports.
        message: String,
    },
    /// The conic solve ended with a status other than Solved.
    SolverFailed {
        /// The solver's failure (statuses and settings of every attempt).
        failure: std::sync::Arc<crate::error::SolverFailure>,
    },
}

impl StepOutcome {
    /// The candidate's exact objective, W, when it was feasible.
    pub fn objective_w(&self) -> Option<f64> {
        match self {
            StepOutcome::Accepted { objective_w, .. } | StepOutcome::Worse { objective_w } => {
                Some(*objective_w)
            }
            _ => None,
        }
    }

    /// Whether the step was taken.
    pub fn accepted(&self) -> bool {
        matches!(self, StepOutcome::Accepted { .. })
    }
}

impl fmt::Display for StepOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepOutcome::Accepted { .. } => f.write_str("accepted"),
            StepOutcome::Worse { .. } => f.write_str("worse than the current plan"),
            StepOutcome::Infeasible { violation } => write!(f, "infeasible: {violation}"),
            StepOutcome::EvaluationFailed { message } => {
                write!(f, "evaluation failed: {message}")
            }
            StepOutcome::SolverFailed { failure } => write!(f, "solver: {failure}"),
        }
    }
}

/// Around which point a P4 step was solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// Around the current plan (the trust-region SCA).
    TrustRegion,
    /// Around the current plan with its legs bent to a V* cruise
    /// ([`lengthen`](crate::optimize::p4::lengthen)), once the SCA stopped.
    Lengthening,
}

/// One P4 solve of the trust-region loop.
#[derive(Debug, Clone)]
pub struct P4Step {
    /// Around which point it was solved.
    pub kind: StepKind,
    /// What became of the step's candidate.
    pub outcome: StepOutcome,
    /// The model's predicted gain, W: the current plan's exact propulsion
    /// minus the surrogate's at the solution (None if the solve failed).
    pub predicted_gain_w: Option<f64>,
    /// The trust radius of the step, m.
    pub trust_radius_m: f64,
    /// Wall time of the step (assembly, solve, exact evaluation), s.
    pub seconds: f64,
    /// Clarabel's solve time of this step, s.
    pub solver_seconds: f64,
}

impl P4Step {
    /// The exact objective of the candidate (None if the solve or the
    /// evaluation failed, or the candidate was infeasible).
    pub fn objective_w(&self) -> Option<f64> {
        self.outcome.objective_w()
    }

    /// Whether the step was taken.
    pub fn accepted(&self) -> bool {
        self.outcome.accepted()
    }
}

/// What P4 returns: the best decision found (the input if no step was accepted).
#[derive(Debug, Clone)]
pub struct P4Result {
    /// The best decision found.
    pub decision: Decision,
    /// Its exact objective, W.
    pub objective_w: f64,
    /// Every step, in order.
    pub steps: Vec<P4Step>,
    /// Why the loop stopped.
    pub termination: crate::optimize::termination::Termination,
}

impl P4Result {
    /// How many steps were accepted.
    pub fn accepted_steps(&self) -> usize {
        self.steps.iter().filter(|s| s.accepted()).count()
    }

    /// Clarabel's time over every step, s.
    pub fn solver_seconds(&self) -> f64 {
        self.steps.iter().map(|s| s.solver_seconds).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_say_whether_taken_and_their_objective() {
        let acc = StepOutcome::Accepted {
            objective_w: 129.8,
            gain_w: 0.1,
        };
        assert!(acc.accepted());
        assert_eq!(acc.objective_w(), Some(129.8));
        let worse = StepOutcome::Worse { objective_w: 130.0 };
        assert!(!worse.accepted());
        assert_eq!(worse.objective_w(), Some(130.0));
        assert_eq!(worse.to_string(), "worse than the current plan");
        let failed = StepOutcome::SolverFailed {
            failure: std::sync::Arc::new(crate::error::SolverFailure::DataRejected {
                reason: "NaN in A".into(),
            }),
        };
        assert!(!failed.accepted());
        assert_eq!(failed.objective_w(), None);
        // The report's solver status is the failure itself.
        assert_eq!(
            failed.to_string(),
            "solver: problem data rejected by Clarabel: NaN in A"
        );
        let eval = StepOutcome::EvaluationFailed {
            message: "bad".into(),
        };
        assert_eq!(eval.to_string(), "evaluation failed: bad");
        assert_eq!(eval.objective_w(), None);
    }
}
