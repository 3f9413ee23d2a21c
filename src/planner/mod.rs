//! The schemes: each runs the optimiser on a scenario and hands the decision
//! to [`finish_plan`](crate::decision::finish_plan), so every figure of the
//! plan comes from the exact evaluator. A scheme whose plan the evaluator
//! rejects is an error, never a written plan; a cancelled solve is the
//! cancelled error, never a partial plan.
//!
//! [`plan`] dispatches a [`Scheme`] to its function: [`proposed`]
//! (Algorithm 1 from the best of the [`initial`] points, through
//! [`alternation`]), [`baseline1`], [`baseline2`], [`heuristic`] and
//! [`best`]; [`common`] holds what they share.

pub mod alternation;
pub mod baseline1;
pub mod baseline2;
pub mod best;
pub mod common;
pub mod heuristic;
pub mod initial;
pub mod proposed;

#[cfg(test)]
mod tests;

use crate::error::{Error, Result};
use crate::observe::{Event, Observer, Phase};
use crate::optimize::cancel::checkpoint;
use crate::plan::Plan;
use crate::planner::common::unless_cancelled;
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// Plans `scheme` on the scenario, reporting to `observer` (and stopping
/// when it asks: the result is then the cancelled solve's error). A
/// feasible plan ends with [`Event::Finished`].
///
/// The cheap infeasibility proofs ([`crate::bound::quick_infeasibility`]:
/// E > N, Σ n_e > N, a path out of reach) come first, before any scheme's
/// search, so an obviously infeasible scenario ends at once.
pub fn plan(sc: &Scenario, scheme: Scheme, observer: &dyn Observer) -> Result<Plan> {
    checkpoint(observer)?;
    if let Some(proof) = crate::bound::quick_infeasibility(sc) {
        return Err(Error::Infeasible(proof));
    }
    observer.observe(&Event::PhaseStarted {
        scheme,
        phase: Phase::InitialPoint,
    });
    let result = match scheme {
        Scheme::Proposed => proposed::plan_proposed(sc, observer),
        Scheme::Baseline1 => baseline1::plan_baseline1(sc, observer),
        Scheme::Baseline2 => baseline2::plan_baseline2(sc, observer),
        Scheme::Heuristic => heuristic::plan_heuristic(sc, observer),
        Scheme::Best => best::plan_best(sc, observer),
    };
    match result {
        Ok(plan) => {
            observer.observe(&Event::Finished {
                scheme,
                objective_w: plan.average_power_w,
            });
            Ok(plan)
        }
        Err(e) => Err(unless_cancelled(observer, e)?),
    }
}
