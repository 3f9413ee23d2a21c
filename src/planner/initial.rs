//! Algorithm 1's initial points (step 1, which the paper leaves open): the
//! straight-leg heuristic, the same legs lengthened into arcs flown near the
//! power-minimising speed, and the polyline through users and targets; and
//! the arcs' trajectory that baseline 2 flies at v_max.

use nalgebra::Vector2;

use crate::decision::{finish_plan, Decision};
use crate::error::{Error, Result};
use crate::model::power::min_power_speed;
use crate::observe::{Event, InitialCandidate, InitialKind, Observer, Phase};
use crate::optimize::arcs::lengthen;
use crate::optimize::geometry::{is_left_of, vec2};
use crate::optimize::heuristic::{
    decision_of_trajectory, heuristic_decision, heuristic_trajectory, Trajectory, Via,
};
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// One initial point of Algorithm 1 with its exact objective.
#[derive(Debug, Clone)]
pub struct InitialPoint {
    /// The decision (trajectory, schedule, maximum-ratio beams).
    pub decision: Decision,
    /// How it was built and its average power.
    pub candidate: InitialCandidate,
    /// The plan's report note: the point and every candidate tried.
    pub note: String,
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
/// (keeps the rates up); left of a → b when there is no user.
pub fn nearest_user_side(sc: &Scenario) -> impl Fn([f64; 2], [f64; 2]) -> bool + '_ {
    move |a: [f64; 2], b: [f64; 2]| {
        let mid: Vector2<f64> = (vec2(a) + vec2(b)) * 0.5;
        let d = |u: &[f64; 2]| (vec2(*u) - mid).norm_squared();
        match sc
            .users
            .iter()
            .map(|u| u.position)
            .min_by(|p, q| d(p).total_cmp(&d(q)))
        {
            Some(u) => is_left_of(a, b, u),
            None => true,
        }
    }
}

/// Algorithm 1's initial points, best first (see the module docs); reports
/// them as [`Event::InitialCandidates`]. Each candidate whose construction
/// fails or whose plan the evaluator rejects is left out; when none is left
/// the error says what each one ran into ([`Error::NotFound`]: a search
/// result, not a proof about the scenario).
pub fn initial_candidates(sc: &Scenario, observer: &dyn Observer) -> Result<Vec<InitialPoint>> {
    let (v_star, _) = min_power_speed(&sc.uav.rotor, sc.uav.v_max_mps);
    let mut out = Vec::new();
    let mut failures = Vec::new();
    let mut consider = |kind: InitialKind, d: Result<Decision>| match d.and_then(|d| {
        let (p, ev) = finish_plan(sc, "initial", &d)?;
        if ev.feasible() {
            Ok((d, p.average_power_w))
        } else {
            Err(Error::NotFound(format!(
                "its plan is infeasible: {}",
                p.violations.join("; ")
            )))
        }
    }) {
        Ok((d, w)) => out.push((d, w, kind)),
        Err(Error::Cancelled) => failures.push((kind, Error::Cancelled)),
        Err(e) => failures.push((kind, e)),
    };
    let progress = |done| {
        observer.observe(&Event::Progress {
            scheme: Scheme::Proposed,
            phase: Phase::InitialPoint,
            done,
            total: 3,
        })
    };
    consider(
        InitialKind::StraightViaTargets,
        heuristic_decision(sc, Via::Targets),
    );
    progress(1);
    // Legs lengthened into arcs near the power-minimising speed.
    consider(
        InitialKind::Arcs { speed_mps: v_star },
        arc_decision(sc, Via::Targets, v_star),
    );
    progress(2);
    // The polyline through the users as well (baseline 1's path): with
    // many targets the shortest path through the targets can leave legs
    // of very different speeds, and the longer path can cost less; and its
    // maximum-ratio beams reach users far off the targets' path.
    consider(
        InitialKind::StraightViaUsersAndTargets,
        heuristic_decision(sc, Via::UsersAndTargets),
    );
    progress(3);
    if out.is_empty() {
        // A proof among the failures (the heuristic's C4/C6 argument) stays one.
        if let Some(i) = failures
            .iter()
            .position(|(_, e)| matches!(e, Error::Infeasible(_) | Error::Cancelled))
        {
            return Err(failures.swap_remove(i).1);
        }
        let tried: Vec<String> = failures
            .iter()
            .map(|(kind, e)| format!("{kind}: {e}"))
            .collect();
        return Err(Error::NotFound(format!(
            "no initial point of Algorithm 1 is feasible (tried {})",
            tried.join("; ")
        )));
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    let candidates: Vec<InitialCandidate> = out
        .iter()
        .map(|c| InitialCandidate {
            kind: c.2,
            objective_w: c.1,
        })
        .collect();
    let tried: Vec<String> = candidates
        .iter()
        .map(|c| format!("{} {:.4} W", c.kind, c.objective_w))
        .collect();
    observer.observe(&Event::InitialCandidates {
        scheme: Scheme::Proposed,
        candidates: candidates.clone(),
    });
    Ok(out
        .into_iter()
        .zip(candidates)
        .map(|((decision, w, kind), candidate)| InitialPoint {
            decision,
            candidate,
            note: format!(
                "initial point: {kind} ({w:.4} W; candidates: {})",
                tried.join(", ")
            ),
        })
        .collect())
}
