//! The paper's proposed scheme: Algorithm 1 (P2 and P4 alternated) from the
//! best initial point, the next one if it fails from that; and never above
//! baseline 2's plan (Algorithm 1 from it where it is lower).

use std::time::Instant;

use crate::error::{Error, Result};
use crate::observe::{Event, Observer, Recovery};
use crate::optimize::p4::P4Options;
use crate::plan::Plan;
use crate::planner::alternation::alternating_optimisation;
use crate::planner::baseline2::plan_baseline2;
use crate::planner::common::{decision_of_plan, finish_checked, unless_cancelled};
use crate::planner::initial::initial_candidates;
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// The paper's proposed scheme (Algorithm 1) from the best initial point.
/// If Algorithm 1 fails from it (a P2 that no solver setting brings to
/// Solved), the next initial point, and the plan's report says so; every
/// initial point tried is reported as an [`Event::Candidate`].
///
/// Never worse than baseline 2: its plan costs no solve (one evaluation),
/// so it is always made, and where it is below Algorithm 1's (or Algorithm
/// 1 found nothing) Algorithm 1 runs again from it and the lower plan is
/// kept ([`not_above`]). Baseline 1 costs a whole alternation of its own,
/// so only `best` runs it (see [`crate::planner::best`]).
pub fn plan_proposed(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
    let t0 = Instant::now();
    let a1 = match algorithm1(sc, observer) {
        Err(e) => Err(unless_cancelled(observer, e)?),
        ok => ok,
    };
    let b2 = match plan_baseline2(sc, observer) {
        Err(e) => Err(unless_cancelled(observer, e)?),
        ok => ok,
    };
    let mut plan = not_above(sc, a1, b2, Scheme::Baseline2, observer)?;
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// The lower of `current` (Algorithm 1's result) and Algorithm 1 from the
/// `baseline`'s plan, run only when that plan is below `current` or
/// `current` failed; if Algorithm 1 fails from it too, the baseline's plan
/// itself (feasible: the evaluator accepted it) under the proposed name.
/// Reports [`Recovery::FromBaseline`] when it runs.
pub fn not_above(
    sc: &Scenario,
    current: Result<Plan>,
    baseline: Result<Plan>,
    which: Scheme,
    observer: &dyn Observer,
) -> Result<Plan> {
    let b = match (&current, baseline) {
        (_, Err(_)) => return current,
        (Ok(c), Ok(b)) if c.average_power_w <= b.average_power_w => return current,
        (_, Ok(b)) => b,
    };
    observer.observe(&Event::Recovered {
        scheme: Scheme::Proposed,
        recovery: Recovery::FromBaseline { baseline: which },
        cause: current.as_ref().err().map(ToString::to_string),
    });
    let start = decision_of_plan(sc, &b)?;
    let run = alternating_optimisation(
        sc,
        &start,
        Scheme::Proposed,
        &P4Options::default(),
        observer,
    );
    let from_b = match run {
        Ok(run) => {
            let (mut plan, _) = finish_checked(sc, "proposed", &run.decision)?;
            let mut report = run.report;
            report.notes.insert(0, format!("Algorithm 1 from {which}'s plan ({:.4} W), which was below Algorithm 1 from its own initial points ({})", b.average_power_w, outcome(&current)));
            plan.iterations = run.iterations;
            plan.report = Some(report);
            plan
        }
        Err(e) => {
            let e = unless_cancelled(observer, e)?;
            let mut plan = b;
            plan.scheme = "proposed".into();
            let report = plan.report.get_or_insert_with(Default::default);
            report.notes.insert(0, format!("{which}'s plan: Algorithm 1 from its own initial points ({}) and from this plan ({e}) found nothing lower", outcome(&current)));
            plan
        }
    };
    Ok(match current {
        Ok(c) if c.average_power_w <= from_b.average_power_w => c,
        _ => from_b,
    })
}

/// "129.8474 W" or the error, for the notes.
fn outcome(r: &Result<Plan>) -> String {
    match r {
        Ok(p) => format!("{:.4} W", p.average_power_w),
        Err(e) => e.to_string(),
    }
}

/// Algorithm 1 from the best initial point, the next one if it fails.
fn algorithm1(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
    let t0 = Instant::now();
    let mut first_err = None;
    let mut failed = Vec::new();
    let candidates = initial_candidates(sc, observer)?;
    let total = candidates.len();
    for (index, init) in candidates.into_iter().enumerate() {
        let run = alternating_optimisation(
            sc,
            &init.decision,
            Scheme::Proposed,
            &P4Options::default(),
            observer,
        );
        match run {
            Ok(run) => {
                let (mut plan, _) = finish_checked(sc, "proposed", &run.decision)?;
                let mut report = run.report;
                report.notes.insert(
                    0,
                    "Algorithm 1: P2 (SDR, big-M, SCA) and P4 (trust-region SCA) alternated".into(),
                );
                report.notes.insert(1, init.note);
                report.notes.extend(failed);
                plan.iterations = run.iterations;
                plan.report = Some(report);
                plan.solve_seconds = t0.elapsed().as_secs_f64();
                observer.observe(&Event::Candidate {
                    index: index + 1,
                    total,
                    objective_w: Some(plan.average_power_w),
                });
                return Ok(plan);
            }
            Err(e) => {
                let e = unless_cancelled(observer, e)?;
                observer.observe(&Event::Recovered {
                    scheme: Scheme::Proposed,
                    recovery: Recovery::NextInitialPoint,
                    cause: Some(e.to_string()),
                });
                observer.observe(&Event::Candidate {
                    index: index + 1,
                    total,
                    objective_w: None,
                });
                failed.push(format!(
                    "Algorithm 1 failed from an initial point ({}): {e}",
                    init.note
                ));
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| Error::Internal("no initial point".into())))
}
