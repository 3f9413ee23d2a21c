//! What every scheme shares: a decision finished into a plan the evaluator
//! accepts, P2's solve report, and the cancellation rule (an error caused by
//! a cancellation is the cancellation).

use crate::decision::{finish_plan, Decision};
use crate::error::{Error, Result};
use crate::evaluate::{beams_of, Evaluation};
use crate::observe::Observer;
use crate::optimize::p2::{ExactPricing, P2Options, P2Result};
use crate::plan::{Plan, SolveReport};
use crate::scenario::Scenario;

/// The solve report of a P2 result.
pub fn p2_report(r: &P2Result) -> SolveReport {
    let mut notes = vec![format!(
        "P2: {} SCA round(s), {} PSD cones after the presolve, {:.2} s",
        r.rounds.len(),
        r.n_psd_cones,
        r.seconds
    )];
    notes.extend(r.notes.iter().cloned());
    if r.raw_rank_one_worst_ratio < 0.999 {
        notes.push(format!(
            "the solver's raw W had rank-one ratio {:.4} (interior-point centre of the optimal face); the signal-preserving rank reduction w = W h/sqrt(h^H W h) keeps every user's signal, lowers interference and power, so the beams are an optimal rank-one solution of the relaxation",
            r.raw_rank_one_worst_ratio
        ));
    }
    if !r.randomised_slots.is_empty() {
        notes.push(format!(
            "Gaussian randomisation in slots {:?} (rank-one ratio below 0.999)",
            r.randomised_slots
        ));
    }
    SolveReport {
        rank_one_worst_ratio: Some(r.rank_one_worst_ratio),
        raw_rank_one_worst_ratio: Some(r.raw_rank_one_worst_ratio),
        randomised_slots: r.randomised_slots.clone(),
        solver_statuses: r.rounds.iter().map(|_| "Solved".to_string()).collect(),
        solver_seconds: Some(p2_solver_seconds(r)),
        notes,
    }
}

/// Clarabel's time in a P2 result, s.
pub fn p2_solver_seconds(r: &P2Result) -> f64 {
    r.rounds.iter().map(|x| x.solver_seconds).sum()
}

/// Adds `s` seconds of Clarabel's time to the report.
pub fn add_solver_seconds(report: &mut SolveReport, s: f64) {
    *report.solver_seconds.get_or_insert(0.0) += s;
}

/// Finishes a decision into a plan, failing if the evaluator rejects it.
pub fn finish_checked(sc: &Scenario, scheme: &str, d: &Decision) -> Result<(Plan, Evaluation)> {
    let (plan, ev) = finish_plan(sc, scheme, d)?;
    if !ev.feasible() {
        return Err(Error::Internal(format!(
            "the {scheme} plan is not feasible: {}",
            plan.violations.join("; ")
        )));
    }
    Ok((plan, ev))
}

/// A failed step's error `e`, to be handled by the scheme (`Ok(e)`), unless
/// the observer asked the solve to stop: then the failure is the
/// cancellation's consequence, and the cancelled solve's error is returned
/// (`Err`), so that no scheme goes on with a fallback after a cancellation.
pub fn unless_cancelled(observer: &dyn Observer, e: Error) -> Result<Error> {
    if matches!(e, Error::Cancelled) {
        return Err(e);
    }
    match crate::observe::checkpoint(observer) {
        Ok(()) => Ok(e),
        Err(c) => Err(c.into()),
    }
}

/// The decision a plan of `sc` was made from (slots' positions, velocities,
/// schedule and beams), so another scheme can start from it; a sensing
/// target the scenario does not name is an internal error, beams of the
/// wrong shape the evaluator's [`beams_of`] error.
pub fn decision_of_plan(sc: &Scenario, plan: &Plan) -> Result<Decision> {
    let mut sensing = Vec::with_capacity(plan.slots.len());
    let (mut beams, mut sensing_beams) = (Vec::new(), Vec::new());
    for s in &plan.slots {
        sensing.push(match &s.sensing_target {
            None => None,
            Some(name) => {
                Some(sc.target_index(name).ok_or_else(|| {
                    Error::Internal(format!("plan senses an unknown target {name}"))
                })?)
            }
        });
        let (b, sb) = beams_of(s, sc.k(), sc.m())?;
        beams.push(b);
        sensing_beams.push(sb);
    }
    Ok(Decision {
        positions: plan.slots.iter().map(|s| s.position).collect(),
        velocities: plan.slots.iter().map(|s| s.velocity).collect(),
        sensing,
        beams,
        sensing_beams,
    })
}

/// P2 inside the alternation is solved to this share of the alternation's
/// own tolerance (`solver.tolerance`, relative to the whole objective): the
/// alternation stops when a round gains less than that tolerance, so a P2
/// solved a thousand times finer cannot change where it stops. (1e-6 at
/// the default tolerance, as before; the slot decomposition reaches it
/// without exact pricing, see [`ExactPricing::ForRatesOnly`].)
pub const P2_TOLERANCE_SHARE: f64 = 1e-3;

/// The relative tolerance of P2's SCA loop (and of the slot
/// decomposition's gap) inside the alternation: [`P2_TOLERANCE_SHARE`] of
/// `solver.tolerance`, between 1e-7 and 1e-5.
pub fn p2_rel_tol(sc: &Scenario) -> f64 {
    (P2_TOLERANCE_SHARE * sc.solver.tolerance).clamp(1e-7, 1e-5)
}

/// P2's options wherever a planner solves it (the alternation, the
/// heuristic's beams): the SCA loop and the slot decomposition to
/// [`p2_rel_tol`], Clarabel pricing only for the rates
/// ([`ExactPricing::ForRatesOnly`]): the plan's own lower bound is
/// computed apart, and P2 is one step of a local method.
pub fn planning_p2_options(sc: &Scenario) -> P2Options {
    P2Options {
        rel_tol: p2_rel_tol(sc),
        exact_pricing: ExactPricing::ForRatesOnly,
        ..P2Options::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p2_tolerance_is_a_thousandth_of_the_alternations() {
        // solver.tolerance 1e-3 (the default): P2 to 1e-6; 1e-1 would give
        // 1e-4, clamped to 1e-5; 1e-6 would give 1e-9, clamped to 1e-7.
        let mut sc = crate::scenario::bundled("paper-fig3");
        sc.solver.tolerance = 1e-3;
        assert!((p2_rel_tol(&sc) - 1e-6).abs() < 1e-18);
        sc.solver.tolerance = 1e-1;
        assert_eq!(p2_rel_tol(&sc), 1e-5);
        sc.solver.tolerance = 1e-6;
        assert_eq!(p2_rel_tol(&sc), 1e-7);
    }
}
