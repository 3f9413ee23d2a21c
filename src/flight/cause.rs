//! Why the flight fell behind the slot schedule: a [`Cause`] per stretch
//! of slots, from the planned speeds around it.

use super::track::speed;
use crate::plan::Plan;

/// Why a slot takes longer in flight than in the slot model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cause {
    Accelerating,
    Braking,
    Hover,
    SpeedChange,
    Cruise,
}

impl Cause {
    pub(crate) fn label(self) -> &'static str {
        match self {
            Cause::Accelerating => "accelerating from rest",
            Cause::Braking => "braking to rest",
            Cause::Hover => "hovers",
            Cause::SpeedChange => "speed changes",
            Cause::Cruise => "cruise",
        }
    }

    pub(crate) fn explain(self) -> &'static str {
        match self {
            Cause::Accelerating => "the slot model flies |v[n]| from the first instant of the slot (C9 bounds |v[n+1] − v[n]| ≤ a_max·δt between slots, not the change within one), a vehicle limited to a_max needs |v|/a_max to get there and covers half the distance meanwhile",
            Cause::Braking => "the slot model stops at a slot boundary; the vehicle brakes at most at a_max before it and must be at rest within the acceptance radius before the next item starts",
            Cause::Hover => "a hover (LOITER_TIME) starts only once the vehicle is at rest within the acceptance radius, then lasts its full time",
            Cause::SpeedChange => "the slot model changes speed at the slot boundary, the vehicle at a_max",
            Cause::Cruise => "legs flown slower than planned (corners between legs, tracking)",
        }
    }
}

/// The cause for slots first..=last (1-based).
pub(crate) fn cause(plan: &Plan, first: usize, last: usize) -> Cause {
    let v = |n: usize| {
        n.checked_sub(1)
            .and_then(|i| plan.slots.get(i))
            .map_or(0.0, |s| speed(s.velocity))
    };
    if (first..=last).any(|n| v(n) == 0.0) {
        return Cause::Hover;
    }
    let (before, now, after) = (v(first - 1), v(last), v(last + 1));
    if before == 0.0 || (first..=last).any(|n| v(n - 1) == 0.0) {
        Cause::Accelerating
    } else if after == 0.0 || last == plan.n_slots() {
        Cause::Braking
    } else if (now - before).abs() > 0.5 {
        Cause::SpeedChange
    } else {
        // The slot right after a start from rest still accelerates.
        if first >= 2 && v(first - 2) == 0.0 {
            Cause::Accelerating
        } else if v(last + 2) == 0.0 && last + 2 <= plan.n_slots() {
            Cause::Braking
        } else {
            Cause::Cruise
        }
    }
}
