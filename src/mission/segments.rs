//! The slots grouped into segments, each one navigation item: a run of
//! flying slots (one slot, or merged within a velocity tolerance) becomes a
//! leg to a waypoint; a run of hovering slots (sensing one target, or idle
//! and not moving) becomes one loiter.

use super::geometry::{advance, dist, norm};
use crate::plan::Plan;

/// A slot that moves no more than this (|v|·slot_s, in metres) does not move:
/// it becomes part of a hover (LOITER_TIME) instead of a waypoint.
pub const STATIONARY_M: f64 = 1e-3;

/// A run of slots that becomes one navigation item.
#[derive(Debug, Clone)]
pub(crate) enum Segment {
    /// Slots first..=last (0-based) flown as one straight leg to `to`.
    Fly {
        first: usize,
        last: usize,
        anchor_v: [f64; 2],
        to: [f64; 2],
    },
    /// Slots first..=last hovering at `at` (sensing `target`, or idle).
    Hover {
        first: usize,
        last: usize,
        at: [f64; 2],
        target: Option<String>,
    },
}

/// Extends the last segment by slot `i` when it is a hover of the same target.
fn extend_hover(segs: &mut [Segment], i: usize, target: &Option<String>) -> bool {
    match segs.last_mut() {
        Some(Segment::Hover {
            last, target: t, ..
        }) if t == target => {
            *last = i;
            true
        }
        _ => false,
    }
}

/// Extends the last segment by slot `i` (velocity `v`, ending at `end`) when
/// it is a leg whose first velocity is within `merge_tolerance` of `v`.
fn extend_leg(
    segs: &mut [Segment],
    i: usize,
    v: [f64; 2],
    end: [f64; 2],
    merge_tolerance: Option<f64>,
) -> bool {
    match (merge_tolerance, segs.last_mut()) {
        (
            Some(tol),
            Some(Segment::Fly {
                last, anchor_v, to, ..
            }),
        ) if dist(v, *anchor_v) < tol => {
            *last = i;
            *to = end;
            true
        }
        _ => false,
    }
}

/// The plan's slots as segments, in order (the last leg ends exactly at
/// `plan.end`).
pub(crate) fn segments(plan: &Plan, merge_tolerance: Option<f64>) -> Vec<Segment> {
    let dt = plan.slot_s;
    let n_slots = plan.slots.len();
    let mut segs: Vec<Segment> = Vec::new();
    for (i, s) in plan.slots.iter().enumerate() {
        let end = if i + 1 == n_slots {
            plan.end
        } else {
            advance(s.position, s.velocity, dt)
        };
        let stationary = norm(s.velocity) * dt <= STATIONARY_M;
        if s.sensing_target.is_some() || stationary {
            if !extend_hover(&mut segs, i, &s.sensing_target) {
                segs.push(Segment::Hover {
                    first: i,
                    last: i,
                    at: s.position,
                    target: s.sensing_target.clone(),
                });
            }
        } else if !extend_leg(&mut segs, i, s.velocity, end, merge_tolerance) {
            segs.push(Segment::Fly {
                first: i,
                last: i,
                anchor_v: s.velocity,
                to: end,
            });
        }
    }
    segs
}
