//! The schemes: each runs the optimiser on a scenario and hands the decision
//! to [`finish_plan`], so every figure of the plan comes from the exact
//! evaluator. A scheme whose plan the evaluator rejects is an error, never a
//! written plan.

use std::time::Instant;

use crate::error::{Error, Result};
use crate::decision::{finish_plan, Decision};
use crate::evaluate::Evaluation;
use crate::model::horizontal_distance;
use crate::model::power::min_power_speed;
use crate::model::power::propulsion_power;
use crate::optimize::arcs::lengthen;
use crate::optimize::p2::{solve_p2, P2Options, P2Result};
use crate::optimize::heuristic::{
    decision_of_trajectory, heuristic_decision, heuristic_path, heuristic_trajectory,
    heuristic_trajectory_with, shortest_order, Choice, Trajectory, Via,
};
use crate::optimize::trajectory::{project_on_segment, solve_p4, P4Options};
use crate::optimize::zero_forcing::zf_beams;
use crate::plan::{Iteration, Plan, SolveReport};
use crate::scenario::Scenario;

/// Progress callback: one line per solver step (the CLI prints them on stderr).
pub type Progress<'a> = &'a (dyn Fn(&str) + Sync);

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

fn add_solver_seconds(report: &mut SolveReport, s: f64) {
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
    let p2 = solve_p2(sc, &d, &P2Options::default(), &crate::observe::Silent)?;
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

/// Extra rate (relative) that P2 gives the users before P4, so that P4 has
/// room to move the trajectory (see [`alternating_optimisation`]).
pub const RATE_ROOM: f64 = 0.1;

/// One alternating-optimisation run from an initial decision (Algorithm 1,
/// and baseline 1 with `p4.path` set): P2 on the trajectory, then rounds of
/// P4 (trust-region SCA with the options `p4`) and P2 until
/// the objective improves by less than `solver.tolerance` relative or
/// `solver.max_iterations` rounds. Every recorded objective is the exact
/// evaluator's, of a feasible plan, and the sequence is non-increasing: a
/// P2 or P4 result that is worse than the current plan is not taken.
pub fn alternating_optimisation(
    sc: &Scenario,
    init: &Decision,
    label: &str,
    p4: &P4Options,
    progress: Progress,
) -> Result<(Decision, Vec<Iteration>, SolveReport)> {
    let t0 = Instant::now();
    let tol = sc.solver.tolerance;
    let mut iterations = Vec::new();
    let (p0, _) = finish_checked(sc, label, init)?;
    let mut best = init.clone();
    let mut best_obj = p0.average_power_w;
    iterations.push(Iteration {
        objective_w: best_obj,
        seconds: t0.elapsed().as_secs_f64(),
        step: Some("initial point".into()),
        accepted: Some(true),
    });
    progress(&format!("{label}: initial point {best_obj:.4} W"));
    let mut report = SolveReport::default();
    let p2_step = |d: &Decision,
                   best: &mut Decision,
                   best_obj: &mut f64,
                   iterations: &mut Vec<Iteration>,
                   report: &mut SolveReport,
                   round: usize|
     -> Result<()> {
        let p2_opts = P2Options {
            min_gain_w: 1e-6 * *best_obj,
            ..P2Options::default()
        };
        let r = solve_p2(sc, d, &p2_opts, &crate::observe::Silent)?;
        add_solver_seconds(report, p2_solver_seconds(&r));
        let (plan, ev) = finish_plan(sc, label, &r.decision)?;
        let ok = ev.feasible() && plan.average_power_w <= *best_obj;
        progress(&format!(
            "{label} round {round}: P2 {:.4} W ({} SCA rounds, {:.1} s) {}",
            plan.average_power_w,
            r.rounds.len(),
            r.seconds,
            if ok { "accepted" } else { "rejected" }
        ));
        iterations.push(Iteration {
            objective_w: if ok { plan.average_power_w } else { *best_obj },
            seconds: t0.elapsed().as_secs_f64(),
            step: Some(format!(
                "round {round}: P2 {}",
                if ok {
                    "accepted".to_string()
                } else if !ev.feasible() {
                    format!("rejected (infeasible: {})", plan.violations.join("; "))
                } else {
                    format!("rejected ({:.6} W is worse)", plan.average_power_w)
                }
            )),
            accepted: Some(ok),
        });
        report
            .solver_statuses
            .extend(r.rounds.iter().map(|_| "Solved".to_string()));
        if ok {
            *best = r.decision.clone();
            *best_obj = plan.average_power_w;
            let rep = p2_report(&r);
            report.rank_one_worst_ratio = rep.rank_one_worst_ratio;
            report.raw_rank_one_worst_ratio = rep.raw_rank_one_worst_ratio;
            report.randomised_slots = rep.randomised_slots;
        }
        Ok(())
    };
    p2_step(
        init,
        &mut best,
        &mut best_obj,
        &mut iterations,
        &mut report,
        0,
    )?;
    let mut rounds = 0;
    for round in 1..=sc.solver.max_iterations.max(1) as usize {
        rounds = round;
        let before = best_obj;
        // P4 with fixed beams cannot lower any user's rate, and P2 leaves
        // every rate exactly at its target: the trajectory would be frozen.
        // So P4 starts from beams that P2 made for RATE_ROOM more rate
        // (transmit power is ~1e-4 of the objective here); the P4 result is
        // taken only if its exact objective beats the current plan.
        let roomy = solve_p2(
            sc,
            &best,
            &P2Options {
                rate_scale: 1.0 + RATE_ROOM,
                // Only P4's starting point: one SCA round is enough.
                max_rounds: 1,
                ..P2Options::default()
            },
            &crate::observe::Silent,
        )
        .map_err(|e| tracing::debug!("roomy P2 failed: {e}"))
        .ok()
        .inspect(|r| add_solver_seconds(&mut report, p2_solver_seconds(r)))
        .and_then(|r| {
            let (plan, ev) = finish_plan(sc, label, &r.decision).ok()?;
            tracing::debug!(objective = plan.average_power_w, feasible = ev.feasible(), rates = ?plan.users.iter().map(|u| u.rate_bps_hz).collect::<Vec<_>>(), "roomy P2");
            ev.feasible().then_some((r.decision, plan.average_power_w))
        });
        let (start, start_obj) = roomy.unwrap_or_else(|| (best.clone(), best_obj));
        let r4 = solve_p4(sc, &start, start_obj, p4)?;
        add_solver_seconds(&mut report, r4.steps.iter().map(|s| s.solver_seconds).sum());
        let accepted = r4.steps.iter().filter(|s| s.accepted).count();
        let better = r4.objective_w < best_obj;
        progress(&format!(
            "{label} round {round}: P4 {:.4} W ({} of {} steps accepted) {}",
            r4.objective_w,
            accepted,
            r4.steps.len(),
            if better { "accepted" } else { "rejected" }
        ));
        for s in &r4.steps {
            tracing::debug!(rho = s.trust_radius_m, objective = ?s.objective_w, accepted = s.accepted, note = %s.note, "P4 step");
            report.solver_statuses.push(if s.note.contains("status") {
                s.note.clone()
            } else {
                "Solved".into()
            });
        }
        iterations.push(Iteration {
            objective_w: if better { r4.objective_w } else { best_obj },
            seconds: t0.elapsed().as_secs_f64(),
            step: Some(format!(
                "round {round}: P4, {accepted} of {} trust-region steps accepted, {}",
                r4.steps.len(),
                if better {
                    "accepted"
                } else {
                    "no better: rejected"
                }
            )),
            accepted: Some(better),
        });
        if !better {
            break;
        }
        best = r4.decision;
        best_obj = r4.objective_w;
        let d = best.clone();
        if let Err(e) = p2_step(
            &d,
            &mut best,
            &mut best_obj,
            &mut iterations,
            &mut report,
            round,
        ) {
            // The P4 plan is feasible and kept; a P2 that no solver setting
            // brings to Solved ends the alternation (reported, not hidden).
            progress(&format!(
                "{label} round {round}: P2 failed ({e}); keeping the P4 plan"
            ));
            report.notes.push(format!(
                "round {round}: P2 failed ({e}); the plan is round {round}'s P4 result"
            ));
            iterations.push(Iteration {
                objective_w: best_obj,
                seconds: t0.elapsed().as_secs_f64(),
                step: Some(format!("round {round}: P2 failed: {e}")),
                accepted: Some(false),
            });
            break;
        }
        if before - best_obj <= tol * best_obj {
            break;
        }
    }
    report.notes.push(format!(
        "{label}: {rounds} AO round(s), {:.4} W, {:.1} s",
        best_obj,
        t0.elapsed().as_secs_f64()
    ));
    Ok((best, iterations, report))
}

/// The heuristic trajectory with every leg lengthened into an arc flown at
/// up to `cruise` (optimize::arcs), with maximum-ratio beams; each arc bulges
/// towards the user nearest to its chord's midpoint (keeps the rates up).
pub fn arc_decision(sc: &Scenario, via: Via, cruise: f64) -> Result<Decision> {
    decision_of_trajectory(sc, arc_trajectory(sc, via, cruise)?)
}

/// The heuristic's legs lengthened into arcs flown near `cruise` (the
/// trajectory of [`arc_decision`], without its beams).
pub fn arc_trajectory(sc: &Scenario, via: Via, cruise: f64) -> Result<Trajectory> {
    let traj = heuristic_trajectory(sc, via)?;
    let side = nearest_user_side(sc);
    Ok(lengthen(
        &traj,
        cruise,
        sc.uav.a_max_mps2,
        sc.dt(),
        sc.mission.end,
        &side,
    ))
}

/// The side of each arc: towards the user nearest to its chord's midpoint
/// (keeps the rates up).
pub fn nearest_user_side(sc: &Scenario) -> impl Fn([f64; 2], [f64; 2]) -> bool + '_ {
    move |a: [f64; 2], b: [f64; 2]| {
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let d = |u: &[f64; 2]| (u[0] - mid[0]).powi(2) + (u[1] - mid[1]).powi(2);
        match sc
            .users
            .iter()
            .map(|u| u.position)
            .min_by(|p, q| d(p).total_cmp(&d(q)))
        {
            // Left of a→b when the cross product (b − a) × (u − a) is positive.
            Some(u) => (b[0] - a[0]) * (u[1] - a[1]) - (b[1] - a[1]) * (u[0] - a[0]) >= 0.0,
            None => true,
        }
    }
}

/// Algorithm 1's initial points (step 1, which the paper leaves open): the
/// straight-leg heuristic, the same legs lengthened into arcs flown near the
/// power-minimising speed, and the polyline through users and targets; best
/// first: (decision, true objective, note).
pub fn initial_candidates(
    sc: &Scenario,
    progress: Progress,
) -> Result<Vec<(Decision, f64, String)>> {
    let straight = heuristic_decision(sc, Via::Targets)?;
    let (ps, _) = finish_checked(sc, "initial", &straight)?;
    let (v_star, _) = min_power_speed(&sc.uav.rotor, sc.uav.v_max_mps);
    let feasible = |d: Decision| -> Option<(Decision, f64)> {
        let (p, ev) = finish_plan(sc, "initial", &d).ok()?;
        ev.feasible().then_some((d, p.average_power_w))
    };
    let mut out = vec![(
        straight,
        ps.average_power_w,
        "straight legs through the targets".to_string(),
    )];
    // Legs lengthened into arcs near the power-minimising speed.
    if let Some((d, w)) = arc_decision(sc, Via::Targets, v_star)
        .ok()
        .and_then(feasible)
    {
        out.push((
            d,
            w,
            format!("legs lengthened into arcs flown near {v_star:.2} m/s"),
        ));
    }
    // The polyline through the users as well (baseline 1's path): with
    // many targets the shortest path through the targets can leave legs
    // of very different speeds, and the longer path can cost less.
    if let Some((d, w)) = heuristic_decision(sc, Via::UsersAndTargets)
        .ok()
        .and_then(feasible)
    {
        out.push((
            d,
            w,
            "straight legs through the users and the targets".into(),
        ));
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    let tried: Vec<String> = out
        .iter()
        .map(|c| format!("{} {:.4} W", c.2, c.1))
        .collect();
    for c in out.iter_mut() {
        c.2 = format!(
            "initial point: {} ({:.4} W; candidates: {})",
            c.2,
            c.1,
            tried.join(", ")
        );
    }
    progress(&out[0].2);
    Ok(out)
}

/// The paper's proposed scheme (Algorithm 1) from the best initial point.
pub fn plan_proposed(sc: &Scenario, progress: Progress) -> Result<Plan> {
    let t0 = Instant::now();
    let mut first_err = None;
    let mut failed = Vec::new();
    // Best initial point first; if Algorithm 1 fails from it (a P2 that no
    // solver setting brings to Solved), the next one, and say so.
    for (init, _, note) in initial_candidates(sc, progress)? {
        match alternating_optimisation(sc, &init, "proposed", &P4Options::default(), progress) {
            Ok((d, iterations, mut report)) => {
                let (mut plan, _) = finish_checked(sc, "proposed", &d)?;
                report.notes.insert(
                    0,
                    "Algorithm 1: P2 (SDR, big-M, SCA) and P4 (trust-region SCA) alternated".into(),
                );
                report.notes.insert(1, note);
                report.notes.extend(failed);
                plan.iterations = iterations;
                plan.report = Some(report);
                plan.solve_seconds = t0.elapsed().as_secs_f64();
                return Ok(plan);
            }
            Err(e) => {
                progress(&format!(
                    "proposed: Algorithm 1 failed from this initial point: {e}"
                ));
                failed.push(format!(
                    "Algorithm 1 failed from an initial point ({note}): {e}"
                ));
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| Error::Internal("no initial point".into())))
}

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

/// Distance (m) from q to the polyline `path` (at least two vertices).
pub fn distance_to_path(path: &[[f64; 2]], q: [f64; 2]) -> f64 {
    path.windows(2)
        .map(|w| horizontal_distance(q, project_on_segment(q, w[0], w[1])))
        .fold(f64::INFINITY, f64::min)
}

/// Baseline 1 (Section IV, erratum 10): the minimum-distance path through
/// every user and every target, kept fixed as a polyline; Algorithm 1's
/// alternation of P2 (beamformers, sensing schedule) and P4 restricted to
/// that polyline (each waypoint on its segment: the speed profile along the
/// path's arc length is the free variable, with the same C9, C10 and
/// propulsion model), from the heuristic's trapezoid speed profile.
pub fn plan_baseline1(sc: &Scenario, progress: Progress) -> Result<Plan> {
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
    progress(&format!(
        "baseline1: fixed path via users and targets ({} vertices)",
        path.len()
    ));
    let p4 = P4Options {
        path: Some(path),
        ..P4Options::default()
    };
    let head = "baseline 1: minimum-distance polyline through every user and target (fixed); P2 (beamformers, sensing schedule) alternated with P4 restricted to the polyline (speed profile along its arc length), from the heuristic's trapezoid speed profile";
    let (d, iterations, mut report) = match alternating_optimisation(
        sc,
        &d,
        "baseline1",
        &p4,
        progress,
    ) {
        Ok(r) => r,
        Err(Error::Solver(msg)) => {
            // Reported, not hidden: the maximum-ratio beams stay and only
            // the speed profile is optimised.
            progress(&format!(
                "baseline1: {msg}; keeping maximum-ratio beams, P4 on the path"
            ));
            let (mrt, _) = finish_checked(sc, "baseline1", &d)?;
            let r4 = solve_p4(sc, &d, mrt.average_power_w, &p4)?;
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
            (r4.decision, iterations, report)
        }
        Err(e) => return Err(e),
    };
    let (mut plan, _) = finish_checked(sc, "baseline1", &d)?;
    report.notes.insert(0, head.into());
    progress(&format!("baseline1: {:.4} W", plan.average_power_w));
    plan.iterations = iterations;
    plan.report = Some(report);
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// Baseline 2 (Section IV), as read in the README: zero-forcing information
/// beams with water-filling power allocation and one dedicated sensing beam
/// (s sᴴ = R_d) in the sensing slots; every moving slot flown as close to
/// v_max as C9 allows (legs lengthened into arcs at v_max between the rest
/// points of the heuristic schedule; the evaluator keeps C9, so the ramps
/// from and to rest stay).
pub fn plan_baseline2(sc: &Scenario, progress: Progress) -> Result<Plan> {
    let t0 = Instant::now();
    // The arcs' trajectory with zero-forcing beams only (the heuristic's
    // maximum-ratio beams are not needed, and may not reach the rates at
    // v_max where zero-forcing does: scale-n300).
    let traj = arc_trajectory(sc, Via::Targets, sc.uav.v_max_mps)?;
    let (beams, sb) = zf_beams(sc, &traj.positions, &traj.sensing)?;
    let d = Decision {
        positions: traj.positions,
        velocities: traj.velocities,
        sensing: traj.sensing,
        beams,
        sensing_beams: sb,
    };
    let (mut plan, _) = finish_checked(sc, "baseline2", &d)?;
    progress(&format!(
        "baseline2: arcs at v_max, zero-forcing beams {:.4} W",
        plan.average_power_w
    ));
    plan.iterations = vec![Iteration {
        objective_w: plan.average_power_w,
        seconds: t0.elapsed().as_secs_f64(),
        step: Some("arcs at v_max, zero-forcing + water-filling, dedicated sensing beam".into()),
        accepted: Some(true),
    }];
    plan.report = Some(SolveReport {
        notes: vec!["baseline 2: legs lengthened into arcs flown at up to v_max (C9 kept), zero-forcing information beams with water-filling power allocation, dedicated sensing beam s = sqrt(P_d/M) a0 in sensing slots".into()],
        ..SolveReport::default()
    });
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// Average propulsion power of a trajectory (W): the outer search's ranking
/// (the transmit part is ~1e-4 of the objective and is left to P2).
fn propulsion_of(sc: &Scenario, traj: &Trajectory) -> f64 {
    traj.velocities
        .iter()
        .map(|v| propulsion_power(&sc.uav.rotor, (v[0] * v[0] + v[1] * v[1]).sqrt()))
        .sum::<f64>()
        / traj.velocities.len().max(1) as f64
}

/// All permutations of 0..n in lexicographic order (n ≤ 8 here).
fn permutations(n: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut p: Vec<usize> = (0..n).collect();
    loop {
        out.push(p.clone());
        // Next permutation (Narayana).
        let Some(i) = (0..n.saturating_sub(1)).rev().find(|&i| p[i] < p[i + 1]) else {
            return out;
        };
        let j = (i + 1..n).rev().find(|&j| p[j] > p[i]).expect("exists");
        p.swap(i, j);
        p[i + 1..].reverse();
    }
}

/// The outer search of `--scheme best` over what the paper's AO never
/// changes: the target order (every order for E ≤ 8, else pairwise swaps of
/// the shortest one), then each target's hover slot count (one more at a
/// time, C6 permitting), then when each hover starts (moving one slot at a
/// time between legs), each step kept when it lowers the trajectory's
/// propulsion. Returns the best choice and its propulsion.
pub fn search_choice(sc: &Scenario) -> Result<(Choice, f64)> {
    let eval = |c: &Choice| -> Option<f64> {
        heuristic_trajectory_with(sc, Via::Targets, c)
            .ok()
            .map(|t| propulsion_of(sc, &t))
    };
    let mut best = Choice::default();
    let mut best_w = match eval(&best) {
        Some(w) => w,
        // The default choice is the heuristic's: its own error says why.
        None => {
            return Err(heuristic_trajectory(sc, Via::Targets)
                .err()
                .unwrap_or_else(|| {
                    Error::Internal("heuristic trajectory without propulsion".into())
                }))
        }
    };
    let e = sc.e();
    let orders: Vec<Vec<usize>> = if e <= 8 {
        permutations(e)
    } else {
        let base = shortest_order(
            sc.mission.start,
            sc.mission.end,
            &sc.targets.iter().map(|t| t.position).collect::<Vec<_>>(),
        );
        let mut v = vec![base.clone()];
        for i in 0..e {
            for j in i + 1..e {
                let mut o = base.clone();
                o.swap(i, j);
                v.push(o);
            }
        }
        v
    };
    for o in orders {
        let c = Choice {
            order: Some(o),
            ..Choice::default()
        };
        if let Some(w) = eval(&c) {
            if w < best_w - 1e-9 {
                best_w = w;
                best = c;
            }
        }
    }
    for t in 0..e {
        loop {
            let mut c = best.clone();
            c.extra_hover.resize(e, 0);
            c.extra_hover[t] += 1;
            match eval(&c) {
                Some(w) if w < best_w - 1e-9 => {
                    best_w = w;
                    best = c;
                }
                _ => break,
            }
        }
    }
    let legs = e + 1;
    for _ in 0..200 {
        let mut step: Option<(Choice, f64)> = None;
        for from in 0..legs {
            for to in 0..legs {
                if from == to {
                    continue;
                }
                let mut c = best.clone();
                c.moves.push((from, to));
                if let Some(w) = eval(&c) {
                    if w < best_w - 1e-9 && step.as_ref().is_none_or(|s| w < s.1) {
                        step = Some((c, w));
                    }
                }
            }
        }
        match step {
            Some((c, w)) => {
                best = c;
                best_w = w;
            }
            None => break,
        }
    }
    Ok((best, best_w))
}

/// `--scheme best`: the outer search (issue 9) picks the discrete choices,
/// Algorithm 1 runs from them (straight legs or arcs, the better), and the
/// result is compared with the proposed scheme's: the better plan is kept,
/// so best is never worse than proposed.
pub fn plan_best(sc: &Scenario, progress: Progress) -> Result<Plan> {
    let t0 = Instant::now();
    let (choice, w) = search_choice(sc)?;
    progress(&format!(
        "best: outer search chose order {:?}, extra hover {:?}, {} slot move(s): propulsion {w:.4} W ({:.1} s)",
        choice.order,
        choice.extra_hover,
        choice.moves.len(),
        t0.elapsed().as_secs_f64()
    ));
    let default_traj = heuristic_trajectory(sc, Via::Targets)?;
    let chosen_traj = heuristic_trajectory_with(sc, Via::Targets, &choice)?;
    if chosen_traj == default_traj {
        progress("best: the search kept the heuristic's choices; Algorithm 1 from them is the proposed plan");
        let mut plan = plan_proposed(sc, progress)?;
        plan.scheme = "best".into();
        plan.solve_seconds = t0.elapsed().as_secs_f64();
        return Ok(plan);
    }
    // Algorithm 1 from the proposed initial point and from the searched one,
    // on both cores; the lower plan is kept.
    let (proposed, searched) = rayon::join(
        || plan_proposed(sc, progress),
        || -> Result<Plan> {
            let straight = decision_of_trajectory(sc, chosen_traj.clone())?;
            let (init, note) = better_of_straight_and_arcs(sc, straight, &choice, progress)?;
            let (d, iterations, mut report) =
                alternating_optimisation(sc, &init, "best", &P4Options::default(), progress)?;
            let (mut p, _) = finish_checked(sc, "best", &d)?;
            report.notes.insert(0, format!("outer search: order {:?}, extra hover slots {:?}, slot moves between legs {:?}", choice.order, choice.extra_hover, choice.moves));
            report.notes.insert(1, note);
            p.iterations = iterations;
            p.report = Some(report);
            Ok(p)
        },
    );
    let proposed = proposed?;
    let mut plan = match searched {
        Ok(p) if p.average_power_w <= proposed.average_power_w => p,
        Ok(_) => {
            progress(
                "best: the searched start ended above the proposed plan; kept the proposed plan",
            );
            proposed
        }
        Err(e) => {
            progress(&format!(
                "best: the searched start failed ({e}); kept the proposed plan"
            ));
            proposed
        }
    };
    plan.scheme = "best".into();
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// The straight decision or its legs lengthened into arcs near the
/// power-minimising speed, whichever has the lower true objective.
fn better_of_straight_and_arcs(
    sc: &Scenario,
    straight: Decision,
    choice: &Choice,
    progress: Progress,
) -> Result<(Decision, String)> {
    let (ps, _) = finish_checked(sc, "initial", &straight)?;
    let (v_star, _) = min_power_speed(&sc.uav.rotor, sc.uav.v_max_mps);
    let arc = heuristic_trajectory_with(sc, Via::Targets, choice)
        .ok()
        .map(|t| {
            lengthen(
                &t,
                v_star,
                sc.uav.a_max_mps2,
                sc.dt(),
                sc.mission.end,
                &nearest_user_side(sc),
            )
        })
        .and_then(|t| {
            let d = decision_of_trajectory(sc, t).ok()?;
            let (p, ev) = finish_plan(sc, "initial", &d).ok()?;
            ev.feasible().then_some((d, p.average_power_w))
        });
    match arc {
        Some((d, obj)) if obj < ps.average_power_w => {
            progress(&format!(
                "initial point: arcs ({obj:.4} W) beat straight legs ({:.4} W)",
                ps.average_power_w
            ));
            Ok((
                d,
                format!("initial point: arcs near {v_star:.2} m/s ({obj:.4} W)"),
            ))
        }
        _ => Ok((
            straight,
            format!("initial point: straight legs ({:.4} W)", ps.average_power_w),
        )),
    }
}
