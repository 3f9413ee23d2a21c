//! The heuristic scheme: the heuristic's trajectory (shortest path via the
//! targets, hover, cruise) with P2-optimised beamformers and schedule.

use std::time::Instant;

use crate::error::Result;
use crate::observe::{Event, Observer};
use crate::optimize::heuristic::{heuristic_decision, Via};
use crate::optimize::p2::{solve_p2, P2Options};
use crate::plan::{Iteration, Plan};
use crate::planner::common::{finish_checked, p2_report};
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
    let p2 = solve_p2(sc, &d, &P2Options::default(), observer)?;
    let mut iterations = vec![Iteration {
        objective_w: mrt.average_power_w,
        seconds: t0.elapsed().as_secs_f64(),
        step: Some("heuristic trajectory, maximum-ratio beams".into()),
        accepted: Some(true),
    }];
    let (mut plan, _) = finish_checked(sc, "heuristic", &p2.decision)?;
    let mut report = p2_report(&p2);
    report.notes.insert(
        0,
        "heuristic trajectory via the targets (shortest order), beamformers and sensing schedule from P2 on that trajectory".into(),
    );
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
        accepted: Some(true),
    });
    plan.iterations = iterations;
    plan.report = Some(report);
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}
