//! Baseline 2 (Section IV), as read in the README: zero-forcing beams with
//! water-filling on the heuristic's legs lengthened into arcs at v_max.

use std::time::Instant;

use crate::decision::{finish_plan, Decision};
use crate::error::{Error, Result};
use crate::model::CVec;
use crate::observe::Observer;
use crate::optimize::heuristic::{Trajectory, Via};
use crate::optimize::zero_forcing::{scheduled_zf_beams, zf_beams};
use crate::plan::{Iteration, Plan, SolveReport};
use crate::planner::common::finish_checked;
use crate::planner::initial::arc_trajectory;
use crate::scenario::Scenario;

/// Baseline 2 (Section IV), as read in the README: zero-forcing information
/// beams with water-filling power allocation and one dedicated sensing beam
/// (s sᴴ = R_d) in the sensing slots; every moving slot flown as close to
/// v_max as C9 allows (legs lengthened into arcs at v_max between the rest
/// points of the heuristic schedule; the evaluator keeps C9, so the ramps
/// from and to rest stay). Where zero-forcing among all K users gives no
/// plan (parallel channels, M < K, C1 broken), the users are scheduled
/// ([`scheduled_zf_beams`]). No iterative solve: the observer gets no event
/// but the dispatcher's.
pub fn plan_baseline2(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
    let _ = observer;
    let t0 = Instant::now();
    // The arcs' trajectory with zero-forcing beams only (the heuristic's
    // maximum-ratio beams are not needed, and may not reach the rates at
    // v_max where zero-forcing does: scale-n300).
    let traj = arc_trajectory(sc, Via::Targets, sc.uav.v_max_mps)?;
    let (mut plan, scheduled) = match all_users_plan(sc, &traj)? {
        Ok(plan) => (plan, None),
        Err(why) => {
            let (beams, sb) = scheduled_zf_beams(sc, &traj.positions, &traj.sensing)
                .map_err(|e| Error::NotFound(format!("{why}; {e}")))?;
            let (plan, _) = finish_checked(sc, "baseline2", &decision(&traj, beams, sb))?;
            (plan, Some(why))
        }
    };
    plan.iterations = vec![Iteration {
        objective_w: plan.average_power_w,
        seconds: t0.elapsed().as_secs_f64(),
        step: Some("arcs at v_max, zero-forcing + water-filling, dedicated sensing beam".into()),
        accepted: Some(true),
    }];
    let mut notes = vec!["baseline 2: legs lengthened into arcs flown at up to v_max (C9 kept), zero-forcing information beams with water-filling power allocation, dedicated sensing beam s = sqrt(P_d/M) a0 in sensing slots".to_string()];
    if let Some(why) = scheduled {
        notes.push(format!(
            "zero-forcing among all users gave no plan ({why}); the users are scheduled: zero-forcing among the users separable in each slot, the slots shared out by channel quality, water-filling over each user's slots within P_max"
        ));
    }
    plan.report = Some(SolveReport {
        notes,
        ..SolveReport::default()
    });
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// The trajectory with the given beams as a decision.
fn decision(
    traj: &Trajectory,
    beams: Vec<Vec<CVec>>,
    sensing_beams: Vec<Option<CVec>>,
) -> Decision {
    Decision {
        positions: traj.positions.clone(),
        velocities: traj.velocities.clone(),
        sensing: traj.sensing.clone(),
        beams,
        sensing_beams,
    }
}

/// The plan with zero-forcing among all K users in every communication
/// slot ([`zf_beams`]), or (`Ok(Err(why))`) why there is none: zero-forcing
/// impossible, or its water-filling breaks a constraint (C1).
fn all_users_plan(sc: &Scenario, traj: &Trajectory) -> Result<std::result::Result<Plan, String>> {
    let (beams, sb) = match zf_beams(sc, &traj.positions, &traj.sensing) {
        Ok(b) => b,
        Err(Error::NotFound(why)) => return Ok(Err(why)),
        Err(e) => return Err(e),
    };
    let (plan, ev) = finish_plan(sc, "baseline2", &decision(traj, beams, sb))?;
    if ev.feasible() {
        Ok(Ok(plan))
    } else {
        Ok(Err(format!(
            "zero-forcing among all users violates {}",
            plan.violations.join("; ")
        )))
    }
}
