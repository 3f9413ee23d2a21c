//! The heuristic scheme: the heuristic's trajectory (shortest path via the
//! targets, hover, cruise) with P2-optimised beamformers and schedule. The
//! maximum-ratio plan on that trajectory is feasible by construction, so
//! when P2 fails on it (a solver status other than Solved, or beams the
//! evaluator rejects: with a C3 tolerance of 1e-9 the interior point's
//! accuracy is coarser than the C3 ball) the scheme keeps the maximum-ratio
//! plan and says why in the report, instead of failing.

use std::time::Instant;

use crate::decision::finish_plan;
use crate::error::{Error, Result};
use crate::observe::{Event, Observer};
use crate::optimize::heuristic::{heuristic_decision, Via};
use crate::optimize::p2::solve_p2;
use crate::plan::{Iteration, Plan, SolveReport};
use crate::planner::common::{finish_checked, p2_report, planning_p2_options, unless_cancelled};
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// The heuristic scheme: shortest path via the targets, hover, cruise
/// (optimize::heuristic), with P2-optimised beamformers and schedule on that
/// fixed trajectory. Reports the maximum-ratio plan as
/// [`Event::InitialPoint`] and P2's rounds as [`Event::ScaRound`].
pub fn plan_heuristic(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
    let t0 = Instant::now();
    let d = heuristic_decision(sc, Via::Targets)?;
    let (mrt, _) = finish_checked(sc, "heuristic", &d)?;
    observer.observe(&Event::InitialPoint {
        scheme: Scheme::Heuristic,
        objective_w: mrt.average_power_w,
    });
    let mut iterations = vec![Iteration {
        objective_w: mrt.average_power_w,
        seconds: t0.elapsed().as_secs_f64(),
        step: Some("heuristic trajectory, maximum-ratio beams".into()),
        accepted: Some(true),
    }];
    let p2 = p2_plan(sc, &d, observer)?;
    let p2_ok = p2.is_ok();
    let (mut plan, mut report) = match p2 {
        Ok(done) => done,
        Err(why) => {
            let report = SolveReport {
                notes: vec![format!(
                    "heuristic trajectory via the targets (shortest order) with maximum-ratio beams: \
                     P2 on that trajectory gave no usable plan ({why})"
                )],
                ..SolveReport::default()
            };
            (mrt.clone(), report)
        }
    };
    // P2 minimises the relaxed objective; keep the maximum-ratio beams if the
    // extracted ones happen to be worse (never on the bundled scenarios).
    if plan.average_power_w > mrt.average_power_w {
        report.notes.push(format!(
            "P2's beams ({:.6} W) were not better than maximum-ratio beams; kept those",
            plan.average_power_w
        ));
        plan = mrt;
    }
    iterations.push(Iteration {
        objective_w: plan.average_power_w,
        seconds: t0.elapsed().as_secs_f64(),
        step: Some("P2 (beamformers, sensing schedule)".into()),
        accepted: Some(p2_ok),
    });
    plan.iterations = iterations;
    plan.report = Some(report);
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// P2 on the heuristic's decision `d` and its plan with the report, or
/// (`Ok(Err(why))`) why P2 gave no plan the evaluator accepts: a solver
/// failure, an infeasible P2 form (not a proof about the scenario: the
/// maximum-ratio plan on the same trajectory is feasible), or beams that
/// violate a constraint. A cancellation is the error.
fn p2_plan(
    sc: &Scenario,
    d: &crate::decision::Decision,
    observer: &dyn Observer,
) -> Result<std::result::Result<(Plan, SolveReport), String>> {
    let p2 = match solve_p2(sc, d, &planning_p2_options(sc), observer) {
        Ok(p2) => p2,
        Err(e) => {
            return match unless_cancelled(observer, e)? {
                e @ (Error::Solver(_) | Error::NotFound(_) | Error::Infeasible(_)) => {
                    Ok(Err(e.to_string()))
                }
                e => Err(e),
            }
        }
    };
    let (plan, ev) = finish_plan(sc, "heuristic", &p2.decision)?;
    if !ev.feasible() {
        return Ok(Err(format!(
            "its beams violate {}",
            plan.violations.join("; ")
        )));
    }
    let mut report = p2_report(&p2);
    report.notes.insert(
        0,
        "heuristic trajectory via the targets (shortest order), beamformers and sensing schedule from P2 on that trajectory".into(),
    );
    Ok(Ok((plan, report)))
}
