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
use crate::observe::checkpoint;
use crate::observe::{Event, Observer, Phase};
use crate::plan::Plan;
use crate::planner::common::unless_cancelled;
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// Plans `scheme` on the scenario, reporting to `observer` (and stopping
/// when it asks: the result is then the cancelled solve's error). A
/// feasible plan ends with [`Event::Finished`].
///
/// Infeasibility is a claim about every plan (`shared/spec/cli.md`, exit 3):
/// it is made only with the lower bound's proof ([`crate::bound`]), checked
/// first (cheap next to any scheme). A scheme whose search finds nothing
/// ([`Error::NotFound`]) on a scenario the bound does not prove infeasible
/// ends with [`Error::NoPlanFound`] (exit 1).
pub fn plan(sc: &Scenario, scheme: Scheme, observer: &dyn Observer) -> Result<Plan> {
    checkpoint(observer)?;
    if let Some(proof) = infeasibility_proof(sc) {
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
        Err(e) => Err(match unless_cancelled(observer, e)? {
            Error::NotFound(reason) => Error::NoPlanFound { scheme, reason },
            other => other,
        }),
    }
}

/// The lower bound's proof that no plan of `sc` is feasible, if it has one
/// (a target out of reach or needing more than N_s^max sensing slots, a rate
/// no slot schedule reaches, a path too long for the slots, …).
pub fn infeasibility_proof(sc: &Scenario) -> Option<String> {
    crate::bound::lower_bound(sc).infeasible
}
