//! The fallback chain of P2's forms: the default form, the presolve's
//! α = 1, and the two with the sensing slots' rate rows (measured
//! fallbacks, each failure reported in the result's notes or the error).

use crate::decision::Decision;
use crate::error::{Error, FormFailure, Result, SolverFailure};
use crate::observe::Observer;
use crate::optimize::p2::layout::P2Variant;
use crate::optimize::p2::options::P2Options;
use crate::optimize::p2::result::P2Result;
use crate::optimize::p2::sca::solve_p2_with;
use crate::scenario::Scenario;

/// Solves P2 for the trajectory of `init`, starting the SCA from its beams
/// and schedule. Measured fallbacks, each reported in the result's notes:
/// if Clarabel cannot bring the default form to Solved, the form with the
/// presolve's α = 1 (it solves scale-n300-like instances where the binary
/// penalty dominates the objective, and fails on others); if either is
/// infeasible without the sensing slots' rate rows, the form with them.
///
/// `observer` receives every SCA round ([`crate::observe::Event::ScaRound`])
/// and is asked at every round (and every master iteration of a decomposed
/// round) whether to stop: a cancelled solve is `Err(Error::Cancelled)`,
/// never a partial result.
pub fn solve_p2(
    sc: &Scenario,
    init: &Decision,
    opts: &P2Options,
    observer: &dyn Observer,
) -> Result<P2Result> {
    let variants = [(false, false), (false, true), (true, false), (true, true)].map(
        |(sensing_rates, force_alpha)| P2Variant {
            sensing_rates,
            force_alpha,
        },
    );
    let mut failures: Vec<FormFailure> = Vec::new();
    // The first failure that is an infeasibility of a form with the exact
    // rate rows, and the last other failure (indices into `failures`).
    let mut infeasible_exact: Option<usize> = None;
    let mut last_err: Option<usize> = None;
    for v in variants {
        // The exact rate rows only matter when the conservative form was
        // infeasible; skip them after a mere solver failure of both
        // conservative forms only if nothing was infeasible.
        let any_infeasible = failures
            .iter()
            .any(|f| matches!(f.error, Error::NotFound(_)));
        let last_not_infeasible =
            last_err.is_some_and(|i| !matches!(failures[i].error, Error::NotFound(_)));
        if v.sensing_rates && !any_infeasible && last_not_infeasible {
            continue;
        }
        match solve_p2_with(sc, init, opts, v, observer) {
            Ok(mut r) => {
                r.notes.extend(failures.iter().map(ToString::to_string));
                return Ok(r);
            }
            Err(Error::Cancelled) => return Err(Error::Cancelled),
            Err(e) => {
                if v.sensing_rates && matches!(e, Error::NotFound(_)) {
                    infeasible_exact.get_or_insert(failures.len());
                } else {
                    last_err = Some(failures.len());
                }
                failures.push(FormFailure {
                    sensing_rates: v.sensing_rates,
                    force_alpha: v.force_alpha,
                    error: e,
                });
            }
        }
    }
    let chosen = match (infeasible_exact, last_err) {
        (Some(i), _) => Some(i),
        (None, Some(i)) if !matches!(failures[i].error, Error::Solver(_)) => Some(i),
        _ => None,
    };
    match chosen {
        Some(i) => Err(failures.swap_remove(i).error),
        None => Err(Error::Solver(SolverFailure::Forms { failures })),
    }
}
