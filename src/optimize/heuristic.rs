//! The heuristic plan: a feasible mission along a polyline through given
//! via-points. It is the initial point of Algorithm 1 (via the targets) and
//! baseline 1's fixed path (via every user and target, Section IV).
//!
//! The UAV flies start → via-points in the order of the shortest path → end
//! on straight legs, hovers at rest above each target for the fewest slots
//! that meet its SNR threshold (C4) with Σ_k W_k = c·R_d (c ∈ [1, 1 + tol],
//! inside C3), and cruises at one speed per leg chosen as near the
//! power-minimising speed as the time budget allows. Speed profiles respect
//! C9/C10 exactly: legs are straight, and at a user corner both adjacent slots
//! fly the same speed c with 2c·sin(φ/2) ≤ a_max·δt.

use itertools::Itertools;
use num_complex::Complex64;

use crate::decision::Decision;
use crate::error::{Error, Result};
use crate::model::channel::{rate, sinr, steering_vector_cos, user_channel};
use crate::model::horizontal_distance;
use crate::model::power::min_power_speed;
use crate::model::sensing::snr_scale;
use crate::model::CVec;
use crate::optimize::geometry::{direction, point, vec2};
use crate::optimize::hover_points::{hover_reach, hover_scale, max_scale, pulled_point};
use crate::optimize::schedule::{scheduled_beams, Grouping};
use crate::scenario::Scenario;

/// Which points the heuristic path visits between start and end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Via {
    /// Every sensing target (Algorithm 1's initial point).
    Targets,
    /// Every communication user and every sensing target (baseline 1, erratum 10).
    UsersAndTargets,
}

/// A trajectory with its sensing schedule, before beamformers.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// q[n−1], n = 1..N.
    pub positions: Vec<[f64; 2]>,
    /// v\[n\].
    pub velocities: Vec<[f64; 2]>,
    /// Target sensed in slot n.
    pub sensing: Vec<Option<usize>>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum NodeKind {
    Start,
    User,
    Target(usize),
    End,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    p: [f64; 2],
    kind: NodeKind,
}

/// How a leg's first or last slot speed is tied to its neighbour.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Boundary {
    /// The neighbouring slot is at rest (or free): speed ≤ c.
    AtMost(f64),
    /// A corner: the slot flies exactly c (both sides of the corner alike).
    Exact(f64),
}

/// Order of `points` that minimises the path length start → points → end:
/// exhaustive for up to 8 points, nearest neighbour + 2-opt beyond.
pub fn shortest_order(start: [f64; 2], end: [f64; 2], points: &[[f64; 2]]) -> Vec<usize> {
    let n = points.len();
    let len = |order: &[usize]| -> f64 {
        let mut prev = start;
        let mut s = 0.0;
        for &i in order {
            s += horizontal_distance(prev, points[i]);
            prev = points[i];
        }
        s + horizontal_distance(prev, end)
    };
    if n <= 8 {
        // Every permutation, in lexicographic order (the identity first); a
        // later one replaces the best only if it is shorter by 1e-12 m.
        let mut best: Vec<usize> = (0..n).collect();
        let mut best_len = len(&best);
        for perm in (0..n).permutations(n) {
            let l = len(&perm);
            if l < best_len - 1e-12 {
                best_len = l;
                best = perm;
            }
        }
        return best;
    }
    let mut order = Vec::with_capacity(n);
    let mut used = vec![false; n];
    let mut prev = start;
    for _ in 0..n {
        let j = (0..n)
            .filter(|&j| !used[j])
            .min_by(|&a, &b| {
                horizontal_distance(prev, points[a])
                    .total_cmp(&horizontal_distance(prev, points[b]))
            })
            .expect("unvisited point");
        used[j] = true;
        order.push(j);
        prev = points[j];
    }
    let mut improved = true;
    while improved {
        improved = false;
        for i in 0..n {
            for j in i + 1..n {
                let mut cand = order.clone();
                cand[i..=j].reverse();
                if len(&cand) < len(&order) - 1e-9 {
                    order = cand;
                    improved = true;
                }
            }
        }
    }
    order
}

/// Fewest hover slots for target `e` and the covariance scale c ≥ 1 that
/// meets SNR_e^th with Σ_k W_k = c·R_d hovering straight above the target.
/// c stays inside C3 (c − 1 ≤ tolerance) and C1 (c·P_d ≤ P_max).
pub fn hover_slots(sc: &Scenario, e: usize) -> Result<(usize, f64)> {
    let t = &sc.targets[e];
    let m = sc.m() as f64;
    // aᴴ R_d a at nadir = (P_d/M)·M² = P_d·M.
    let per_slot = snr_scale(
        t.position,
        t.position,
        sc.altitude(),
        t.rcs_m2,
        sc.beta0(),
        sc.sensing_noise_w(),
    ) * sc.p_d_w()
        * m;
    let c_max = max_scale(sc);
    let th = sc.snr_threshold(e);
    let slots = (th / (per_slot * c_max)).ceil().max(1.0);
    if slots > t.max_sensing_slots as f64 {
        return Err(Error::Infeasible(format!(
            "target {}: its SNR threshold {} dB needs {} sensing slots even at the best per-slot SNR {:.2} dB \
             that C3 and P_max allow (hovering straight above it), but max_sensing_slots = {}",
            t.name,
            t.snr_min_db,
            slots,
            10.0 * (per_slot * c_max).log10(),
            t.max_sensing_slots
        )));
    }
    let slots = slots as usize;
    let c = (th / (per_slot * slots as f64) * (1.0 + 1e-7))
        .max(1.0)
        .min(c_max);
    Ok((slots, c))
}

/// Distance flown in `m` slots with cruise speed `v` between two boundaries.
fn profile(m: usize, v: f64, bs: Boundary, be: Boundary, a: f64, v_max: f64) -> Vec<f64> {
    (1..=m)
        .map(|j| {
            let (lo, hi) = bounds(j, m, bs, be, a, v_max);
            v.clamp(lo, hi.max(lo))
        })
        .collect()
}

fn bounds(j: usize, m: usize, bs: Boundary, be: Boundary, a: f64, v_max: f64) -> (f64, f64) {
    let side = |b: Boundary, steps: f64| match b {
        Boundary::AtMost(c) => (0.0, c + steps * a),
        Boundary::Exact(c) => ((c - steps * a).max(0.0), c + steps * a),
    };
    let (l1, h1) = side(bs, (j - 1) as f64);
    let (l2, h2) = side(be, (m - j) as f64);
    (l1.max(l2), h1.min(h2).min(v_max))
}

/// Range of distances `m` slots can cover between the boundaries (per δt).
fn reach(m: usize, bs: Boundary, be: Boundary, a: f64, v_max: f64) -> Option<(f64, f64)> {
    let mut lo_sum = 0.0;
    let mut hi_sum = 0.0;
    for j in 1..=m {
        let (lo, hi) = bounds(j, m, bs, be, a, v_max);
        if lo > hi + 1e-12 {
            return None;
        }
        lo_sum += lo;
        hi_sum += hi;
    }
    Some((lo_sum, hi_sum))
}

/// Speeds for one straight leg of length `len` in exactly `m` slots.
fn leg_speeds(
    len: f64,
    m: usize,
    dt: f64,
    bs: Boundary,
    be: Boundary,
    a: f64,
    v_max: f64,
) -> Option<Vec<f64>> {
    if m == 0 {
        return (len <= 1e-9).then(Vec::new);
    }
    let target = len / dt;
    let (lo, hi) = reach(m, bs, be, a, v_max)?;
    if target < lo - 1e-9 || target > hi + 1e-9 {
        return None;
    }
    let (mut x0, mut x1) = (0.0, v_max);
    for _ in 0..200 {
        let mid = 0.5 * (x0 + x1);
        let d: f64 = profile(m, mid, bs, be, a, v_max).iter().sum();
        if d < target {
            x0 = mid;
        } else {
            x1 = mid;
        }
    }
    let mut u = profile(m, 0.5 * (x0 + x1), bs, be, a, v_max);
    // Remove the last rounding so the leg ends exactly on its node: spread
    // the residual over the slots that are strictly inside their bounds.
    let resid = target - u.iter().sum::<f64>();
    let free: Vec<usize> = (0..m)
        .filter(|&i| {
            let (lo, hi) = bounds(i + 1, m, bs, be, a, v_max);
            u[i] > lo + 1e-9 && u[i] < hi - 1e-9
        })
        .collect();
    if !free.is_empty() {
        for &i in &free {
            u[i] += resid / free.len() as f64;
        }
    }
    Some(u)
}

/// Smallest slot count, at most `limit`, that can fly `len` at cruise speed
/// ≤ `v`. No slot flies faster than min(v, v_max), so the search starts at
/// len/(min(v, v_max)·δt) and only the ramps add slots beyond it.
#[allow(clippy::too_many_arguments)]
fn min_slots(
    len: f64,
    dt: f64,
    v: f64,
    bs: Boundary,
    be: Boundary,
    a: f64,
    v_max: f64,
    limit: usize,
) -> Option<usize> {
    if len <= 1e-9 {
        return Some(0);
    }
    let target = len / dt;
    let cap = v.min(v_max);
    if cap <= 0.0 {
        return None;
    }
    let lower = (target / cap).floor();
    if !lower.is_finite() || lower > limit as f64 {
        return None;
    }
    (lower.max(1.0) as usize..=limit).find(|&m| {
        let d: f64 = profile(m, v, bs, be, a, v_max).iter().sum();
        d >= target - 1e-9 && reach(m, bs, be, a, v_max).is_some_and(|(lo, _)| lo <= target + 1e-9)
    })
}

/// The heuristic trajectory and sensing schedule through `via` (see the module docs).
pub fn heuristic_trajectory(sc: &Scenario, via: Via) -> Result<Trajectory> {
    heuristic_trajectory_with(sc, via, &Choice::default())
}

/// The discrete choices of a heuristic trajectory that the paper's AO never
/// changes (issue 9's outer search varies them).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Choice {
    /// Visiting order of the via-points (indices into the targets, then the
    /// users for [`Via::UsersAndTargets`]); None = the shortest path's.
    pub order: Option<Vec<usize>>,
    /// Hover slots per target above the fewest that reach its threshold
    /// (missing entries are 0).
    pub extra_hover: Vec<usize>,
    /// Slots moved from one leg to another after the default allocation,
    /// (from, to), legs numbered from the start: this shifts when each
    /// hover starts.
    pub moves: Vec<(usize, usize)>,
}

/// The polyline the heuristic flies: start, the via-points in `choice`'s
/// order (the shortest by default), end; a user on top of its neighbour or
/// of the end point adds nothing and is left out.
fn via_nodes(sc: &Scenario, via: Via, choice: &Choice) -> Result<Vec<Node>> {
    let mut points: Vec<([f64; 2], NodeKind)> = sc
        .targets
        .iter()
        .enumerate()
        .map(|(e, t)| (t.position, NodeKind::Target(e)))
        .collect();
    if via == Via::UsersAndTargets {
        points.extend(sc.users.iter().map(|u| (u.position, NodeKind::User)));
    }
    let coords: Vec<[f64; 2]> = points.iter().map(|p| p.0).collect();
    let order = match &choice.order {
        Some(o) => {
            let mut sorted = o.clone();
            sorted.sort_unstable();
            if sorted != (0..points.len()).collect::<Vec<_>>() {
                return Err(Error::BadInput(format!(
                    "order {o:?} is not a permutation of the {} via-points",
                    points.len()
                )));
            }
            o.clone()
        }
        None => shortest_order(sc.mission.start, sc.mission.end, &coords),
    };
    let mut nodes = vec![Node {
        p: sc.mission.start,
        kind: NodeKind::Start,
    }];
    for &i in &order {
        let (p, kind) = points[i];
        // A user point on top of its neighbour adds nothing to the path.
        if kind == NodeKind::User && horizontal_distance(p, nodes.last().expect("start").p) < 1e-9 {
            continue;
        }
        nodes.push(Node { p, kind });
    }
    nodes.push(Node {
        p: sc.mission.end,
        kind: NodeKind::End,
    });
    nodes.retain({
        let end = sc.mission.end;
        move |n| !(n.kind == NodeKind::User && horizontal_distance(n.p, end) < 1e-9)
    });
    Ok(nodes)
}

/// The vertices of the heuristic's polyline for `via` in the shortest order
/// (what [`heuristic_trajectory`] flies through).
pub fn heuristic_path(sc: &Scenario, via: Via) -> Result<Vec<[f64; 2]>> {
    Ok(via_nodes(sc, via, &Choice::default())?
        .into_iter()
        .map(|n| n.p)
        .collect())
}

/// [`heuristic_trajectory`] with the discrete choices given: the polyline
/// (`via_nodes`), each target's hover slots, the slots of each leg
/// (cruise as near the power-minimising speed as the budget allows, spare
/// slots to the fastest legs, then `choice.moves`), each leg's speed
/// profile, and the slots assembled.
///
/// Where the polyline through the targets' centres does not fit in T, the
/// same with each hover point moved within its disc toward its neighbours
/// ([`pulled_nodes`]); the centres' error if that fails too.
pub fn heuristic_trajectory_with(sc: &Scenario, via: Via, choice: &Choice) -> Result<Trajectory> {
    let nodes = via_nodes(sc, via, choice)?;
    let hover = hover_counts(sc, choice)?;
    match trajectory_through(sc, nodes.clone(), &hover, choice) {
        Err(e @ Error::NotFound(_)) => match pulled_nodes(sc, &nodes, &hover) {
            Some(pulled) => trajectory_through(sc, pulled, &hover, choice).map_err(|_| e),
            None => Err(e),
        },
        r => r,
    }
}

/// The polyline `nodes` with each target's hover point moved toward the
/// line of its neighbours, within the distance its hover slots still meet
/// C4 at ([`hover_reach`]; three passes, as the neighbours move too). None
/// when no target's point can move. A point that would land on a
/// neighbour stays where it is (a leg needs a length).
fn pulled_nodes(sc: &Scenario, nodes: &[Node], hover: &[(usize, f64)]) -> Option<Vec<Node>> {
    let reach: Vec<Option<f64>> = (0..sc.e())
        .map(|e| hover_reach(sc, e, hover[e].0).filter(|r| *r > 0.0))
        .collect();
    if reach.iter().all(Option::is_none) {
        return None;
    }
    let mut out = nodes.to_vec();
    for _ in 0..3 {
        for i in 1..out.len().saturating_sub(1) {
            let NodeKind::Target(e) = out[i].kind else {
                continue;
            };
            let Some(rho) = reach[e] else {
                continue;
            };
            let (a, b) = (out[i - 1].p, out[i + 1].p);
            let p = pulled_point(sc.targets[e].position, rho, a, b);
            if horizontal_distance(p, a) > 1e-6 && horizontal_distance(p, b) > 1e-6 {
                out[i].p = p;
            }
        }
    }
    Some(out)
}

/// The trajectory along the polyline `nodes` with the hover slots `hover`
/// and `choice`'s moves (see [`heuristic_trajectory_with`]).
fn trajectory_through(
    sc: &Scenario,
    nodes: Vec<Node>,
    hover: &[(usize, f64)],
    choice: &Choice,
) -> Result<Trajectory> {
    let legs = Legs::new(sc, nodes);
    let hover_total: usize = hover.iter().map(|h| h.0).sum();
    if hover_total > legs.n_total {
        return Err(Error::NotFound(format!(
            "the targets need {hover_total} hover slots in all, the mission has only N = {}",
            legs.n_total
        )));
    }
    let budget = legs.n_total - hover_total;
    let fastest = legs.fastest();
    if fastest.iter().sum::<usize>() > budget {
        return Err(legs.out_of_reach(&fastest, hover, hover_total));
    }
    let (mut m, cruise) = legs.cruise_slots(budget, &fastest);
    legs.spread_spare(&mut m, budget)?;
    legs.apply_moves(&mut m, &choice.moves)?;
    let speeds = legs.speed_profiles(&m, cruise)?;
    legs.assemble(&speeds, hover)
}

/// Each target's hover slots (the fewest that meet C4, plus the choice's
/// extra ones) and covariance scale ([`hover_slots`]), within C6.
fn hover_counts(sc: &Scenario, choice: &Choice) -> Result<Vec<(usize, f64)>> {
    let mut hover = vec![(0usize, 1.0f64); sc.e()];
    for (e, h) in hover.iter_mut().enumerate() {
        *h = hover_slots(sc, e)?;
        h.0 += choice.extra_hover.get(e).copied().unwrap_or(0);
        if h.0 as i64 > sc.targets[e].max_sensing_slots {
            return Err(Error::NotFound(format!(
                "target {}: {} hover slots exceed max_sensing_slots = {} (C6)",
                sc.targets[e].name, h.0, sc.targets[e].max_sensing_slots
            )));
        }
    }
    Ok(hover)
}

/// The legs of the heuristic's polyline (leg li from node li to li + 1)
/// with the kinematic limits they are flown under.
struct Legs<'a> {
    sc: &'a Scenario,
    nodes: Vec<Node>,
    /// (first node, last node) of each leg.
    legs: Vec<(usize, usize)>,
    /// Each leg's length, m.
    lens: Vec<f64>,
    dt: f64,
    /// a_max·δt, the largest speed change per slot (C9).
    a: f64,
    v_max: f64,
    /// N, the mission's slots.
    n_total: usize,
}

impl<'a> Legs<'a> {
    fn new(sc: &'a Scenario, nodes: Vec<Node>) -> Legs<'a> {
        let legs: Vec<(usize, usize)> = (0..nodes.len() - 1).map(|i| (i, i + 1)).collect();
        let lens = legs
            .iter()
            .map(|&(i, j)| horizontal_distance(nodes[i].p, nodes[j].p))
            .collect();
        let dt = sc.dt();
        Legs {
            sc,
            nodes,
            legs,
            lens,
            dt,
            a: sc.uav.a_max_mps2 * dt,
            v_max: sc.uav.v_max_mps,
            n_total: sc.n_slots(),
        }
    }

    /// Corner speed limit c_geom at node i (2c sin(φ/2) ≤ a).
    fn corner_limit(&self, i: usize) -> f64 {
        let d1 = vec2(direction(self.nodes[i - 1].p, self.nodes[i].p));
        let d2 = vec2(direction(self.nodes[i].p, self.nodes[i + 1].p));
        let two_sin = (d2 - d1).norm(); // = 2 sin(φ/2)
        if two_sin <= 1e-12 {
            self.v_max
        } else {
            (self.a / two_sin).min(self.v_max)
        }
    }

    /// How a leg's slot next to `node` is tied to it, with the corner speed
    /// `corner_speed` at a user corner.
    fn boundary(&self, node: usize, corner_speed: f64) -> Boundary {
        let (a, v_max, mission) = (self.a, self.v_max, &self.sc.mission);
        match self.nodes[node].kind {
            NodeKind::Start => Boundary::AtMost(if mission.start_at_rest { a } else { v_max }),
            NodeKind::End => Boundary::AtMost(if mission.end_at_rest { a } else { v_max }),
            NodeKind::Target(_) => Boundary::AtMost(a),
            NodeKind::User => Boundary::Exact(corner_speed.min(self.corner_limit(node))),
        }
    }

    /// The fewest slots of each leg at cruise speed ≤ `v` (None if a leg
    /// cannot be flown in N slots).
    fn slots_for(&self, v: f64) -> Option<Vec<usize>> {
        self.legs
            .iter()
            .zip(&self.lens)
            .map(|(&(i, j), &l)| self.min_slots_at(l, v, i, j, v))
            .collect()
    }

    fn min_slots_at(&self, len: f64, v: f64, i: usize, j: usize, corner: f64) -> Option<usize> {
        min_slots(
            len,
            self.dt,
            v,
            self.boundary(i, corner),
            self.boundary(j, corner),
            self.a,
            self.v_max,
            self.n_total,
        )
    }

    /// Fewest slots per leg at v_max; a leg that needs more than N counts as N + 1.
    fn fastest(&self) -> Vec<usize> {
        self.legs
            .iter()
            .zip(&self.lens)
            .map(|(&(i, j), &l)| {
                self.min_slots_at(l, self.v_max, i, j, self.v_max)
                    .unwrap_or(self.n_total + 1)
            })
            .collect()
    }

    /// The error when even v_max does not reach the end within T: it names
    /// the first target that cannot be reached in time, else the end point.
    fn out_of_reach(&self, fastest: &[usize], hover: &[(usize, f64)], hover_total: usize) -> Error {
        let (sc, n_total) = (self.sc, self.n_total);
        let mut used = 0usize;
        for (li, &(_, j)) in self.legs.iter().enumerate() {
            used += fastest[li];
            if let NodeKind::Target(e) = self.nodes[j].kind {
                used += hover[e].0;
                if used > n_total {
                    let t = &sc.targets[e];
                    return Error::NotFound(format!(
                        "target {} at {:?} is out of reach within T = {} s: flying at v_max = {} m/s \
                         (a_max = {} m/s²) along the shortest path and hovering {} slot(s) for sensing \
                         needs {} slots up to it",
                        t.name, t.position, sc.mission.duration_s, self.v_max, sc.uav.a_max_mps2, hover[e].0, used
                    ));
                }
            }
        }
        Error::NotFound(format!(
            "the end point {:?} is out of reach within T = {} s: the shortest path through the targets at v_max = {} m/s \
             with {} hover slots needs {} slots, N = {n_total}",
            sc.mission.end,
            sc.mission.duration_s,
            self.v_max,
            hover_total,
            fastest.iter().sum::<usize>() + hover_total
        ))
    }

    /// Each leg's slots and the cruise speed: the power-minimising speed v*
    /// if the budget allows it, else the lowest speed in [v*, v_max] whose
    /// slots fit (bisection).
    fn cruise_slots(&self, budget: usize, fastest: &[usize]) -> (Vec<usize>, f64) {
        let (v_star, _) = min_power_speed(&self.sc.uav.rotor, self.v_max);
        let mut cruise = v_star;
        let mut m = self.slots_for(v_star).unwrap_or_else(|| fastest.to_vec());
        if m.iter().sum::<usize>() > budget {
            let (mut lo, mut hi) = (v_star, self.v_max);
            m = fastest.to_vec();
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                match self.slots_for(mid) {
                    Some(s) if s.iter().sum::<usize>() <= budget => {
                        hi = mid;
                        m = s;
                    }
                    _ => lo = mid,
                }
            }
            cruise = hi;
        }
        (m, cruise)
    }

    /// Spreads the spare slots of the budget over the legs that fly fastest.
    fn spread_spare(&self, m: &mut [usize], budget: usize) -> Result<()> {
        let lens = &self.lens;
        let mut spare = budget - m.iter().sum::<usize>();
        let movable: Vec<usize> = (0..self.legs.len()).filter(|&i| lens[i] > 1e-9).collect();
        if movable.is_empty() && spare > 0 {
            return Err(Error::NotFound(
                "start, targets and end coincide and no leg can absorb the spare time; hovering longer than the sensing slots is not modelled".into(),
            ));
        }
        while spare > 0 {
            let Some(&i) = movable
                .iter()
                .max_by(|&&x, &&y| (lens[x] / m[x] as f64).total_cmp(&(lens[y] / m[y] as f64)))
            else {
                break;
            };
            m[i] += 1;
            spare -= 1;
        }
        Ok(())
    }

    /// Moves one slot per (from, to) between legs (the outer search's choice).
    fn apply_moves(&self, m: &mut [usize], moves: &[(usize, usize)]) -> Result<()> {
        for &(from, to) in moves {
            if from >= m.len() || to >= m.len() || m[from] <= 1 || self.lens[to] <= 1e-9 {
                return Err(Error::BadInput(format!(
                    "cannot move a slot from leg {from} to leg {to}"
                )));
            }
            m[from] -= 1;
            m[to] += 1;
        }
        Ok(())
    }

    /// Leg li's speed profile with the given corner speeds at its ends.
    fn leg_profile(&self, li: usize, m: &[usize], corner_speed: &[f64]) -> Option<Vec<f64>> {
        let (i, j) = self.legs[li];
        leg_speeds(
            self.lens[li],
            m[li],
            self.dt,
            self.boundary(i, corner_speed[i]),
            self.boundary(j, corner_speed[j]),
            self.a,
            self.v_max,
        )
    }

    /// Per-leg speeds; corners at the slower adjacent leg's mean speed, and
    /// where a leg has no profile, both its corners slowed to a/2 (any turn
    /// is then within a_max) and the previous leg's profile redone.
    fn speed_profiles(&self, m: &[usize], cruise: f64) -> Result<Vec<Vec<f64>>> {
        let n_nodes = self.nodes.len();
        let mean = |li: usize| {
            if m[li] == 0 {
                cruise
            } else {
                self.lens[li] / (m[li] as f64 * self.dt)
            }
        };
        let mut corner_speed: Vec<f64> = (0..n_nodes)
            .map(|i| {
                if i == 0 || i == n_nodes - 1 {
                    0.0
                } else {
                    mean(i - 1).min(mean(i)).min(self.corner_limit(i))
                }
            })
            .collect();
        let mut speeds: Vec<Vec<f64>> = Vec::with_capacity(self.legs.len());
        for (li, &(i, j)) in self.legs.iter().enumerate() {
            let mut got = self.leg_profile(li, m, &corner_speed);
            if got.is_none() {
                corner_speed[i] = corner_speed[i].min(0.5 * self.a);
                corner_speed[j] = corner_speed[j].min(0.5 * self.a);
                if li > 0 {
                    speeds[li - 1] = self
                        .leg_profile(li - 1, m, &corner_speed)
                        .ok_or_else(|| Error::Internal(format!("leg {li} has no speed profile")))?;
                }
                got = self.leg_profile(li, m, &corner_speed);
            }
            speeds.push(got.ok_or_else(|| {
                Error::Internal(format!(
                    "leg {} ({} m in {} slots) has no speed profile",
                    li + 1,
                    self.lens[li],
                    m[li]
                ))
            })?);
        }
        Ok(speeds)
    }

    /// The slots: each leg at its speeds, then the hover at its end node if
    /// it is a target; positions from the legs' nodes (exact at every node,
    /// no drift) and velocities re-derived from them (C8 holds exactly).
    fn assemble(&self, speeds: &[Vec<f64>], hover: &[(usize, f64)]) -> Result<Trajectory> {
        let (n_total, dt, nodes) = (self.n_total, self.dt, &self.nodes);
        let mut velocities = Vec::with_capacity(n_total);
        let mut sensing = Vec::with_capacity(n_total);
        let mut positions = Vec::with_capacity(n_total);
        for (li, &(i, j)) in self.legs.iter().enumerate() {
            let d = vec2(direction(nodes[i].p, nodes[j].p));
            let mut s = 0.0;
            for &u in &speeds[li] {
                velocities.push(point(d * u));
                sensing.push(None);
                positions.push(point(vec2(nodes[i].p) + d * s));
                s += u * dt;
            }
            if let NodeKind::Target(e) = nodes[j].kind {
                for _ in 0..hover[e].0 {
                    velocities.push([0.0, 0.0]);
                    sensing.push(Some(e));
                }
                positions.extend(std::iter::repeat_n(nodes[j].p, hover[e].0));
            }
        }
        if velocities.len() != n_total {
            return Err(Error::Internal(format!(
                "heuristic made {} slots, N = {n_total}",
                velocities.len()
            )));
        }
        for n in 0..n_total {
            let next = if n + 1 < n_total {
                positions[n + 1]
            } else {
                self.sc.mission.end
            };
            if sensing[n].is_none() {
                velocities[n] = point((vec2(next) - vec2(positions[n])) / dt);
            }
        }
        Ok(Trajectory {
            positions,
            velocities,
            sensing,
        })
    }
}

/// Beamformers for a fixed trajectory: in sensing slots, the whole
/// covariance c·R_d on the beam of the user it serves best; elsewhere
/// maximum-ratio beams w_k = √p_k h_k/‖h_k‖ for every user in every slot,
/// with per-user powers p_k raised until every average rate meets R_min
/// with a 1 % margin (C2), within C1. Where those fall short (nearly
/// parallel channels: the users' beams interfere), beams by scheduling
/// ([`scheduled_beams`]: the users served in turn, zero-forcing among the
/// separable ones in a slot) on the same trajectory and sensing beams.
pub fn heuristic_beams(sc: &Scenario, traj: &Trajectory) -> Result<Vec<Vec<CVec>>> {
    let mrt = MaxRatio::new(sc, traj)?;
    let target: Vec<f64> = sc
        .users
        .iter()
        .map(|u| u.min_rate_bps_hz * 1.01 + 1e-6)
        .collect();
    let (p, met) = mrt.powers(&target);
    if met && p.iter().sum::<f64>() <= sc.p_max_w() {
        return Ok(mrt.build(&p));
    }
    let why = mrt.shortfall(&p);
    scheduled_beams(sc, &mrt.chans, &mrt.fixed, Grouping::ZeroForcing)
        .map_err(|e| Error::NotFound(format!("{why}; {e}")))
}

/// The maximum-ratio beams of a trajectory for given per-user powers: the
/// channels, the sensing slots' fixed beams and the communication slots'
/// unit directions.
struct MaxRatio<'a> {
    sc: &'a Scenario,
    /// h_k at each slot's position.
    chans: Vec<Vec<CVec>>,
    /// The sensing slots' beams (None: a communication slot).
    fixed: Vec<Option<Vec<CVec>>>,
    /// h_k/‖h_k‖ per slot.
    dirs: Vec<Vec<CVec>>,
    /// Per slot, |h_kᴴ d_j|² (user k, direction j) in a communication slot,
    /// or user k's rate with the fixed beams of a sensing slot (`fixed[i][k][0]`).
    gains: Vec<Vec<Vec<f64>>>,
}

impl<'a> MaxRatio<'a> {
    fn new(sc: &'a Scenario, traj: &Trajectory) -> Result<MaxRatio<'a>> {
        let (k, m) = (sc.k(), sc.m());
        let n = traj.positions.len();
        let spacing = sc.uav.antenna_spacing_wavelengths;
        let chans: Vec<Vec<CVec>> = traj
            .positions
            .iter()
            .map(|&q| {
                sc.users
                    .iter()
                    .map(|u| user_channel(q, u.position, sc.altitude(), m, spacing, sc.beta0()))
                    .collect()
            })
            .collect();
        let mut scales = vec![1.0; sc.e()];
        for (e, s) in scales.iter_mut().enumerate() {
            *s = hover_slots(sc, e)?.1;
        }
        let a0 = steering_vector_cos(1.0, m, spacing);
        let zero = CVec::zeros(m);
        // Sensing-slot beams are fixed; communication beams are unit directions.
        let mut fixed: Vec<Option<Vec<CVec>>> = vec![None; n];
        for i in 0..n {
            if let Some(e) = traj.sensing[i] {
                // Off the centre (pulled_nodes) the scale for that point.
                let q = traj.positions[i];
                let scale = if horizontal_distance(q, sc.targets[e].position) < 1e-9 {
                    scales[e]
                } else {
                    let slots = traj.sensing.iter().filter(|s| **s == Some(e)).count();
                    hover_scale(sc, e, q, slots).ok_or_else(|| {
                        Error::NotFound(format!(
                            "target {}: hovering {:.2} m off its centre, {slots} slot(s) cannot meet its SNR threshold within C1 and C3",
                            sc.targets[e].name,
                            horizontal_distance(q, sc.targets[e].position)
                        ))
                    })?
                };
                let amp = (scale * sc.p_d_w() / m as f64).sqrt();
                let Some(best) = (0..k).max_by(|&x, &y| {
                    chans[i][x]
                        .dotc(&a0)
                        .norm_sqr()
                        .total_cmp(&chans[i][y].dotc(&a0).norm_sqr())
                }) else {
                    return Err(Error::BadInput("the scenario has no user".into()));
                };
                let mut b = vec![zero.clone(); k];
                b[best] = &a0 * Complex64::new(amp, 0.0);
                fixed[i] = Some(b);
            }
        }
        let dirs: Vec<Vec<CVec>> = chans
            .iter()
            .map(|hs| {
                hs.iter()
                    .map(|h| h / Complex64::new(h.norm(), 0.0))
                    .collect()
            })
            .collect();
        let noise = sc.user_noise_w();
        let gains = (0..n)
            .map(|i| {
                (0..k)
                    .map(|kk| match &fixed[i] {
                        Some(b) => vec![rate(sinr(&chans[i][kk], b, kk, None, noise))],
                        None => dirs[i]
                            .iter()
                            .map(|d| chans[i][kk].dotc(d).norm_sqr())
                            .collect(),
                    })
                    .collect()
            })
            .collect();
        Ok(MaxRatio {
            sc,
            chans,
            fixed,
            dirs,
            gains,
        })
    }

    /// Every slot's beams with user powers `p`.
    fn build(&self, p: &[f64]) -> Vec<Vec<CVec>> {
        let k = self.sc.k();
        (0..self.chans.len())
            .map(|i| match &self.fixed[i] {
                Some(b) => b.clone(),
                None => (0..k)
                    .map(|kk| &self.dirs[i][kk] * Complex64::new(p[kk].sqrt(), 0.0))
                    .collect(),
            })
            .collect()
    }

    /// User kk's average rate (C2) with these beams.
    fn avg_rate(&self, beams: &[Vec<CVec>], kk: usize) -> f64 {
        let n = self.chans.len();
        let noise = self.sc.user_noise_w();
        (0..n)
            .map(|i| rate(sinr(&self.chans[i][kk], &beams[i], kk, None, noise)))
            .sum::<f64>()
            / n as f64
    }

    /// User kk's average rate with the beams of powers `p` (as
    /// `avg_rate(&build(p), kk)`, from the gains table, without building
    /// the beams: the powers' bisection calls it ~10⁵ times).
    fn avg_rate_at(&self, p: &[f64], kk: usize) -> f64 {
        let noise = self.sc.user_noise_w();
        let total: f64 = self
            .gains
            .iter()
            .zip(&self.fixed)
            .map(|(g, f)| match f {
                Some(_) => g[kk][0],
                None => {
                    let g = &g[kk];
                    let interference: f64 =
                        (0..p.len()).filter(|&j| j != kk).map(|j| p[j] * g[j]).sum();
                    rate(p[kk] * g[kk] / (interference + noise))
                }
            })
            .sum();
        total / self.gains.len() as f64
    }

    /// The powers, user by user, each the least (bisection in [0, P_max])
    /// that meets its `target` rate with the others' current powers, in
    /// rounds until no power changes and every rate meets R_min (at most
    /// 200 rounds); with whether the rates were met. From p = 0 the rounds
    /// only raise powers (more interference needs more power: Yates's
    /// standard interference function), so a user at P_max short of its
    /// rate, or Σ p > P_max (C1), ends the rounds unmet at once.
    fn powers(&self, target: &[f64]) -> (Vec<f64>, bool) {
        let sc = self.sc;
        let k = sc.k();
        let p_max = sc.p_max_w();
        let mut p = vec![0.0; k];
        let mut met = false;
        for _round in 0..200 {
            let before = p.clone();
            for kk in 0..k {
                let mut trial = p.clone();
                trial[kk] = 0.0;
                if self.avg_rate_at(&trial, kk) >= target[kk] {
                    p[kk] = 0.0;
                    continue;
                }
                let (mut lo, mut hi) = (0.0, p_max);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    trial[kk] = mid;
                    if self.avg_rate_at(&trial, kk) >= target[kk] {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                p[kk] = hi;
                if lo >= p_max * (1.0 - 1e-12) || p.iter().sum::<f64>() > p_max {
                    return (p, false);
                }
            }
            let beams = self.build(&p);
            met = (0..k)
                .all(|kk| self.avg_rate(&beams, kk) >= sc.users[kk].min_rate_bps_hz * (1.0 + 1e-4));
            let change = p
                .iter()
                .zip(&before)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if met && change <= 1e-12 + 1e-9 * p.iter().cloned().fold(0.0, f64::max) {
                break;
            }
        }
        (p, met)
    }

    /// The error when the powers `p` do not meet every rate within P_max:
    /// it names the user furthest below its rate.
    fn shortfall(&self, p: &[f64]) -> Error {
        let sc = self.sc;
        let beams = self.build(p);
        let gap = |x: usize| self.avg_rate(&beams, x) - sc.users[x].min_rate_bps_hz;
        let Some(worst) = (0..sc.k()).min_by(|&x, &y| gap(x).total_cmp(&gap(y))) else {
            return Error::BadInput("the scenario has no user".into());
        };
        Error::NotFound(format!(
            "user {}: maximum-ratio beams within P_max = {} W reach only {:.3} of {} bps/Hz on the heuristic trajectory",
            sc.users[worst].name,
            sc.p_max_w(),
            self.avg_rate(&beams, worst),
            sc.users[worst].min_rate_bps_hz
        ))
    }
}

/// The whole heuristic decision: trajectory, schedule and beams.
pub fn heuristic_decision(sc: &Scenario, via: Via) -> Result<Decision> {
    decision_of_trajectory(sc, heuristic_trajectory(sc, via)?)
}

/// A trajectory with its schedule and the heuristic's beams
/// ([`heuristic_beams`]) as a decision.
pub fn decision_of_trajectory(sc: &Scenario, traj: Trajectory) -> Result<Decision> {
    let beams = heuristic_beams(sc, &traj)?;
    let n = traj.positions.len();
    Ok(Decision {
        positions: traj.positions,
        velocities: traj.velocities,
        sensing: traj.sensing,
        beams,
        sensing_beams: vec![None; n],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avg_rate_at_matches_the_built_beams() {
        // The gains table gives the same average rate as building the beams
        // w_k = √p_k h_k/‖h_k‖ and evaluating eq. (sinr) slot by slot
        // (paper-fig3's heuristic trajectory, its sensing slots included).
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml");
        let sc = Scenario::from_path(&path).expect("bundled scenario");
        let traj = heuristic_trajectory(&sc, Via::Targets).expect("trajectory");
        let mrt = MaxRatio::new(&sc, &traj).expect("channels");
        for p in [[1e-4, 2e-4], [0.0, 3e-5], [5e-3, 0.0]] {
            for kk in 0..2 {
                let (a, b) = (mrt.avg_rate_at(&p, kk), mrt.avg_rate(&mrt.build(&p), kk));
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "{p:?} user {kk}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn shortest_order_exhaustive_beats_greedy() {
        // start (0,0), end (10,0); points at x = 8, 2, 5 on the axis: best order 2, 5, 8.
        let o = shortest_order(
            [0.0, 0.0],
            [10.0, 0.0],
            &[[8.0, 0.0], [2.0, 0.0], [5.0, 0.0]],
        );
        assert_eq!(o, vec![1, 2, 0]);
    }

    #[test]
    fn leg_profile_from_rest_to_rest_hits_length() {
        // 100 m in 12 slots, δt = 1, a = 5 m/s per slot, v_max 15.
        let u = leg_speeds(
            100.0,
            12,
            1.0,
            Boundary::AtMost(5.0),
            Boundary::AtMost(5.0),
            5.0,
            15.0,
        )
        .unwrap();
        assert!((u.iter().sum::<f64>() - 100.0).abs() < 1e-9);
        assert!(u[0] <= 5.0 + 1e-12 && u[11] <= 5.0 + 1e-12);
        for w in u.windows(2) {
            assert!((w[1] - w[0]).abs() <= 5.0 + 1e-9);
        }
    }

    #[test]
    fn the_centre_scale_matches_the_heuristics_and_the_reach_keeps_c4() {
        // paper-fig3, t1 straight above: hover_scale at the centre is the
        // heuristic's c for its slot count (the same SNR formula, P_d·M·c
        // at nadir), and at hover_reach the largest scale still meets C4
        // while 1 m further out it does not (or the reach is the disc's).
        let sc = crate::scenario::bundled("paper-fig3");
        let (slots, c) = hover_slots(&sc, 0).expect("hover");
        let t = sc.targets[0].position;
        let here = hover_scale(&sc, 0, t, slots).expect("scale");
        assert!((here - c).abs() <= 1e-9 * c, "{here} vs {c}");
        let r = hover_reach(&sc, 0, slots).expect("reach");
        let d = sc.targets[0].hover_radius_m;
        let edge = d - crate::optimize::hover_points::flight_margin(d);
        assert!(r > 0.0 && r <= edge);
        let at = |r: f64| {
            slots as f64
                * crate::optimize::hover_points::nadir_beam_snr(
                    &sc,
                    0,
                    [t[0] + r, t[1]],
                    crate::optimize::hover_points::max_scale(&sc),
                )
        };
        assert!(at(r) >= sc.snr_threshold(0));
        assert!(r >= edge - 1e-9 || at(r + 1.0) < sc.snr_threshold(0));
    }
}
