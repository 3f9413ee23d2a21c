//! The paper's proposed scheme: Algorithm 1 (P2 and P4 alternated) from the
//! best initial point, the next one if it fails from that.

use std::time::Instant;

use crate::error::{Error, Result};
use crate::observe::{Event, Observer, Recovery};
use crate::optimize::p4::P4Options;
use crate::plan::Plan;
use crate::planner::alternation::alternating_optimisation;
use crate::planner::common::{finish_checked, unless_cancelled};
use crate::planner::initial::initial_candidates;
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// The paper's proposed scheme (Algorithm 1) from the best initial point.
/// If Algorithm 1 fails from it (a P2 that no solver setting brings to
/// Solved), the next initial point, and the plan's report says so; every
/// initial point tried is reported as an [`Event::Candidate`].
pub fn plan_proposed(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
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
