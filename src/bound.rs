//! A certified lower bound on the average power (the objective of P1) that
//! ANY feasible plan of a scenario must spend (issue 9). It uses only the
//! scenario and the models, so it sits upstream of the optimiser; the proof
//! of every ingredient is in the README ("Lower bound: proof").
//!
//! Ingredients (all valid for every plan that the evaluator accepts, i.e. with
//! the evaluator's 1e-6 relative tolerance on every constraint, see [`SLACK`]):
//!
//! - (a) sensing: each target e needs n_e ≥ ⌈SNR_e^th / s_e⌉ hover slots (C4),
//!   s_e the best per-slot SNR that C3 and C1 allow (straight above the
//!   target, C7), each flown at P(0) (C10) and transmitting Tr(R) ≥ (1 − tol)·P_d (C3);
//! - (b) path: the UAV flies at least the shortest path start → the hover
//!   discs of all targets (any order) → end (C7, C8);
//! - (c) Jensen: the flying slots cost at least the convex minorant of P(V) on
//!   [0, v_max] (C10) at their average speed;
//! - (d) ramps: a speed profile changes by at most a_max·δt per slot (C9) and
//!   is at rest at every hover and at the start / end, so every leg between
//!   two rest points pays its ramp slots (a Lagrangian bound over λ ≥ 0 on the
//!   distance, exact over the slot allocation);
//! - (e) rates: C2 with interference dropped and Jensen / water-filling over the
//!   best channel gain each slot's reachable positions can give.

use std::fmt;

use crate::model::horizontal_distance;
use crate::model::power::{blade_and_parasite_power, induced_power};
use crate::model::sensing::snr_scale;
use crate::scenario::{Rotor, Scenario};

/// Relative slack of every constraint in the bound: the bound holds for every
/// plan whose constraints hold to within `SLACK` relative (the evaluator's
/// tolerance, `evaluate::REL_TOL`, must not exceed it).
pub const SLACK: f64 = 1e-6;

/// Absolute speed a sensing slot may have and still count as hovering (the
/// evaluator's C10 check on sensing slots).
pub const HOVER_SPEED_SLACK: f64 = 1e-6;

/// The final value is lowered by this relative amount against floating-point
/// rounding in the sums.
const ROUNDING_GUARD: f64 = 1e-9;

/// Cells of the grids on which P(V) is minorised (split among the caps).
const CELL_BUDGET: usize = 1 << 17;

/// Ramp steps tracked exactly; higher ramp caps are rounded up to v_max (a lower, still valid bound).
const MAX_RAMP_STEPS: usize = 4096;

/// How the shortest path (b) was bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathMethod {
    /// No target to visit: the straight line start → end.
    Direct,
    /// Every order of the targets, each with a dual (touring-discs) certificate.
    Permutations,
    /// Held–Karp over the disc-to-disc gaps (order-exact, discs relaxed).
    HeldKarp,
    /// Minimum spanning tree over the disc-to-disc gaps.
    SpanningTree,
}

/// The bound and its ingredients. Powers ending in `_w` are averages over the
/// N slots, i.e. on the scale of the plan's `average_power_w`.
#[derive(Debug, Clone, PartialEq)]
pub struct LowerBound {
    /// The certified lower bound on `average_power_w`.
    pub lower_bound_w: f64,
    /// Propulsion part: hover slots + the flying slots (max of (c) and (d)).
    pub propulsion_w: f64,
    /// Transmit part: max of the sensing and the rate bounds.
    pub transmit_w: f64,
    /// (a) n_e per target.
    pub hover_slots: Vec<usize>,
    /// (a) the hover slots' propulsion, Σ n_e · P(0) / N.
    pub hover_w: f64,
    /// (b) lower bound on the distance flown, m.
    pub min_path_m: f64,
    pub path_method: PathMethod,
    /// N − Σ n_e.
    pub flying_slots: usize,
    /// Legs between rest points that (d) accounts for.
    pub legs: usize,
    /// (c) the flying slots' propulsion by Jensen on the convex minorant.
    pub jensen_w: f64,
    /// (d) the flying slots' propulsion with the ramps.
    pub ramps_w: f64,
    /// (a) the sensing slots' transmit power.
    pub sensing_transmit_w: f64,
    /// (e) the users' rate requirements.
    pub rate_transmit_w: f64,
    /// Set when the bound's own relaxation has no solution: then no plan is
    /// feasible and the value is only the part that could be computed.
    pub infeasible: Option<String>,
}

impl fmt::Display for LowerBound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "lower bound {:.4} W = propulsion {:.4} W (hover {:.4} W for {:?} slots; {} flying slots over ≥ {:.2} m in {} legs: \
             Jensen {:.4} W, ramps {:.4} W) + transmit {:.5} W (sensing {:.5} W, rates {:.3e} W)",
            self.lower_bound_w,
            self.propulsion_w,
            self.hover_w,
            self.hover_slots,
            self.flying_slots,
            self.min_path_m,
            self.legs,
            self.jensen_w,
            self.ramps_w,
            self.transmit_w,
            self.sensing_transmit_w,
            self.rate_transmit_w
        )?;
        if let Some(r) = &self.infeasible {
            write!(f, "; no plan can be feasible: {r}")?;
        }
        Ok(())
    }
}

/// An upper limit as the evaluator's `within` reads it: x + SLACK·max(|x|, 1e-9).
fn up(x: f64) -> f64 {
    x + SLACK * x.abs().max(1e-9)
}

/// A lower limit as the evaluator's `within` reads it: a requirement `th ≤ got`
/// passes for every got ≥ min(th/(1+SLACK), th − SLACK·1e-9).
fn down(x: f64) -> f64 {
    (x / (1.0 + SLACK)).min(x - SLACK * 1e-9)
}

/// The scenario's limits, relaxed by the evaluator's tolerance.
struct Relaxed {
    v_max: f64,
    /// Speed change per slot between two slots, including the hover slack.
    dv: f64,
    /// Speed of a "hovering" slot.
    eps_v: f64,
    /// Total distance the tolerances can fake (position links and hover drift), m.
    eps_dist: f64,
    p_max: f64,
    /// Largest ‖ΣW − R_d‖_F in a sensing slot (C3).
    c3_dev: f64,
}

fn relaxed(sc: &Scenario) -> Relaxed {
    let n = sc.n_slots() as f64;
    let scale = sc
        .mission
        .start
        .iter()
        .chain(sc.mission.end.iter())
        .fold(1.0f64, |a, x| a.max(x.abs()));
    let eps_v = HOVER_SPEED_SLACK;
    Relaxed {
        v_max: up(sc.uav.v_max_mps),
        dv: up(sc.uav.a_max_mps2 * sc.dt()) + eps_v,
        eps_v,
        // N + 1 position links (start, N − 1 slot links, end), each off by ≤ SLACK·scale,
        // and ≤ N hover slots drifting at ≤ eps_v.
        eps_dist: (n + 1.0) * SLACK * scale * (1.0 + 1e-9) + n * eps_v * sc.dt(),
        p_max: up(sc.p_max_w()),
        c3_dev: up(sc.sensing.beampattern_tolerance * sc.p_d_w()),
    }
}

/// (a) The best SNR one sensing slot of target `e` can add to Γ_e (C4):
/// c_e(q)·aᴴRa ≤ c_e(d_e) · M · min(P_d + ‖R − R_d‖_F, Tr R) with
/// c_e(q) = ϑβ₀²/(16πΨ⁴σ_e²) largest at Ψ = H (straight above), aᴴR_d a ≤ P_d M,
/// |aᴴ(R − R_d)a| ≤ ‖R − R_d‖_F ‖a‖² (C3), aᴴRa ≤ ‖a‖² λ_max(R) ≤ M Tr R (C1).
pub fn best_slot_snr(sc: &Scenario, e: usize) -> f64 {
    best_slot_snr_with(
        sc,
        e,
        sc.sensing.beampattern_tolerance * sc.p_d_w(),
        sc.p_max_w(),
    )
}

fn best_slot_snr_with(sc: &Scenario, e: usize, c3_dev: f64, p_max: f64) -> f64 {
    let t = &sc.targets[e];
    let c = snr_scale(
        t.position,
        t.position,
        sc.altitude(),
        t.rcs_m2,
        sc.beta0(),
        sc.sensing_noise_w(),
    );
    c * sc.m() as f64 * (sc.p_d_w() + c3_dev).min(p_max)
}

/// Smallest count n with n·per_slot ≥ need, rounded so that a float error can
/// only lower it.
fn slots_needed(need: f64, per_slot: f64) -> usize {
    if need <= 0.0 {
        return 0;
    }
    let x = need / per_slot * (1.0 - 1e-12);
    (x.ceil().max(1.0)) as usize
}

/// (e) min Σ_n p_n subject to Σ_n log2(1 + g_n p_n) ≥ bits, p ≥ 0: water-filling,
/// p_n = (μ − 1/g_n)⁺. With all g_n = g over N slots and bits = N·R this is
/// N(2^R − 1)/g, the single-user closed form. Infinite when no gain is positive.
pub fn water_filling_power(gains: &[f64], bits: f64) -> f64 {
    if bits <= 0.0 {
        return 0.0;
    }
    let mut g: Vec<f64> = gains.iter().copied().filter(|x| *x > 0.0).collect();
    if g.is_empty() {
        return f64::INFINITY;
    }
    g.sort_by(|a, b| b.total_cmp(a));
    let mut sum_log = 0.0;
    for a in 1..=g.len() {
        sum_log += g[a - 1].log2();
        // a·log2 μ + Σ_{i≤a} log2 g_i = bits
        let log_mu = (bits - sum_log) / a as f64;
        let next_inactive = a == g.len() || log_mu + g[a].log2() <= 0.0;
        if next_inactive {
            let mu = log_mu.exp2();
            return g[..a].iter().map(|gi| (mu - 1.0 / gi).max(0.0)).sum();
        }
    }
    unreachable!("the last active set always ends the loop")
}

/// Distance from p to the intersection of the discs (c1, r1) and (c2, r2);
/// 0 when the intersection is empty (nothing is reachable: any value is valid).
fn dist_to_lens(p: [f64; 2], c1: [f64; 2], r1: f64, c2: [f64; 2], r2: f64) -> f64 {
    let inside =
        |x: [f64; 2], c: [f64; 2], r: f64| horizontal_distance(x, c) <= r * (1.0 + 1e-9) + 1e-9;
    if inside(p, c1, r1) && inside(p, c2, r2) {
        return 0.0;
    }
    let proj = |c: [f64; 2], r: f64| -> [f64; 2] {
        let d = horizontal_distance(p, c);
        if d <= r {
            p
        } else {
            [c[0] + (p[0] - c[0]) * r / d, c[1] + (p[1] - c[1]) * r / d]
        }
    };
    let mut cands = Vec::new();
    let a = proj(c1, r1);
    if inside(a, c2, r2) {
        cands.push(a);
    }
    let b = proj(c2, r2);
    if inside(b, c1, r1) {
        cands.push(b);
    }
    // Circle intersection points.
    let d = horizontal_distance(c1, c2);
    if d > 0.0 && d <= r1 + r2 && d >= (r1 - r2).abs() {
        let x = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
        let h = (r1 * r1 - x * x).max(0.0).sqrt();
        let u = [(c2[0] - c1[0]) / d, (c2[1] - c1[1]) / d];
        let m = [c1[0] + u[0] * x, c1[1] + u[1] * x];
        cands.push([m[0] - u[1] * h, m[1] + u[0] * h]);
        cands.push([m[0] + u[1] * h, m[1] - u[0] * h]);
    }
    cands
        .iter()
        .map(|c| horizontal_distance(p, *c))
        .fold(f64::INFINITY, f64::min)
        .min(if cands.is_empty() { 0.0 } else { f64::INFINITY })
}

/// (e) Σ_k of the least total transmit power that meets user k's average rate
/// (C2): SINR_k ≤ ‖h_k‖²‖w_k‖²/σ_k² (interference only lowers it, Cauchy–Schwarz),
/// ‖h_k(q)‖² = β₀²M/(‖q − d_k‖² + H²) largest at the reachable position of
/// slot n nearest to d_k, then water-filling over the slots.
fn rate_transmit_total(sc: &Scenario, rel: &Relaxed) -> f64 {
    let n = sc.n_slots();
    let dt = sc.dt();
    let h2 = sc.altitude() * sc.altitude();
    let gain0 = sc.beta0() * sc.beta0() * sc.m() as f64 / sc.user_noise_w();
    let slack = rel.eps_dist;
    sc.users
        .iter()
        .map(|u| {
            let gains: Vec<f64> = (1..=n)
                .map(|slot| {
                    // q[slot − 1] is within (slot − 1)·v_max·δt of the start and
                    // (N − slot + 1)·v_max·δt of the end (C8, C10).
                    let r1 = (slot - 1) as f64 * rel.v_max * dt + slack;
                    let r2 = (n - slot + 1) as f64 * rel.v_max * dt + slack;
                    let d = dist_to_lens(u.position, sc.mission.start, r1, sc.mission.end, r2);
                    gain0 / (d * d + h2)
                })
                .collect();
            water_filling_power(&gains, n as f64 * down(u.min_rate_bps_hz))
        })
        .sum()
}

// ---------------------------------------------------------------- (b) path

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn unit(from: [f64; 2], to: [f64; 2]) -> [f64; 2] {
    let d = horizontal_distance(from, to);
    if d <= 0.0 {
        [0.0, 0.0]
    } else {
        [(to[0] - from[0]) / d, (to[1] - from[1]) / d]
    }
}

/// The dual certificate of the touring-discs problem: for |u_i| ≤ 1,
/// Σ_i ‖x_{i+1} − x_i‖ ≥ Σ_i u_i·(c_{i+1} − c_i) − Σ_{i interior} r_i ‖u_{i−1} − u_i‖
/// for every x_i in the disc (c_i, r_i); `pts` holds start, the discs in order, end
/// (radius 0 at start and end).
fn dual_tour_bound(pts: &[([f64; 2], f64)], u: &[[f64; 2]]) -> f64 {
    let mut s = 0.0;
    for i in 0..pts.len() - 1 {
        let d = sub(pts[i + 1].0, pts[i].0);
        s += u[i][0] * d[0] + u[i][1] * d[1];
    }
    for i in 1..pts.len() - 1 {
        let du = sub(u[i - 1], u[i]);
        s -= pts[i].1 * (du[0] * du[0] + du[1] * du[1]).sqrt();
    }
    s
}

/// A near-optimal point of the disc (c, r) for min ‖x − a‖ + ‖x − b‖ (only used
/// to pick the dual directions; any choice gives a valid certificate).
fn best_in_disc(a: [f64; 2], b: [f64; 2], c: [f64; 2], r: f64) -> [f64; 2] {
    let ab = sub(b, a);
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if l2 > 0.0 {
        (((c[0] - a[0]) * ab[0] + (c[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let p = [a[0] + t * ab[0], a[1] + t * ab[1]];
    if horizontal_distance(p, c) <= r {
        return p;
    }
    let at = |th: f64| [c[0] + r * th.cos(), c[1] + r * th.sin()];
    let f = |th: f64| {
        let x = at(th);
        horizontal_distance(x, a) + horizontal_distance(x, b)
    };
    let steps = 64;
    let step = std::f64::consts::TAU / steps as f64;
    let best = (0..steps)
        .map(|i| i as f64 * step)
        .min_by(|x, y| f(*x).total_cmp(&f(*y)))
        .unwrap_or(0.0);
    let (mut lo, mut hi) = (best - step, best + step);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let x1 = hi - g * (hi - lo);
        let x2 = lo + g * (hi - lo);
        if f(x1) <= f(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    at(0.5 * (lo + hi))
}

/// Certified lower bound on the length of the tour through the discs in this order.
fn refined_order_bound(pts: &[([f64; 2], f64)]) -> f64 {
    let mut x: Vec<[f64; 2]> = pts.iter().map(|p| p.0).collect();
    for _ in 0..40 {
        for i in 1..pts.len() - 1 {
            x[i] = best_in_disc(x[i - 1], x[i + 1], pts[i].0, pts[i].1);
        }
    }
    let u: Vec<[f64; 2]> = (0..pts.len() - 1).map(|i| unit(x[i], x[i + 1])).collect();
    dual_tour_bound(pts, &u)
}

/// Gap between two discs: every leg between them is at least this long.
fn gap(a: ([f64; 2], f64), b: ([f64; 2], f64)) -> f64 {
    (horizontal_distance(a.0, b.0) - a.1 - b.1).max(0.0)
}

/// (b) A lower bound on the length of any path start → a point of every disc
/// (any order) → end.
pub fn min_tour_length(
    start: [f64; 2],
    end: [f64; 2],
    discs: &[([f64; 2], f64)],
) -> (f64, PathMethod) {
    let e = discs.len();
    if e == 0 {
        return (horizontal_distance(start, end), PathMethod::Direct);
    }
    if e <= 8 {
        // Every order, first with the dual directions of the centre path
        // (cheap), then refined lazily from the most promising order.
        let mut perm: Vec<usize> = (0..e).collect();
        let mut orders: Vec<(f64, Vec<usize>)> = Vec::new();
        let pts_of = |p: &[usize]| -> Vec<([f64; 2], f64)> {
            std::iter::once((start, 0.0))
                .chain(p.iter().map(|&i| discs[i]))
                .chain(std::iter::once((end, 0.0)))
                .collect()
        };
        let centre = |pts: &[([f64; 2], f64)]| -> f64 {
            let u: Vec<[f64; 2]> = (0..pts.len() - 1)
                .map(|i| unit(pts[i].0, pts[i + 1].0))
                .collect();
            dual_tour_bound(pts, &u)
        };
        orders.push((centre(&pts_of(&perm)), perm.clone()));
        let mut c = vec![0usize; e];
        let mut i = 0;
        while i < e {
            if c[i] < i {
                if i % 2 == 0 {
                    perm.swap(0, i);
                } else {
                    perm.swap(c[i], i);
                }
                orders.push((centre(&pts_of(&perm)), perm.clone()));
                c[i] += 1;
                i = 0;
            } else {
                c[i] = 0;
                i += 1;
            }
        }
        orders.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best_refined = f64::INFINITY;
        for (j, (lb0, p)) in orders.iter().enumerate() {
            if *lb0 >= best_refined || j >= 400 {
                return (best_refined.min(*lb0), PathMethod::Permutations);
            }
            let r = refined_order_bound(&pts_of(p)).max(*lb0);
            best_refined = best_refined.min(r);
        }
        return (best_refined, PathMethod::Permutations);
    }
    let s = (start, 0.0);
    let t = (end, 0.0);
    if e <= 12 {
        // Held–Karp: best[mask][last] = shortest gap-path start → mask ending at last.
        let full = (1usize << e) - 1;
        let mut best = vec![f64::INFINITY; (full + 1) * e];
        for j in 0..e {
            best[(1 << j) * e + j] = gap(s, discs[j]);
        }
        for mask in 1..=full {
            for last in 0..e {
                let v = best[mask * e + last];
                if !v.is_finite() || mask & (1 << last) == 0 {
                    continue;
                }
                for nxt in 0..e {
                    if mask & (1 << nxt) != 0 {
                        continue;
                    }
                    let m2 = mask | (1 << nxt);
                    let w = v + gap(discs[last], discs[nxt]);
                    if w < best[m2 * e + nxt] {
                        best[m2 * e + nxt] = w;
                    }
                }
            }
        }
        let l = (0..e)
            .map(|j| best[full * e + j] + gap(discs[j], t))
            .fold(f64::INFINITY, f64::min);
        return (l, PathMethod::HeldKarp);
    }
    // Prim's MST over start, discs, end: a Hamiltonian path is a spanning tree.
    let nodes: Vec<([f64; 2], f64)> = std::iter::once(s)
        .chain(discs.iter().copied())
        .chain(std::iter::once(t))
        .collect();
    let n = nodes.len();
    let mut in_tree = vec![false; n];
    let mut dist = vec![f64::INFINITY; n];
    dist[0] = 0.0;
    let mut total = 0.0;
    for _ in 0..n {
        let (j, _) = (0..n)
            .filter(|&j| !in_tree[j])
            .map(|j| (j, dist[j]))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a node outside the tree");
        in_tree[j] = true;
        total += dist[j];
        for k in 0..n {
            if !in_tree[k] {
                dist[k] = dist[k].min(gap(nodes[j], nodes[k]));
            }
        }
    }
    (total, PathMethod::SpanningTree)
}

// ---------------------------------------------------------- propulsion minorant

/// A lower convex hull of points sorted by x.
#[derive(Debug, Clone)]
struct Hull {
    pts: Vec<(f64, f64)>,
}

impl Hull {
    fn new(points: impl Iterator<Item = (f64, f64)>) -> Hull {
        let mut h: Vec<(f64, f64)> = Vec::new();
        for p in points {
            while h.len() >= 2 {
                let (a, b) = (h[h.len() - 2], h[h.len() - 1]);
                // Drop b when it lies on or above the chord a → p.
                if (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0) <= 0.0 {
                    h.pop();
                } else {
                    break;
                }
            }
            h.push(p);
        }
        Hull { pts: h }
    }

    /// min over the points of y − κx (= min over the hull vertices).
    fn min_affine(&self, kappa: f64) -> f64 {
        // Slopes of the hull edges increase; the minimiser is the first vertex
        // whose outgoing edge has slope ≥ κ.
        let p = &self.pts;
        let (mut lo, mut hi) = (0usize, p.len() - 1);
        while lo < hi {
            let mid = (lo + hi) / 2;
            let slope = (p[mid + 1].1 - p[mid].1) / (p[mid + 1].0 - p[mid].0);
            if slope >= kappa {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        p[lo].1 - kappa * p[lo].0
    }

    /// The piecewise-linear convex function through the hull, at x in its range.
    fn eval(&self, x: f64) -> f64 {
        let p = &self.pts;
        let i = p.partition_point(|q| q.0 < x).clamp(1, p.len() - 1);
        let (a, b) = (p[i - 1], p[i]);
        if b.0 <= a.0 {
            return a.1.min(b.1);
        }
        a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
    }

    /// (x, y) of the lowest vertex.
    fn lowest(&self) -> (f64, f64) {
        self.pts
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a non-empty hull")
    }

    /// Largest edge slope.
    fn max_slope(&self) -> f64 {
        self.pts
            .windows(2)
            .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0))
            .fold(0.0, f64::max)
    }
}

/// On the cell [a, b] of [0, c], P(V) ≥ (blade + parasite)(a) + induced(b)
/// (the first part rises with V, the second falls): a step minorant of P.
/// `both_ends` gives the points (a, lo) and (b, lo) of every step (whose hull
/// is a convex minorant of P on [0, c]); otherwise only (b, lo), enough for
/// min_{V ≤ c} P(V) − κV ≥ min_cells (lo − κ b) with κ ≥ 0.
fn step_hull(rotor: &Rotor, c: f64, cells: usize, both_ends: bool) -> Hull {
    let h = c / cells as f64;
    let mut pts = Vec::with_capacity(if both_ends { 2 * cells } else { cells });
    let mut rise_a = blade_and_parasite_power(rotor, 0.0);
    for i in 0..cells {
        let a = i as f64 * h;
        let b = if i + 1 == cells {
            c
        } else {
            (i + 1) as f64 * h
        };
        let rise_b = blade_and_parasite_power(rotor, b);
        let lo = rise_a + induced_power(rotor, b);
        if both_ends {
            pts.push((a, lo));
        }
        pts.push((b, lo));
        rise_a = rise_b;
    }
    Hull::new(pts.into_iter())
}

/// Which end of a leg is at rest (V = 0 next to it, so the slot r steps away
/// flies at most r·a_max·δt, C9) or free (start / end not at rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Rest,
    Free,
}

#[derive(Debug, Clone, Copy)]
struct Leg {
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

/// The certified lower bound of `sc` (see the module docs and the README).
pub fn lower_bound(sc: &Scenario) -> LowerBound {
    let rel = relaxed(sc);
    let n = sc.n_slots();
    let nf = n as f64;
    let dt = sc.dt();
    let rotor = &sc.uav.rotor;
    let mut infeasible: Vec<String> = Vec::new();

    // (a) hover slots and the sensing slots' transmit power.
    let mut hover_slots = Vec::with_capacity(sc.e());
    let mut sensing_tx = 0.0;
    for (e, t) in sc.targets.iter().enumerate() {
        let th = down(sc.snr_threshold(e));
        let per_slot = best_slot_snr_with(sc, e, rel.c3_dev, rel.p_max);
        let ne = slots_needed(th, per_slot);
        if ne as i64 > t.max_sensing_slots {
            infeasible.push(format!(
                "target {} needs {ne} sensing slots at the best per-slot SNR, max_sensing_slots = {} (C4, C6)",
                t.name, t.max_sensing_slots
            ));
        }
        // Tr R ≥ ‖R‖_F ≥ ‖R_d‖_F − ‖R − R_d‖_F = P_d − dev (C3), and
        // Σ_slots M·c_e(d_e)·Tr R ≥ Σ_slots SNR ≥ th (C4).
        let c_nadir = per_slot / (sc.p_d_w() + rel.c3_dev).min(rel.p_max);
        let floor = (sc.p_d_w() - rel.c3_dev).max(0.0);
        sensing_tx += (ne as f64 * floor).max(if ne > 0 { th / c_nadir } else { 0.0 });
        hover_slots.push(ne);
    }
    let n_hover: usize = hover_slots.iter().sum();
    if n_hover > n {
        infeasible.push(format!("the targets need {n_hover} sensing slots, N = {n}"));
    }
    let n_hover_c = n_hover.min(n);
    let flying = n - n_hover_c;
    // A hover slot flies at ≤ ε_v: P ≥ (blade + parasite)(0) + induced(ε_v).
    let p_hover = blade_and_parasite_power(rotor, 0.0) + induced_power(rotor, rel.eps_v);

    // (b) the path through the hover discs of the targets that must be sensed.
    let discs: Vec<([f64; 2], f64)> = sc
        .targets
        .iter()
        .zip(&hover_slots)
        .filter(|(_, &ne)| ne > 0)
        .map(|(t, _)| (t.position, up(t.hover_radius_m)))
        .collect();
    let (start, end) = (sc.mission.start, sc.mission.end);
    let (path, path_method) = min_tour_length(start, end, &discs);
    let path = (path - rel.eps_dist).max(0.0);

    // (c) Jensen on the convex minorant φ of P on [0, v_max].
    let cells_each = (CELL_BUDGET / 4).max(1024);
    let phi = step_hull(rotor, rel.v_max, cells_each, true);
    let (v_phi, p_phi) = phi.lowest();
    let jensen = if flying == 0 {
        if path > 0.0 {
            infeasible.push("no slot is left to fly the path".into());
        }
        0.0
    } else {
        let v_avg = path / (flying as f64 * dt);
        if v_avg > rel.v_max {
            infeasible.push(format!(
                "the path of ≥ {path:.1} m needs an average {v_avg:.2} m/s > v_max over the {flying} flying slots"
            ));
            flying as f64 * p_phi
        } else {
            flying as f64 * phi.eval(v_avg.max(v_phi))
        }
    };

    // (d) legs between rest points, with the ramps.
    let start_side = if sc.mission.start_at_rest {
        Side::Rest
    } else {
        Side::Free
    };
    let end_side = if sc.mission.end_at_rest {
        Side::Rest
    } else {
        Side::Free
    };
    let shrink = |l: f64| (l - rel.eps_dist).max(0.0);
    let mut legs = Vec::new();
    let point = |p: [f64; 2]| (p, 0.0);
    if discs.is_empty() {
        legs.push(Leg {
            left: start_side,
            right: end_side,
            min_len: shrink(horizontal_distance(start, end)),
        });
    } else {
        let first = discs
            .iter()
            .map(|d| gap(point(start), *d))
            .fold(f64::INFINITY, f64::min);
        let last = discs
            .iter()
            .map(|d| gap(*d, point(end)))
            .fold(f64::INFINITY, f64::min);
        legs.push(Leg {
            left: start_side,
            right: Side::Rest,
            min_len: shrink(first),
        });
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
    }
    let mut caps = Vec::new();
    for r in 1..=MAX_RAMP_STEPS {
        let c = rel.eps_v + r as f64 * rel.dv;
        if c >= rel.v_max {
            break;
        }
        caps.push(c);
    }
    let ramps = Ramps {
        caps,
        v_max: rel.v_max,
    };
    let min_slots: Vec<usize> = legs
        .iter()
        .map(|l| ramps.min_slots(l, l.min_len / dt, flying))
        .collect();
    let ramp_total = if min_slots.iter().sum::<usize>() > flying {
        infeasible.push(format!(
            "the legs between rest points need {} flying slots at least, {flying} are left",
            min_slots.iter().sum::<usize>()
        ));
        0.0
    } else {
        let per_hull = (CELL_BUDGET / (ramps.caps.len() + 2)).max(1024);
        let problem = RampProblem {
            cap_hulls: ramps
                .caps
                .iter()
                .map(|&c| step_hull(rotor, c, per_hull, false))
                .collect(),
            full_hull: step_hull(rotor, rel.v_max, per_hull, false),
            legs: legs.clone(),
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
    };
    let flying_w = jensen.max(ramp_total);

    // (e) the users' rates.
    let mut rate_tx = rate_transmit_total(sc, &rel);
    if rate_tx > nf * rel.p_max {
        infeasible.push("the users' rates need more than P_max in every slot (C1, C2)".into());
        rate_tx = nf * rel.p_max;
    }
    let transmit = sensing_tx.max(rate_tx);
    let propulsion = n_hover_c as f64 * p_hover + flying_w;
    let guard = 1.0 - ROUNDING_GUARD;
    LowerBound {
        lower_bound_w: (propulsion + transmit) / nf * guard,
        propulsion_w: propulsion / nf,
        transmit_w: transmit / nf,
        hover_slots,
        hover_w: n_hover_c as f64 * p_hover / nf,
        min_path_m: path,
        path_method,
        flying_slots: flying,
        legs: legs.len(),
        jensen_w: jensen / nf,
        ramps_w: ramp_total / nf,
        sensing_transmit_w: sensing_tx / nf,
        rate_transmit_w: rate_tx / nf,
        infeasible: if infeasible.is_empty() {
            None
        } else {
            Some(infeasible.join("; "))
        },
    }
}

/// (average − bound) / bound: how far a plan's average power is above the
/// bound, as a fraction (0.01 = 1 % above).
pub fn gap_to_bound(average_power_w: f64, lower_bound_w: f64) -> f64 {
    (average_power_w - lower_bound_w) / lower_bound_w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::power::propulsion_power;
    use std::path::Path;

    fn fig3() -> Scenario {
        Scenario::from_path(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/missions/paper-fig3.toml"
        )))
        .expect("paper-fig3 parses")
    }

    #[test]
    fn best_slot_snr_and_hover_slots_on_fig3() {
        // Straight above, R = (1 + tol)·R_d: SNR = 1.1 × 4.66274 (the R_d value of
        // model::sensing's test: ϑβ₀²·P_d·M/(16π H⁴ σ_e²) = 6e-6/1.28680e-6) = 5.12902.
        let sc = fig3();
        let s = best_slot_snr(&sc, 0);
        assert!((s - 1.1 * 4.66274).abs() < 1e-4, "{s}");
        // 0 dB = 1 ≤ 5.129: one slot each.
        assert_eq!(lower_bound(&sc).hover_slots, vec![1, 1]);
        // 10 dB = 10: ⌈10/5.129⌉ = 2; 7.1 dB = 5.1286 < 5.12902: still 1; 7.11 dB = 5.140: 2.
        let mut sc2 = sc.clone();
        for (db, want) in [(10.0, 2), (7.1, 1), (7.11, 2)] {
            sc2.targets[0].snr_min_db = db;
            assert_eq!(lower_bound(&sc2).hover_slots[0], want, "{db} dB");
        }
    }

    #[test]
    fn sensing_transmit_floor_is_one_minus_tol_times_pd() {
        // Tr R ≥ P_d − tol·P_d = 0.9 W in each of the 2 sensing slots: 1.8 W / 55 slots.
        let b = lower_bound(&fig3());
        assert!(
            (b.sensing_transmit_w - 1.8 / 55.0).abs() < 1e-8,
            "{}",
            b.sensing_transmit_w
        );
        // 6.902 dB = 4.9 still fits one slot (≤ 5.129), but needs Tr R ≥ 4.9/4.66274 =
        // 1.05088 W > 0.9 W there: (1.05088 + 0.9)/55.
        let mut sc = fig3();
        sc.targets[0].snr_min_db = 10.0 * 4.9f64.log10();
        let b = lower_bound(&sc);
        assert_eq!(b.hover_slots, vec![1, 1]);
        let want = (4.9 / 4.66274 + 0.9) / 55.0;
        assert!(
            (b.sensing_transmit_w - want).abs() < 2e-7,
            "{}",
            b.sensing_transmit_w
        );
        // 30 dB = 1000 needs ⌈1000/5.129⌉ = 195 slots > max_sensing_slots = 5.
        let mut sc = fig3();
        sc.targets[0].snr_min_db = 30.0;
        let b = lower_bound(&sc);
        assert!(
            b.infeasible.as_deref().is_some_and(|r| r.contains("t1")),
            "{b}"
        );
    }

    #[test]
    fn water_filling_hand_values() {
        // Equal gains: N(2^R − 1)/g = 3·(2 − 1)/4 = 0.75 for R = 1 bit per slot.
        assert!((water_filling_power(&[4.0; 3], 3.0) - 0.75).abs() < 1e-12);
        // Gains 1 and 1/4, 1 bit: μ = 2 fills only the first: p = 2 − 1 = 1.
        assert!((water_filling_power(&[0.25, 1.0], 1.0) - 1.0).abs() < 1e-12);
        // 4 bits: μ = 8, p = (8 − 1) + (8 − 4) = 11; log2 8 + log2 2 = 4.
        assert!((water_filling_power(&[1.0, 0.25], 4.0) - 11.0).abs() < 1e-9);
        assert_eq!(water_filling_power(&[1.0], 0.0), 0.0);
        assert!(water_filling_power(&[0.0], 1.0).is_infinite());
    }

    #[test]
    fn rate_transmit_is_the_closed_form_when_the_user_is_always_reachable() {
        // Start = end = the user's position: every slot can be straight above it,
        // ‖h‖²/σ² = β₀²M/(H²σ²) = 1e-6·6/(1600·1e-14) = 3.75e5 per W.
        // Per user (2^R − 1)/g = 1/3.75e5 W per slot, 2 users: 5.3333e-6 W.
        let mut sc = fig3();
        sc.targets.clear();
        sc.mission.start = [150.0, 220.0];
        sc.mission.end = [150.0, 220.0];
        sc.users[1].position = [150.0, 220.0];
        let b = lower_bound(&sc);
        // (R relaxed by the evaluator's tolerance to 1/(1 + 1e-6).)
        let want = 2.0 * (2f64.powf(1.0 / (1.0 + SLACK)) - 1.0) / 3.75e5;
        assert!(
            (b.rate_transmit_w - want).abs() < 1e-12,
            "{}",
            b.rate_transmit_w
        );
        // On fig3 the first and last slots are far from the users: more than that.
        assert!(lower_bound(&fig3()).rate_transmit_w > 2.0 / 3.75e5);
    }

    #[test]
    fn dist_to_lens_cases() {
        // Discs (0,0) r 10 and (15,0) r 10 meet in the lens around x = 7.5.
        // (7.5, 0) is inside: 0. (-20, 0): nearest lens point is the lens tip (5, 0): 25.
        assert_eq!(
            dist_to_lens([7.5, 0.0], [0.0, 0.0], 10.0, [15.0, 0.0], 10.0),
            0.0
        );
        let d = dist_to_lens([-20.0, 0.0], [0.0, 0.0], 10.0, [15.0, 0.0], 10.0);
        assert!((d - 25.0).abs() < 1e-9, "{d}");
        // (7.5, 30): nearest are the circle crossings (7.5, ±√(100 − 56.25)) = (7.5, 6.614): 23.386.
        let d = dist_to_lens([7.5, 30.0], [0.0, 0.0], 10.0, [15.0, 0.0], 10.0);
        assert!((d - (30.0 - 43.75f64.sqrt())).abs() < 1e-9, "{d}");
    }

    #[test]
    fn tour_through_one_disc_is_the_exact_touching_path() {
        // (0,0) → disc (10,10) r 5 → (20,0): best touch point (10,5), 2√125 = 22.3607.
        // The centre-direction certificate alone gives 2√200 − 5·√2 = 21.213.
        let (l, m) = min_tour_length([0.0, 0.0], [20.0, 0.0], &[([10.0, 10.0], 5.0)]);
        assert_eq!(m, PathMethod::Permutations);
        let exact = 2.0 * 125f64.sqrt();
        assert!(l <= exact + 1e-12 && l > exact - 1e-6, "{l}");
    }

    #[test]
    fn tour_on_fig3_between_turn_bound_and_centre_path() {
        // Centre path 141.421 + 200 + 141.421 = 482.843 m; the two 45° turns
        // save at most 5·2 sin(22.5°) = 3.827 m each: ≥ 475.19 m.
        let sc = fig3();
        let discs: Vec<_> = sc.targets.iter().map(|t| (t.position, 5.0)).collect();
        let (l, _) = min_tour_length(sc.mission.start, sc.mission.end, &discs);
        assert!(l > 475.19 && l < 482.843, "{l}");
    }

    #[test]
    fn held_karp_and_spanning_tree_on_a_line() {
        // Points x = 1..9 (radius 0) between 0 and 10: every order is ≥ 10, the
        // sorted one is exactly 10 (Held–Karp, 9 points).
        let pts: Vec<_> = (1..=9).map(|i| ([i as f64, 0.0], 0.0)).collect();
        let (l, m) = min_tour_length([0.0, 0.0], [10.0, 0.0], &pts);
        assert_eq!(m, PathMethod::HeldKarp);
        assert!((l - 10.0).abs() < 1e-12, "{l}");
        // 13 points x = 1..13, radius 0.25: MST = 14 edges of 1 − 0.5 (inner)
        // and 1 − 0.25 (the two ends): 12·0.5 + 2·0.75 = 7.5.
        let pts: Vec<_> = (1..=13).map(|i| ([i as f64, 0.0], 0.25)).collect();
        let (l, m) = min_tour_length([0.0, 0.0], [14.0, 0.0], &pts);
        assert_eq!(m, PathMethod::SpanningTree);
        assert!((l - 7.5).abs() < 1e-12, "{l}");
    }

    #[test]
    fn power_minorants_stay_below_p() {
        let r = crate::model::power::paper_rotor();
        let phi = step_hull(&r, 15.0, 4096, true);
        for i in 0..=3000 {
            let v = 15.0 * i as f64 / 3000.0;
            assert!(phi.eval(v) <= propulsion_power(&r, v) + 1e-12, "φ({v})");
        }
        // Its minimum is just below P(10.21) = 126.14 W, and at 5 m/s it is
        // the chord from P(0) = 168.6 W to the tangent point near 6.3 m/s:
        // 142.66 W < P(5) = 143.73 W.
        let (v, p) = phi.lowest();
        assert!(
            (v - 10.21).abs() < 0.05 && p <= 126.1387 && p > 126.12,
            "{v} {p}"
        );
        assert!((phi.eval(5.0) - 142.658).abs() < 0.02, "{}", phi.eval(5.0));
        // w(5, 0) = min_{V ≤ 5} P(V) = P(5) = 143.733 W (P falls up to v*).
        let w5 = step_hull(&r, 5.0, 1 << 15, false).min_affine(0.0);
        assert!(w5 <= 143.7332 && w5 > 143.72, "{w5}");
    }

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

    #[test]
    fn fig3_breakdown_hand_values() {
        let b = lower_bound(&fig3());
        assert!(b.infeasible.is_none(), "{b}");
        // (a) hover: 2 × 168.6 W / 55.
        assert!(
            (b.hover_w - 2.0 * 168.6 / 55.0).abs() < 1e-9,
            "{}",
            b.hover_w
        );
        assert_eq!(b.flying_slots, 53);
        assert_eq!(b.legs, 3);
        // (c) time is loose (475 m / 53 slots = 8.97 m/s < v*): 53·P(v*)/55 = 121.5518 W,
        // less the minorant's grid error.
        assert!(
            b.jensen_w <= 121.5518 && b.jensen_w > 121.545,
            "{}",
            b.jensen_w
        );
        // (d) three rest-to-rest legs, each with two slots capped at 5 m/s and two at
        // 10 m/s: 53·P(v*) + 3·2·(P(5) + P(10) − 2P(v*)) = 6685.349 + 105.72 W → 123.4740 W / slot.
        assert!(
            b.ramps_w <= 123.4741 && b.ramps_w > 123.468,
            "{}",
            b.ramps_w
        );
        assert!((b.propulsion_w - (b.hover_w + b.ramps_w)).abs() < 1e-9);
        // Total: 6.1309 + 123.4728 + 0.0327 = 129.636 W.
        assert!((b.lower_bound_w - 129.636).abs() < 0.002, "{b}");
    }

    #[test]
    fn too_short_a_mission_is_proven_infeasible() {
        // 400 m of legs in 20 s cannot be flown at 15 m/s.
        let mut sc = fig3();
        sc.mission.duration_s = 20.0;
        let b = lower_bound(&sc);
        assert!(b.infeasible.is_some(), "{b}");
        assert!(b.lower_bound_w.is_finite());
    }

    #[test]
    fn gap_is_a_fraction_of_the_bound() {
        // (101 − 100)/100 = 0.01.
        assert!((gap_to_bound(101.0, 100.0) - 0.01).abs() < 1e-15);
    }
}
