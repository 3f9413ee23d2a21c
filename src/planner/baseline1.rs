//! Baseline 1 (Section IV, erratum 10): the minimum-distance path through
//! every user and every target, kept fixed as a polyline; Algorithm 1's
//! alternation with P4 restricted to that polyline.

use std::time::Instant;

use crate::decision::Decision;
use crate::error::{Error, Result};
use crate::model::horizontal_distance;
use crate::observe::{Event, Observer, Recovery};
use crate::optimize::geometry::distance_to_path;
use crate::optimize::heuristic::{heuristic_decision, heuristic_path, Via};
use crate::optimize::p4::{solve_p4, P4Options};
use crate::plan::{Iteration, Plan, SolveReport};
use crate::planner::alternation::alternating_optimisation;
use crate::planner::common::finish_checked;
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// Baseline 1's fixed path (Section IV, erratum 10): the heuristic's
/// polyline through every target and every user in the shortest order
/// ([`heuristic_path`]), a point repeating its predecessor dropped.
pub fn baseline1_path(sc: &Scenario) -> Result<Vec<[f64; 2]>> {
    let mut path = heuristic_path(sc, Via::UsersAndTargets)?;
    path.dedup_by(|b, a| horizontal_distance(*a, *b) <= 1e-9);
    if path.len() == 1 {
        // Start = end and nothing in between: a one-point path.
        path.push(sc.mission.end);
    }
    Ok(path)
}

const HEAD: &str = "baseline 1: minimum-distance polyline through every user and target (fixed); P2 (beamformers, sensing schedule) alternated with P4 restricted to the polyline (speed profile along its arc length), from the heuristic's trapezoid speed profile";

/// Baseline 1 (Section IV, erratum 10): the minimum-distance path through
/// every user and every target, kept fixed as a polyline; Algorithm 1's
/// alternation of P2 (beamformers, sensing schedule) and P4 restricted to
/// that polyline (each waypoint on its segment: the speed profile along the
/// path's arc length is the free variable, with the same C9, C10 and
/// propulsion model), from the heuristic's trapezoid speed profile. If P2
/// fails, the maximum-ratio beams stay and only P4 on the path runs.
pub fn plan_baseline1(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
    let t0 = Instant::now();
    let d = heuristic_decision(sc, Via::UsersAndTargets)?;
    let path = baseline1_path(sc)?;
    if let Some(i) = d
        .positions
        .iter()
        .position(|&q| distance_to_path(&path, q) > 1e-6)
    {
        return Err(Error::Internal(format!(
            "baseline1: the heuristic's waypoint {i} is off its own path"
        )));
    }
    observer.observe(&Event::PathFixed {
        scheme: Scheme::Baseline1,
        vertices: path.len(),
    });
    let p4 = P4Options {
        path: Some(path),
        ..P4Options::default()
    };
    let (d, iterations, mut report) =
        match alternating_optimisation(sc, &d, Scheme::Baseline1, &p4, observer) {
            Ok(run) => (run.decision, run.iterations, run.report),
            Err(Error::Solver(failure)) => {
                maximum_ratio_fallback(sc, &d, &p4, &failure.to_string(), t0, observer)?
            }
            Err(e) => return Err(e),
        };
    let (mut plan, _) = finish_checked(sc, "baseline1", &d)?;
    report.notes.insert(0, HEAD.into());
    plan.iterations = iterations;
    plan.report = Some(report);
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// P2 failed with `msg`: reported, not hidden; the maximum-ratio beams stay
/// and only the speed profile is optimised (P4 on the path).
fn maximum_ratio_fallback(
    sc: &Scenario,
    d: &Decision,
    p4: &P4Options,
    msg: &str,
    t0: Instant,
    observer: &dyn Observer,
) -> Result<(Decision, Vec<Iteration>, SolveReport)> {
    observer.observe(&Event::Recovered {
        scheme: Scheme::Baseline1,
        recovery: Recovery::MaximumRatioBeams,
        cause: Some(msg.to_string()),
    });
    let (mrt, _) = finish_checked(sc, "baseline1", d)?;
    let r4 = solve_p4(sc, d, mrt.average_power_w, p4, observer)?;
    let iterations = vec![
        Iteration {
            objective_w: mrt.average_power_w,
            seconds: 0.0,
            step: Some("fixed path, maximum-ratio beams".into()),
            accepted: Some(true),
        },
        Iteration {
            objective_w: r4.objective_w,
            seconds: t0.elapsed().as_secs_f64(),
            step: Some("P4 on the path".into()),
            accepted: Some(true),
        },
    ];
    let report = SolveReport {
        solver_statuses: vec![msg.to_string()],
        notes: vec![format!(
            "P2 failed ({msg}); the beams are the heuristic's maximum-ratio beams, the speed profile P4's on the path"
        )],
        ..SolveReport::default()
    };
    Ok((r4.decision, iterations, report))
}
