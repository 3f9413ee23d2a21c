//! What the conversion relies on, checked before any item is made: a
//! feasible plan, a valid origin, positive δt and altitude, slots numbered
//! 1..N whose kinematics chain (C8: q\[n\] = q\[n−1\] + v\[n\]·δt) from the start to
//! the end, and sensing slots that hover.

use super::error::MissionError;
use super::geodesy;
use super::geometry::{advance, dist, finite2, norm};
use super::segments::STATIONARY_M;
use super::wire::plan_f32;
use crate::plan::Plan;

/// Relative tolerance of the kinematic chain check (`q[n] = q[n−1] + v[n]·δt`).
pub const CHAIN_RELATIVE_TOLERANCE: f64 = 1e-6;

/// a and b are the same point to [`CHAIN_RELATIVE_TOLERANCE`] of their size (at least 1 m).
fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    let scale = 1.0f64
        .max(a[0].abs())
        .max(a[1].abs())
        .max(b[0].abs())
        .max(b[1].abs());
    dist(a, b) <= CHAIN_RELATIVE_TOLERANCE * scale
}

/// The plan-wide fields: feasible, origin, slot_s, altitude, start/end, N ≥ 1.
fn validate_header(plan: &Plan) -> Result<(), MissionError> {
    if !plan.feasible || !plan.violations.is_empty() {
        return Err(MissionError::Infeasible {
            violations: plan.violations.clone(),
        });
    }
    geodesy::validate_origin(&plan.origin)?;
    if !plan.slot_s.is_finite() || plan.slot_s <= 0.0 {
        return Err(MissionError::InvalidPlan(format!(
            "slot_s {} must be a positive number",
            plan.slot_s
        )));
    }
    if !plan.altitude_m.is_finite() || plan.altitude_m <= 0.0 {
        return Err(MissionError::InvalidPlan(format!(
            "altitude_m {} must be a positive number",
            plan.altitude_m
        )));
    }
    // MAVLink's float32 fields: z of every positioned item, the home
    // item's z, LOITER_TIME's seconds (at most N·slot_s).
    plan_f32("altitude_m", plan.altitude_m, "z")?;
    plan_f32(
        "origin.alt_amsl_m",
        plan.origin.alt_amsl_m,
        "z of the home item",
    )?;
    plan_f32(
        "slot_s",
        plan.slot_s * plan.slots.len() as f64,
        "LOITER_TIME seconds (slots × slot_s)",
    )?;
    if !finite2(plan.start) || !finite2(plan.end) {
        return Err(MissionError::InvalidPlan(
            "start and end must be finite".to_string(),
        ));
    }
    if plan.slots.is_empty() {
        return Err(MissionError::InvalidPlan(
            "the plan has no slots".to_string(),
        ));
    }
    Ok(())
}

/// The slots: numbering, finite numbers, the chain from the start to the
/// end, and no sensing slot that moves.
fn validate_chain(plan: &Plan) -> Result<(), MissionError> {
    let dt = plan.slot_s;
    let mut prev_end = plan.start;
    for (i, s) in plan.slots.iter().enumerate() {
        let n = i + 1;
        if s.n != n {
            return Err(MissionError::InvalidPlan(format!(
                "slot {} is listed as n = {} (slots are n = 1..N in order)",
                n, s.n
            )));
        }
        if !finite2(s.position) || !finite2(s.velocity) {
            return Err(MissionError::BrokenChain {
                slot: n,
                message: format!(
                    "position {:?} / velocity {:?} is not finite",
                    s.position, s.velocity
                ),
            });
        }
        if !close(s.position, prev_end) {
            let message = if n == 1 {
                format!(
                    "position {:?} is not the plan's start {:?}",
                    s.position, plan.start
                )
            } else {
                format!(
                    "position {:?} is not q[{}] = q[{}] + v[{}]·slot_s = {:?} (off by {:.6} m)",
                    s.position,
                    n - 1,
                    n - 2,
                    n - 1,
                    prev_end,
                    dist(s.position, prev_end)
                )
            };
            return Err(MissionError::BrokenChain { slot: n, message });
        }
        plan_f32(
            &format!("slots[{i}].velocity"),
            norm(s.velocity),
            "DO_CHANGE_SPEED speed",
        )?;
        if let Some(t) = &s.sensing_target {
            let moved = norm(s.velocity) * dt;
            if moved > STATIONARY_M {
                return Err(MissionError::InvalidPlan(format!(
                    "slot {n} senses target {t} but moves {moved:.3} m (velocity {:?}); \
                     a sensing slot hovers",
                    s.velocity
                )));
            }
        }
        prev_end = advance(s.position, s.velocity, dt);
    }
    if !close(prev_end, plan.end) {
        return Err(MissionError::BrokenChain {
            slot: plan.slots.len(),
            message: format!(
                "ends at q[N] = {:?}, not at the plan's end {:?} (off by {:.6} m)",
                prev_end,
                plan.end,
                dist(prev_end, plan.end)
            ),
        });
    }
    Ok(())
}

/// Checks everything about the plan the conversion relies on.
pub(crate) fn validate_plan(plan: &Plan) -> Result<(), MissionError> {
    validate_header(plan)?;
    validate_chain(plan)
}
