//! P4's trust-region SCA loop: solve the convex problem around the current
//! plan, judge the candidate by the exact evaluator, accept it only if it
//! is feasible and not worse; grow the trust region after an accepted step,
//! halve it after a rejected one.

use std::time::Instant;

use crate::decision::{finish_plan, Decision};
use crate::error::Result;
use crate::observe::checkpoint;
use crate::observe::{Event, Observer};
use crate::optimize::p4::build::{build_p4, decision_of};
use crate::optimize::p4::options::P4Options;
use crate::optimize::p4::outcome::{P4Result, P4Step, StepOutcome};
use crate::optimize::termination::Termination;
use crate::scenario::Scenario;

/// Solves P4 by trust-region SCA from `d`, whose exact objective is `obj`.
/// Reports every step as [`Event::P4Step`] and stops with the cancelled
/// solve's error when `observer` asks (checked before every step).
pub fn solve_p4(
    sc: &Scenario,
    d: &Decision,
    obj: f64,
    opts: &P4Options,
    observer: &dyn Observer,
) -> Result<P4Result> {
    let mut cur = d.clone();
    let mut cur_obj = obj;
    let mut rho = opts.trust_radius_m;
    let mut steps = Vec::new();
    let mut termination = Termination::RoundLimit;
    for _ in 0..opts.max_steps {
        if rho < opts.min_radius_m {
            termination = Termination::Stalled;
            break;
        }
        checkpoint(observer)?;
        let t0 = Instant::now();
        let (candidate, outcome, solver_seconds) = trial(sc, &cur, cur_obj, rho, opts);
        let step = P4Step {
            outcome,
            trust_radius_m: rho,
            seconds: t0.elapsed().as_secs_f64(),
            solver_seconds,
        };
        observer.observe(&Event::P4Step {
            step: steps.len() + 1,
            trust_radius_m: rho,
            objective_w: step.objective_w(),
            accepted: step.accepted(),
        });
        let accepted = match (&step.outcome, candidate) {
            (
                StepOutcome::Accepted {
                    objective_w,
                    gain_w,
                },
                Some(cand),
            ) => {
                cur = cand;
                cur_obj = *objective_w;
                Some(*gain_w)
            }
            _ => None,
        };
        steps.push(step);
        match accepted {
            Some(gain) if gain <= opts.rel_tol * cur_obj => {
                termination = Termination::Converged;
                break;
            }
            Some(_) => rho = (rho * 1.5).min(4.0 * opts.trust_radius_m),
            None => rho *= 0.5,
        }
    }
    Ok(P4Result {
        decision: cur,
        objective_w: cur_obj,
        steps,
        termination,
    })
}

/// One trust-region step around `cur` (exact objective `cur_obj`): the
/// candidate (when accepted), the step's outcome and Clarabel's time.
fn trial(
    sc: &Scenario,
    cur: &Decision,
    cur_obj: f64,
    rho: f64,
    opts: &P4Options,
) -> (Option<Decision>, StepOutcome, f64) {
    let (prob, vars) = build_p4(sc, cur, rho, opts.path.as_deref());
    let sol = match prob.solve("P4", &opts.settings) {
        Ok(sol) => sol,
        Err(failure) => {
            let failure = std::sync::Arc::new(failure);
            return (None, StepOutcome::SolverFailed { failure }, 0.0);
        }
    };
    let solver_seconds = sol.seconds + sol.failed_seconds;
    let cand = decision_of(sc, cur, &vars, &sol.x);
    let outcome = match finish_plan(sc, "p4", &cand) {
        Err(e) => StepOutcome::EvaluationFailed {
            message: e.to_string(),
        },
        // Feasible: no violation.
        Ok((plan, ev)) => match ev.violations.first() {
            Some(v) => StepOutcome::Infeasible {
                violation: v.clone(),
            },
            None if plan.average_power_w <= cur_obj => StepOutcome::Accepted {
                objective_w: plan.average_power_w,
                gain_w: cur_obj - plan.average_power_w,
            },
            None => StepOutcome::Worse {
                objective_w: plan.average_power_w,
            },
        },
    };
    let cand = outcome.accepted().then_some(cand);
    (cand, outcome, solver_seconds)
}
