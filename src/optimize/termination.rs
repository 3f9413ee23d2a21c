//! Why an iterative solve stopped (P2's SCA loop, P4's trust-region loop),
//! as a type callers match on.

use serde::Serialize;

/// Why an iterative loop stopped. Every variant returns a usable (feasible)
/// iterate; a loop that cannot return one is an error instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Termination {
    /// The objective changed by less than the loop's tolerance.
    Converged,
    /// The loop ran its largest number of rounds (P2) or steps (P4).
    RoundLimit,
    /// A later round's solve failed; the previous round's iterate is kept
    /// (SCA keeps feasibility, so it is feasible for the original problem).
    KeptPrevious {
        /// The round whose solve failed, from 1.
        failed_round: usize,
    },
    /// No step could improve any more (P4: the trust region shrank below
    /// its smallest radius).
    Stalled,
}
