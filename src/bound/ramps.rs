//! (d) Ramps: a speed profile changes by at most a_max·δt per slot (C9) and
//! is at rest at every hover and at the start / end, so every leg between
//! two rest points pays its ramp slots (a Lagrangian bound over λ ≥ 0 on the
//! distance, exact over the slot allocation).

use super::hull::{step_hull, Hull, CELL_BUDGET};
use super::relax::Relaxed;
use super::tour::{gap, Disc};
use crate::scenario::{Rotor, Scenario};

/// Ramp steps tracked exactly; higher ramp caps are rounded up to v_max (a lower, still valid bound).
const MAX_RAMP_STEPS: usize = 4096;

/// Which end of a leg is at rest (V = 0 next to it, so the slot r steps away
/// flies at most r·a_max·δt, C9) or free (start / end not at rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Rest,
    Free,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Leg {
    left: Side,
    right: Side,
    /// Lower bound on the leg's length, m.
    min_len: f64,
}

/// Speed caps of the ramps: cap_r = min(v_max, ε_v + r·Δ), r = 1..k with cap_r < v_max.
struct Ramps {
    caps: Vec<f64>,
    v_max: f64,
}

impl Ramps {
    /// Counts of slots with cap r (index r − 1) and of slots capped only by
    /// v_max, in a leg of m slots.
    fn counts(&self, leg: &Leg, m: usize) -> (Vec<usize>, usize) {
        let k = self.caps.len();
        let mut cnt = vec![0usize; k];
        for (r0, c) in cnt.iter_mut().enumerate() {
            let r = r0 + 1;
            *c = match (leg.left, leg.right) {
                (Side::Rest, Side::Rest) => {
                    // i in 1..=m with min(i, m + 1 − i) = r.
                    if 2 * r < m + 1 {
                        2
                    } else if 2 * r == m + 1 {
                        1
                    } else {
                        0
                    }
                }
                (Side::Rest, Side::Free) | (Side::Free, Side::Rest) => usize::from(r <= m),
                (Side::Free, Side::Free) => 0,
            };
        }
        let ramp: usize = cnt.iter().sum();
        (cnt, m - ramp)
    }

    /// Largest distance per δt a leg of m slots can fly (sum of its caps).
    fn reach(&self, leg: &Leg, m: usize) -> f64 {
        let (cnt, full) = self.counts(leg, m);
        cnt.iter()
            .zip(&self.caps)
            .map(|(n, c)| *n as f64 * c)
            .sum::<f64>()
            + full as f64 * self.v_max
    }

    /// Fewest slots that can fly `len` metres (N + 1 when even `limit` slots cannot).
    fn min_slots(&self, leg: &Leg, len_per_dt: f64, limit: usize) -> usize {
        if len_per_dt <= 0.0 {
            return 0;
        }
        if self.reach(leg, limit) < len_per_dt {
            return limit + 1;
        }
        let (mut lo, mut hi) = (0usize, limit);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.reach(leg, mid) >= len_per_dt {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }
}

/// (d): max over λ of the Lagrangian bound (see the README).
struct RampProblem {
    legs: Vec<Leg>,
    min_slots: Vec<usize>,
    ramps: Ramps,
    /// Hull per ramp cap (right-end step points) and for v_max.
    cap_hulls: Vec<Hull>,
    full_hull: Hull,
    flying: usize,
    dist_per_dt: f64,
    dt: f64,
}

impl RampProblem {
    /// Lagrangian value g(λ) = λ·L + min over allocations of Σ_legs Σ_slots w(cap, λδt),
    /// w(c, κ) = min_{0 ≤ V ≤ c} P(V) − κV. The slot costs of a leg are concave in
    /// its length, so the minimum over allocations (m_j ≥ m_min,j, Σ m_j = flying)
    /// sits at a vertex: every leg at its minimum but one.
    fn value(&self, lambda: f64) -> f64 {
        let kappa = lambda * self.dt;
        let mut w_caps: Vec<f64> = self.cap_hulls.iter().map(|h| h.min_affine(kappa)).collect();
        let mut w_full = self.full_hull.min_affine(kappa);
        // w(c, κ) falls with c; the grid values of different caps might not, so
        // take running minima (still below w: w(c_r) ≤ w(c_r′) for r′ ≤ r), which
        // keeps every leg's cost concave in its length (the vertex argument).
        for i in 1..w_caps.len() {
            w_caps[i] = w_caps[i].min(w_caps[i - 1]);
        }
        if let Some(last) = w_caps.last() {
            w_full = w_full.min(*last);
        }
        let cost = |leg: &Leg, m: usize| -> f64 {
            let (cnt, full) = self.ramps.counts(leg, m);
            cnt.iter()
                .zip(&w_caps)
                .map(|(n, w)| *n as f64 * w)
                .sum::<f64>()
                + full as f64 * w_full
        };
        let base: Vec<f64> = self
            .legs
            .iter()
            .zip(&self.min_slots)
            .map(|(l, &m)| cost(l, m))
            .collect();
        let base_sum: f64 = base.iter().sum();
        let used: usize = self.min_slots.iter().sum();
        let extra = self.flying - used;
        let best = (0..self.legs.len())
            .map(|j| base_sum - base[j] + cost(&self.legs[j], self.min_slots[j] + extra))
            .fold(f64::INFINITY, f64::min);
        lambda * self.dist_per_dt * self.dt + best
    }

    /// Largest distance per δt any allocation can fly.
    fn max_reach(&self) -> f64 {
        let base: Vec<f64> = self
            .legs
            .iter()
            .zip(&self.min_slots)
            .map(|(l, &m)| self.ramps.reach(l, m))
            .collect();
        let s: f64 = base.iter().sum();
        let extra = self.flying - self.min_slots.iter().sum::<usize>();
        (0..self.legs.len())
            .map(|j| s - base[j] + self.ramps.reach(&self.legs[j], self.min_slots[j] + extra))
            .fold(0.0, f64::max)
    }

    /// max over λ ∈ [0, λ_hi] (g is concave: golden section; every λ is valid).
    fn maximise(&self) -> f64 {
        let hi = (self.full_hull.max_slope() + 1.0) / self.dt;
        let (mut a, mut b) = (0.0, hi);
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let mut best = self.value(0.0).max(self.value(hi));
        let mut x1 = b - g * (b - a);
        let mut x2 = a + g * (b - a);
        let (mut f1, mut f2) = (self.value(x1), self.value(x2));
        for _ in 0..100 {
            best = best.max(f1).max(f2);
            if f1 >= f2 {
                b = x2;
                x2 = x1;
                f2 = f1;
                x1 = b - g * (b - a);
                f1 = self.value(x1);
            } else {
                a = x1;
                x1 = x2;
                f1 = f2;
                x2 = a + g * (b - a);
                f2 = self.value(x2);
            }
        }
        best.max(f1).max(f2)
    }
}

/// The legs between rest points: start → the nearest disc, E − 1 middle
/// legs, the nearest disc → end (or start → end without targets), each
/// at least its gap shortened by the tolerances' slack.
pub(crate) fn rest_legs(sc: &Scenario, rel: &Relaxed, discs: &[Disc]) -> Vec<Leg> {
    let side = |at_rest: bool| if at_rest { Side::Rest } else { Side::Free };
    let start_side = side(sc.mission.start_at_rest);
    let end_side = side(sc.mission.end_at_rest);
    let (start, end) = ((sc.mission.start, 0.0), (sc.mission.end, 0.0));
    let shrink = |l: f64| (l - rel.eps_dist).max(0.0);
    if discs.is_empty() {
        return vec![Leg {
            left: start_side,
            right: end_side,
            min_len: shrink(gap(start, end)),
        }];
    }
    let first = discs
        .iter()
        .map(|d| gap(start, *d))
        .fold(f64::INFINITY, f64::min);
    let last = discs
        .iter()
        .map(|d| gap(*d, end))
        .fold(f64::INFINITY, f64::min);
    let mut legs = vec![Leg {
        left: start_side,
        right: Side::Rest,
        min_len: shrink(first),
    }];
    // A middle leg ends at a target other than the first; its length is at
    // least that target's gap to its nearest other disc. Any E − 1 of these
    // dominate the E − 1 smallest.
    let mut incoming: Vec<f64> = (0..discs.len())
        .map(|j| {
            (0..discs.len())
                .filter(|&i| i != j)
                .map(|i| gap(discs[i], discs[j]))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    incoming.sort_by(|a, b| a.total_cmp(b));
    for l in incoming.iter().take(discs.len() - 1) {
        legs.push(Leg {
            left: Side::Rest,
            right: Side::Rest,
            min_len: shrink(*l),
        });
    }
    legs.push(Leg {
        left: Side::Rest,
        right: end_side,
        min_len: shrink(last),
    });
    legs
}

/// The ramp caps ε_v + r·Δ below v_max, r = 1..=[`MAX_RAMP_STEPS`].
fn ramp_caps(rel: &Relaxed) -> Ramps {
    let mut caps = Vec::new();
    for r in 1..=MAX_RAMP_STEPS {
        let c = rel.eps_v + r as f64 * rel.dv;
        if c >= rel.v_max {
            break;
        }
        caps.push(c);
    }
    Ramps {
        caps,
        v_max: rel.v_max,
    }
}

/// (d) The flying slots' propulsion (a sum over slots, W) with the ramps of
/// every leg: 0, with the reason in `infeasible`, when the legs cannot be
/// flown in `flying` slots.
pub(crate) fn ramp_bound(
    rotor: &Rotor,
    rel: &Relaxed,
    legs: &[Leg],
    (path, flying, dt): (f64, usize, f64),
    infeasible: &mut Vec<String>,
) -> f64 {
    let ramps = ramp_caps(rel);
    let min_slots: Vec<usize> = legs
        .iter()
        .map(|l| ramps.min_slots(l, l.min_len / dt, flying))
        .collect();
    if min_slots.iter().sum::<usize>() > flying {
        infeasible.push(format!(
            "the legs between rest points need {} flying slots at least, {flying} are left",
            min_slots.iter().sum::<usize>()
        ));
        return 0.0;
    }
    let per_hull = (CELL_BUDGET / (ramps.caps.len() + 2)).max(1024);
    let problem = RampProblem {
        cap_hulls: ramps
            .caps
            .iter()
            .map(|&c| step_hull(rotor, c, per_hull, false))
            .collect(),
        full_hull: step_hull(rotor, rel.v_max, per_hull, false),
        legs: legs.to_vec(),
        min_slots,
        ramps,
        flying,
        dist_per_dt: path / dt,
        dt,
    };
    if problem.max_reach() < path / dt {
        infeasible.push(format!(
            "≥ {path:.1} m cannot be flown in {flying} slots with the ramps of a_max"
        ));
        0.0
    } else {
        problem.maximise()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_counts_and_minimum_slots() {
        // Δ = 5, v_max = 15: caps 5 and 10. A rest-to-rest leg of 5 slots has
        // caps 5, 10, 15, 10, 5; of 4 slots 5, 10, 10, 5 (30 m per δt = 1 s).
        let ramps = Ramps {
            caps: vec![5.0, 10.0],
            v_max: 15.0,
        };
        let leg = Leg {
            left: Side::Rest,
            right: Side::Rest,
            min_len: 136.4,
        };
        assert_eq!(ramps.counts(&leg, 5), (vec![2, 2], 1));
        assert_eq!(ramps.counts(&leg, 4), (vec![2, 2], 0));
        assert_eq!(ramps.reach(&leg, 4), 30.0);
        // 136.4 m: 30 m of ramps + 15 m per extra slot → 4 + ⌈106.4/15⌉ = 12.
        assert_eq!(ramps.min_slots(&leg, 136.4, 100), 12);
        let free = Leg {
            left: Side::Free,
            right: Side::Rest,
            min_len: 0.0,
        };
        // One ramp: caps 15, 15, 10, 5 for 4 slots.
        assert_eq!(ramps.counts(&free, 4), (vec![1, 1], 2));
    }
}
