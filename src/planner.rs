//! The schemes: each runs the optimiser on a scenario and hands the decision
//! to [`finish_plan`], so every figure of the plan comes from the exact
//! evaluator. A scheme whose plan the evaluator rejects is an error, never a
//! written plan.

use std::time::Instant;

use crate::error::{Error, Result};
use crate::evaluate::{finish_plan, Decision, Evaluation};
use crate::optimize::beamforming::{solve_p2, P2Options, P2Result};
use crate::optimize::heuristic::{heuristic_decision, Via};
use crate::plan::{Iteration, Plan, SolveReport};
use crate::scenario::Scenario;

/// Progress callback: one line per solver step (the CLI prints them on stderr).
pub type Progress<'a> = &'a dyn Fn(&str);

/// The solve report of a P2 result.
pub fn p2_report(r: &P2Result) -> SolveReport {
    let mut notes = vec![format!(
        "P2: {} SCA round(s), {} PSD cones after the presolve, {:.2} s",
        r.rounds.len(),
        r.n_psd_cones,
        r.seconds
    )];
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
        notes,
    }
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

/// The heuristic scheme: shortest path via the targets, hover, cruise
/// (optimize::heuristic), with P2-optimised beamformers and schedule on that
/// fixed trajectory.
pub fn plan_heuristic(sc: &Scenario, progress: Progress) -> Result<Plan> {
    let t0 = Instant::now();
    let d = heuristic_decision(sc, Via::Targets)?;
    let (mrt, _) = finish_checked(sc, "heuristic", &d)?;
    progress(&format!(
        "heuristic trajectory, maximum-ratio beams: {:.4} W",
        mrt.average_power_w
    ));
    let p2 = solve_p2(sc, &d, &P2Options::default())?;
    let mut iterations = vec![Iteration {
        objective_w: mrt.average_power_w,
        seconds: t0.elapsed().as_secs_f64(),
        step: Some("heuristic trajectory, maximum-ratio beams".into()),
        accepted: Some(true),
    }];
    for (i, r) in p2.rounds.iter().enumerate() {
        progress(&format!(
            "P2 round {}: {:.6} W ({} solver iterations, {:.2} s)",
            i + 1,
            r.objective_w,
            r.solver_iterations,
            r.seconds
        ));
    }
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
