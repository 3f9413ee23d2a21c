//! The motion constraints: C8 (the kinematic chain, corrected by erratum 7:
//! q[n] = q[n−1] + v[n]·δt), the start and end points, C9 (acceleration) and
//! C10 (speed, and hovering while sensing).

use nalgebra::Vector2;

use super::tolerance::{within, REL_TOL};
use super::violation::{Constraint, Violation};
use crate::plan::Plan;
use crate::scenario::Scenario;

fn vec2(a: [f64; 2]) -> Vector2<f64> {
    Vector2::from(a)
}

/// ‖a − b‖.
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (vec2(a) - vec2(b)).norm()
}

/// q + v·δt.
fn advance(q: [f64; 2], v: [f64; 2], dt: f64) -> [f64; 2] {
    [q[0] + v[0] * dt, q[1] + v[1] * dt]
}

/// C8, start and end: slot numbering, finite numbers, the chain of
/// positions, the first and last points and the plan's stated start/end.
pub(crate) fn check_kinematics(plan: &Plan, sc: &Scenario, out: &mut Vec<Violation>) {
    let dt = sc.dt();
    let mut push = |c: Constraint, msg: String| out.push(Violation::new(c, msg));
    for (i, s) in plan.slots.iter().enumerate() {
        if s.n != i + 1 {
            push(
                Constraint::Kinematics,
                format!("slot at index {i} is numbered {} (expected {})", s.n, i + 1),
            );
        }
        if !(s
            .position
            .iter()
            .chain(s.velocity.iter())
            .all(|x| x.is_finite()))
        {
            push(
                Constraint::Kinematics,
                format!("slot {}: non-finite position or velocity", s.n),
            );
        }
    }
    let scale = sc
        .mission
        .start
        .iter()
        .chain(sc.mission.end.iter())
        .fold(1.0f64, |a, x| a.max(x.abs()));
    let first = plan.slots[0].position;
    if dist(first, sc.mission.start) > REL_TOL * scale {
        push(
            Constraint::Start,
            format!(
                "slot 1 starts at {:?}, the scenario's start is {:?}",
                first, sc.mission.start
            ),
        );
    }
    for w in plan.slots.windows(2) {
        let want = advance(w[0].position, w[0].velocity, dt);
        let gap = dist(w[1].position, want);
        if gap > REL_TOL * scale {
            push(
                Constraint::Kinematics,
                format!(
                    "slot {} starts at {:?} but q[{}] + v[{}]·δt = {:?} ({gap:.3e} m apart)",
                    w[1].n,
                    w[1].position,
                    w[0].n - 1,
                    w[0].n,
                    want
                ),
            );
        }
    }
    let last = plan.slots.last().expect("N >= 1");
    let q_end = advance(last.position, last.velocity, dt);
    if dist(q_end, sc.mission.end) > REL_TOL * scale {
        push(
            Constraint::End,
            format!(
                "the last slot ends at {:?}, the scenario's end is {:?}",
                q_end, sc.mission.end
            ),
        );
    }
    if dist(plan.end, sc.mission.end) > REL_TOL * scale
        || dist(plan.start, sc.mission.start) > REL_TOL * scale
    {
        push(
            Constraint::Kinematics,
            format!(
                "plan start/end {:?}/{:?} differ from the scenario's",
                plan.start, plan.end
            ),
        );
    }
}

/// C10 (speed; a sensing slot hovers) and C9 (acceleration, from and to rest
/// when the scenario asks for it).
pub(crate) fn check_speeds(plan: &Plan, sc: &Scenario, out: &mut Vec<Violation>) {
    let dt = sc.dt();
    let v_max = sc.uav.v_max_mps;
    let dv_max = sc.uav.a_max_mps2 * dt;
    let mut push = |c: Constraint, msg: String| out.push(Violation::new(c, msg));
    for s in &plan.slots {
        let speed = vec2(s.velocity).norm();
        if !within(speed, v_max) {
            push(
                Constraint::Speed,
                format!("slot {}: speed {speed:.4} m/s > v_max {v_max} m/s", s.n),
            );
        }
        if s.sensing_target.is_some() && speed > REL_TOL {
            push(
                Constraint::HoverAtRest,
                format!(
                    "slot {}: sensing while moving at {speed:.4} m/s (must hover, v = 0)",
                    s.n
                ),
            );
        }
    }
    if sc.mission.start_at_rest {
        let d = vec2(plan.slots[0].velocity).norm();
        if !within(d, dv_max) {
            push(
                Constraint::Acceleration,
                format!("slot 1: speed {d:.4} m/s from rest exceeds a_max·δt = {dv_max} m/s"),
            );
        }
    }
    for w in plan.slots.windows(2) {
        let d = dist(w[1].velocity, w[0].velocity);
        if !within(d, dv_max) {
            push(
                Constraint::Acceleration,
                format!(
                    "slots {}→{}: |Δv| = {d:.4} m/s > a_max·δt = {dv_max} m/s",
                    w[0].n, w[1].n
                ),
            );
        }
    }
    let last = plan.slots.last().expect("N >= 1");
    if sc.mission.end_at_rest {
        let d = vec2(last.velocity).norm();
        if !within(d, dv_max) {
            push(
                Constraint::Acceleration,
                format!(
                    "slot {}: speed {d:.4} m/s before rest at the end exceeds a_max·δt = {dv_max} m/s",
                    last.n
                ),
            );
        }
    }
}
