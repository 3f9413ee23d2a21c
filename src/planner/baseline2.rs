//! Baseline 2 (Section IV), as read in the README: zero-forcing beams with
//! water-filling on the heuristic's legs lengthened into arcs at v_max.

use std::time::Instant;

use crate::decision::Decision;
use crate::error::Result;
use crate::observe::Observer;
use crate::optimize::heuristic::Via;
use crate::optimize::zero_forcing::zf_beams;
use crate::plan::{Iteration, Plan, SolveReport};
use crate::planner::common::finish_checked;
use crate::planner::initial::arc_trajectory;
use crate::scenario::Scenario;

/// Baseline 2 (Section IV), as read in the README: zero-forcing information
/// beams with water-filling power allocation and one dedicated sensing beam
/// (s sᴴ = R_d) in the sensing slots; every moving slot flown as close to
/// v_max as C9 allows (legs lengthened into arcs at v_max between the rest
/// points of the heuristic schedule; the evaluator keeps C9, so the ramps
/// from and to rest stay). No iterative solve: the observer gets no event
/// but the dispatcher's.
pub fn plan_baseline2(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
    let _ = observer;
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
