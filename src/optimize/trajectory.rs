//! P4 (Section III-B): trajectory q[n] and velocity v[n] for fixed
//! beamformers and sensing schedule, by SCA with a trust region, solved with
//! Clarabel.
//!
//! - Kinematics C8 (erratum 7: q[n] = q[n−1] + v[n]·δt, slot n evaluated at
//!   q[n−1]), start and end fixed, C9 acceleration (from and to rest where the
//!   scenario says so), C10 speed, v = 0 in sensing slots.
//! - Sensing slots keep their positions (erratum 8: P4 as printed leaves C4
//!   out although the sensing SNR depends on q; pinning the hover positions
//!   keeps C4 and C7 exactly as P2 left them).
//! - Propulsion through Zeng's y-variable: P_o(1 + 3‖v‖²/U_tip²) + P_i·y +
//!   ½ r₀ρsA·‖v‖³, with C17 linearised, y⁻² ≤ yᵗ² + 2yᵗ(y − yᵗ) +
//!   (‖vᵗ‖² + 2vᵗ·(v − vᵗ))/v₀², y⁻² through a power cone; ‖v‖³ through a SOC
//!   and a power cone. The surrogate is an upper bound of P(‖v‖), tight at vᵗ.
//! - Rates: each slot's exact rate log2(1 + SINR_k(q)) with the fixed beams
//!   is expanded to first order in q[n−1] around the current point (the role
//!   of the paper's J_k and s_k expansions, C2a-hat/C2b-hat/C18, which are not
//!   global bounds either); C2c's average-rate constraint on the expansion.
//! - Because the expansion is not a bound, q moves inside a trust region
//!   (shrunk on rejection) and a step is accepted only if the exact evaluator
//!   says the new plan is feasible and its true objective is not larger.
//! - Baseline 1 (Section IV, erratum 10) runs P4 on a fixed polyline
//!   ([`P4Options::path`]): each moving waypoint stays on the segment it lies
//!   on ([`path_segment_block`]), re-assigned after every step, so only the
//!   speed profile along the path's arc length is free (same C9, C10 and
//!   propulsion surrogate).

use std::time::Instant;

use crate::error::Result;
use crate::evaluate::{finish_plan, Decision};
use crate::model::channel::{rate, sinr, user_channel};
use crate::model::horizontal_distance;
use crate::model::power::induced_factor;
use crate::model::CVec;
use crate::optimize::conic::{
    nonneg_block, pow_block, soc_block, zero_block, Affine, Block, ConicProblem, SolveSettings,
};
use crate::scenario::Scenario;

/// Options of P4's trust-region SCA.
#[derive(Debug, Clone)]
pub struct P4Options {
    /// Initial trust radius on each coordinate of q (m).
    pub trust_radius_m: f64,
    /// Stop when the trust radius falls below this (m).
    pub min_radius_m: f64,
    /// Largest number of P4 solves (accepted or rejected).
    pub max_steps: usize,
    /// Stop when an accepted step gains less than this, relative.
    pub rel_tol: f64,
    pub settings: SolveSettings,
    /// A fixed polyline (vertices in flight order, start to end) that every
    /// waypoint must stay on (baseline 1); None = free trajectory (Algorithm 1).
    pub path: Option<Vec<[f64; 2]>>,
}

impl Default for P4Options {
    fn default() -> Self {
        P4Options {
            trust_radius_m: 20.0,
            min_radius_m: 0.05,
            max_steps: 20,
            rel_tol: 1e-4,
            settings: SolveSettings::default(),
            path: None,
        }
    }
}

/// One P4 solve of the trust-region loop.
#[derive(Debug, Clone)]
pub struct P4Step {
    /// The exact objective of the candidate (None if the solve or the
    /// evaluation failed).
    pub objective_w: Option<f64>,
    pub accepted: bool,
    pub trust_radius_m: f64,
    /// Why a step was rejected (solver status, violated constraint, worse).
    pub note: String,
    pub seconds: f64,
    /// Clarabel's solve time of this step, s.
    pub solver_seconds: f64,
}

/// What P4 returns: the best decision found (the input if no step was accepted).
#[derive(Debug, Clone)]
pub struct P4Result {
    pub decision: Decision,
    pub objective_w: f64,
    pub steps: Vec<P4Step>,
}

/// Variable indices of one P4 instance (slot i is 0-based: it starts at
/// q[i] and flies v[i], so q[i+1] = q[i] + v[i]·δt).
#[derive(Debug, Clone)]
pub struct P4Vars {
    pub q: Vec<[usize; 2]>,
    pub v: Vec<[usize; 2]>,
    /// Zeng's y (induced-power factor) per slot.
    pub y: Vec<usize>,
    /// t ≥ y⁻² per slot.
    pub t: Vec<usize>,
    /// s ≥ ‖v‖ per slot.
    pub s: Vec<usize>,
    /// c ≥ ‖v‖³ per slot.
    pub c: Vec<usize>,
    /// The path segment (a, b) that q[i] is held on, per slot (None: free,
    /// fixed or hovering).
    pub segments: Vec<Option<([f64; 2], [f64; 2])>>,
}

fn var2(i: [usize; 2], c: f64) -> [Affine; 2] {
    [Affine::var(i[0], c), Affine::var(i[1], c)]
}

/// C8: q[i+1] − q[i] − v[i]·δt = 0.
pub fn kinematics_block(q0: [usize; 2], q1: [usize; 2], v: [usize; 2], dt: f64) -> Block {
    zero_block(
        (0..2)
            .map(|d| {
                Affine::var(q1[d], 1.0)
                    .plus_var(q0[d], -1.0)
                    .plus_var(v[d], -dt)
            })
            .collect(),
    )
}

/// q = point (start, end, or a pinned hover position).
pub fn fix_point_block(q: [usize; 2], point: [f64; 2]) -> Block {
    zero_block(
        (0..2)
            .map(|d| Affine::var(q[d], 1.0).plus_const(-point[d]))
            .collect(),
    )
}

/// C10: ‖v‖ ≤ v_max.
pub fn speed_block(v: [usize; 2], v_max: f64) -> Block {
    let [a, b] = var2(v, 1.0);
    soc_block(Affine::constant(v_max), vec![a, b])
}

/// C10 in a sensing slot: v = 0.
pub fn hover_block(v: [usize; 2]) -> Block {
    zero_block(var2(v, 1.0).to_vec())
}

/// C9: ‖v[i] − v[i−1]‖ ≤ a_max·δt; `prev` None means from (or to) rest.
pub fn accel_block(prev: Option<[usize; 2]>, v: [usize; 2], dv_max: f64) -> Block {
    let rows = (0..2)
        .map(|d| {
            let e = Affine::var(v[d], 1.0);
            match prev {
                Some(p) => e.plus_var(p[d], -1.0),
                None => e,
            }
        })
        .collect();
    soc_block(Affine::constant(dv_max), rows)
}

/// A waypoint this close (m) to an interior vertex of a fixed path is on
/// that corner, and P4 keeps it there (see [`build_p4`]).
pub const CORNER_M: f64 = 1e-6;

/// The waypoint q on the segment a → b of a fixed path: q = a + t(b − a),
/// 0 ≤ t ≤ 1, as n̂·(q − a) = 0 (zero cone) and 0 ≤ d̂·(q − a) ≤ |b − a|
/// (two nonnegative rows), d̂ = (b − a)/|b − a| and n̂ = (−d̂_y, d̂_x). A
/// degenerate segment (a = b) takes d̂ = (1, 0) and so pins q = a.
pub fn path_segment_block(q: [usize; 2], a: [f64; 2], b: [f64; 2]) -> [Block; 2] {
    let len = horizontal_distance(a, b);
    let d = if len <= 1e-12 {
        [1.0, 0.0]
    } else {
        [(b[0] - a[0]) / len, (b[1] - a[1]) / len]
    };
    let nrm = [-d[1], d[0]];
    // u·(q − a) = u·q − u·a.
    let along = |u: [f64; 2]| {
        Affine::var(q[0], u[0])
            .plus_var(q[1], u[1])
            .plus_const(-(u[0] * a[0] + u[1] * a[1]))
    };
    [
        zero_block(vec![along(nrm)]),
        nonneg_block(vec![along(d), along(d).scale(-1.0).plus_const(len)]),
    ]
}

/// The segment index s (from `path[s]` to `path[s + 1]`) that the waypoint q
/// lies on: the nearest segment; where several are as near (within 1e-6 m),
/// one that q is not at the far end of (at a vertex: the segment leaving it,
/// the direction of travel), the first at or after `from` (the previous
/// waypoint's) if any. `path` has at least two vertices.
pub fn segment_of(path: &[[f64; 2]], q: [f64; 2], from: usize) -> usize {
    let segs = path.len().saturating_sub(1).max(1);
    let seg = |s: usize| (path[s], path[(s + 1).min(path.len() - 1)]);
    let dist = |s: usize| {
        let (a, b) = seg(s);
        horizontal_distance(q, project_on_segment(q, a, b))
    };
    let best = (0..segs).map(dist).fold(f64::INFINITY, f64::min);
    let near: Vec<usize> = (0..segs).filter(|&s| dist(s) <= best + 1e-6).collect();
    let leaving: Vec<usize> = near
        .iter()
        .copied()
        .filter(|&s| s + 1 == segs || horizontal_distance(q, seg(s).1) > 1e-6)
        .collect();
    let pool = if leaving.is_empty() { &near } else { &leaving };
    pool.iter().copied().find(|&s| s >= from).unwrap_or(pool[0])
}

/// The point of the segment a → b nearest to q.
pub fn project_on_segment(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    if l2 <= 1e-24 {
        return a;
    }
    let t = (((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0);
    [a[0] + t * ab[0], a[1] + t * ab[1]]
}

/// c ≥ ‖v‖³: s ≥ ‖v‖ (SOC) and c^(1/3)·1^(2/3) ≥ s (power cone).
pub fn cube_blocks(v: [usize; 2], s: usize, c: usize) -> [Block; 2] {
    let [a, b] = var2(v, 1.0);
    [
        soc_block(Affine::var(s, 1.0), vec![a, b]),
        pow_block(
            Affine::var(c, 1.0),
            Affine::constant(1.0),
            Affine::var(s, 1.0),
            1.0 / 3.0,
        ),
    ]
}

/// C17 linearised: t ≥ y⁻² (t^(1/3)·y^(2/3) ≥ 1, power cone) and
/// t ≤ yᵗ² + 2yᵗ(y − yᵗ) + (‖vᵗ‖² + 2vᵗ·(v − vᵗ))/v₀². The right side is
/// below y² + ‖v‖²/v₀² (both parts are tangents of convex functions), so any
/// feasible y is at least the true induced factor y(‖v‖): P_i·y bounds the
/// induced power from above, tightly at (yᵗ, vᵗ).
pub fn induced_blocks(
    v: [usize; 2],
    y: usize,
    t: usize,
    y_t: f64,
    v_t: [f64; 2],
    v0: f64,
) -> [Block; 2] {
    let vt2 = v_t[0] * v_t[0] + v_t[1] * v_t[1];
    let inv = 1.0 / (v0 * v0);
    let rhs = Affine::var(y, 2.0 * y_t)
        .plus_const(-y_t * y_t)
        .plus_const(-vt2 * inv)
        .plus_var(v[0], 2.0 * v_t[0] * inv)
        .plus_var(v[1], 2.0 * v_t[1] * inv)
        .plus_var(t, -1.0);
    [
        pow_block(
            Affine::var(t, 1.0),
            Affine::var(y, 1.0),
            Affine::constant(1.0),
            1.0 / 3.0,
        ),
        nonneg_block(vec![rhs]),
    ]
}

/// One slot's first-order rate expansion: (q index, rate at qᵗ, ∇rate, qᵗ).
pub type RateTerm = ([usize; 2], f64, [f64; 2], [f64; 2]);

/// C2c on the expanded rates: (1/N) Σ_n [r_n + ∇r_n·(q[n−1] − qᵗ[n−1])] ≥ R_min.
pub fn rate_block(terms: &[RateTerm], r_min: f64) -> Block {
    let n = terms.len() as f64;
    let mut e = Affine::constant(-r_min);
    for (q, r, g, qt) in terms {
        e = e
            .plus_const((r - g[0] * qt[0] - g[1] * qt[1]) / n)
            .plus_var(q[0], g[0] / n)
            .plus_var(q[1], g[1] / n);
    }
    nonneg_block(vec![e])
}

/// The trust region |q_d − qᵗ_d| ≤ ρ on both coordinates.
pub fn trust_block(q: [usize; 2], q_t: [f64; 2], rho: f64) -> Block {
    let mut rows = Vec::with_capacity(4);
    for d in 0..2 {
        rows.push(Affine::var(q[d], -1.0).plus_const(q_t[d] + rho));
        rows.push(Affine::var(q[d], 1.0).plus_const(rho - q_t[d]));
    }
    nonneg_block(rows)
}

/// log2(1 + SINR_k) of one slot at position q with fixed beams (eq. (sinr)).
pub fn slot_rate(sc: &Scenario, q: [f64; 2], beams: &[CVec], sb: Option<&CVec>, k: usize) -> f64 {
    let h = user_channel(
        q,
        sc.users[k].position,
        sc.altitude(),
        sc.m(),
        sc.uav.antenna_spacing_wavelengths,
        sc.beta0(),
    );
    rate(sinr(&h, beams, k, sb, sc.user_noise_w()))
}

/// ∂/∂q of [`slot_rate`] by central differences (step 1 mm; the rate varies
/// on the scale of the altitude and of the half-wavelength phase pattern seen
/// from tens of metres, so the truncation error is far below the margins).
pub fn rate_gradient(
    sc: &Scenario,
    q: [f64; 2],
    beams: &[CVec],
    sb: Option<&CVec>,
    k: usize,
) -> [f64; 2] {
    let h = 1e-3;
    let mut g = [0.0; 2];
    for d in 0..2 {
        let mut a = q;
        let mut b = q;
        a[d] += h;
        b[d] -= h;
        g[d] = (slot_rate(sc, a, beams, sb, k) - slot_rate(sc, b, beams, sb, k)) / (2.0 * h);
    }
    g
}

/// Builds P4 around the decision `d` with trust radius ρ; with a `path`,
/// every moving waypoint is held on the path segment it lies on in `d`
/// ([`segment_of`], [`path_segment_block`]).
pub fn build_p4(
    sc: &Scenario,
    d: &Decision,
    rho: f64,
    path: Option<&[[f64; 2]]>,
) -> (ConicProblem, P4Vars) {
    let n = d.positions.len();
    let dt = sc.dt();
    let rotor = &sc.uav.rotor;
    let v0 = rotor.mean_induced_velocity_mps;
    let u_tip = rotor.blade_angular_velocity_rps * rotor.rotor_radius_m;
    let parasite = 0.5
        * rotor.fuselage_drag_ratio
        * rotor.air_density_kgpm3
        * rotor.rotor_solidity
        * rotor.rotor_disc_area_m2;
    let mut p = ConicProblem::new();
    let mut vars = P4Vars {
        q: Vec::with_capacity(n + 1),
        v: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        t: Vec::with_capacity(n),
        s: Vec::with_capacity(n),
        c: Vec::with_capacity(n),
        segments: vec![None; n],
    };
    let mut seg_from = 0;
    for _ in 0..=n {
        let i = p.add_vars(2);
        vars.q.push([i, i + 1]);
    }
    p.push(fix_point_block(vars.q[0], sc.mission.start));
    p.push(fix_point_block(vars.q[n], sc.mission.end));
    let dv_max = sc.uav.a_max_mps2 * dt;
    let inv_n = 1.0 / n as f64;
    for i in 0..n {
        let v = {
            let j = p.add_vars(2);
            [j, j + 1]
        };
        let (y, t, s, c) = (p.add_vars(1), p.add_vars(1), p.add_vars(1), p.add_vars(1));
        vars.v.push(v);
        vars.y.push(y);
        vars.t.push(t);
        vars.s.push(s);
        vars.c.push(c);
        p.push(kinematics_block(vars.q[i], vars.q[i + 1], v, dt));
        p.push(speed_block(v, sc.uav.v_max_mps));
        if d.sensing[i].is_some() {
            p.push(hover_block(v));
            p.push(fix_point_block(vars.q[i], d.positions[i]));
        } else if i > 0 {
            p.push(trust_block(vars.q[i], d.positions[i], rho));
        }
        if let Some(path) = path.filter(|p| p.len() >= 2) {
            seg_from = segment_of(path, d.positions[i], seg_from);
            if i > 0 && d.sensing[i].is_none() {
                let corner = path[1..path.len() - 1]
                    .iter()
                    .find(|c| horizontal_distance(**c, d.positions[i]) <= CORNER_M);
                if let Some(&c) = corner {
                    // A waypoint on a corner of the fixed path stays there:
                    // the straight flight between waypoints then never cuts
                    // the corner, so the flown path is the polyline itself.
                    vars.segments[i] = Some((c, c));
                    p.push(fix_point_block(vars.q[i], c));
                } else {
                    let (a, b) = (path[seg_from], path[seg_from + 1]);
                    vars.segments[i] = Some((a, b));
                    for blk in path_segment_block(vars.q[i], a, b) {
                        p.push(blk);
                    }
                }
            }
        }
        let prev = if i > 0 { Some(vars.v[i - 1]) } else { None };
        if i > 0 || sc.mission.start_at_rest {
            p.push(accel_block(prev, v, dv_max));
        }
        if i == n - 1 && sc.mission.end_at_rest {
            p.push(accel_block(None, v, dv_max));
        }
        // Propulsion surrogate (1/N)·[P_o(1 + 3‖v‖²/U²) + P_i y + ½r₀ρsA ‖v‖³].
        let vt = d.velocities[i];
        let speed_t = (vt[0] * vt[0] + vt[1] * vt[1]).sqrt();
        for &vi in &v {
            p.add_square_cost(
                vi,
                2.0 * inv_n * rotor.blade_profile_power_w * 3.0 / (u_tip * u_tip),
            );
        }
        p.add_cost(&Affine::var(y, 1.0), inv_n * rotor.induced_power_w);
        p.add_cost(&Affine::var(c, 1.0), inv_n * parasite);
        for b in cube_blocks(v, s, c) {
            p.push(b);
        }
        for b in induced_blocks(v, y, t, induced_factor(speed_t, v0), vt, v0) {
            p.push(b);
        }
    }
    for (k, u) in sc.users.iter().enumerate() {
        let terms: Vec<_> = (0..n)
            .map(|i| {
                let sb = d.sensing_beams[i].as_ref();
                let q = d.positions[i];
                (
                    vars.q[i],
                    slot_rate(sc, q, &d.beams[i], sb, k),
                    rate_gradient(sc, q, &d.beams[i], sb, k),
                    q,
                )
            })
            .collect();
        p.push(rate_block(&terms, u.min_rate_bps_hz * (1.0 + 1e-5) + 1e-7));
    }
    (p, vars)
}

/// The decision of a P4 solution (beams and schedule as in `d`). Waypoints
/// held on a path segment are projected onto it (removing the solver's
/// tolerance) and the velocities of moving slots re-derived from the
/// positions, so C8 holds exactly and the waypoints lie on the path.
pub fn decision_of(sc: &Scenario, d: &Decision, vars: &P4Vars, x: &[f64]) -> Decision {
    let n = d.positions.len();
    let mut out = d.clone();
    for i in 0..n {
        out.positions[i] = [x[vars.q[i][0]], x[vars.q[i][1]]];
        out.velocities[i] = [x[vars.v[i][0]], x[vars.v[i][1]]];
        if d.sensing[i].is_some() {
            // Exactly at rest where P4 holds v = 0 (solver tolerance aside).
            out.velocities[i] = [0.0, 0.0];
            out.positions[i] = d.positions[i];
        }
    }
    if vars.segments.iter().any(Option::is_some) {
        out.positions[0] = sc.mission.start;
        for (q, seg) in out.positions.iter_mut().zip(&vars.segments) {
            if let Some((a, b)) = seg {
                *q = project_on_segment(*q, *a, *b);
            }
        }
        let dt = sc.dt();
        for i in 0..n {
            if d.sensing[i].is_none() {
                let next = out.positions.get(i + 1).copied().unwrap_or(sc.mission.end);
                out.velocities[i] = [
                    (next[0] - out.positions[i][0]) / dt,
                    (next[1] - out.positions[i][1]) / dt,
                ];
            }
        }
    }
    out
}

/// Solves P4 by trust-region SCA from `d`, whose exact objective is `obj`.
pub fn solve_p4(sc: &Scenario, d: &Decision, obj: f64, opts: &P4Options) -> Result<P4Result> {
    let mut cur = d.clone();
    let mut cur_obj = obj;
    let mut rho = opts.trust_radius_m;
    let mut steps = Vec::new();
    for _ in 0..opts.max_steps {
        if rho < opts.min_radius_m {
            break;
        }
        let t0 = Instant::now();
        let (prob, vars) = build_p4(sc, &cur, rho, opts.path.as_deref());
        let sol = prob.solve("P4", &opts.settings);
        let solver_seconds = sol.as_ref().map_or(0.0, |s| s.seconds + s.failed_seconds);
        let (cand_obj, note) = match sol {
            Err(e) => (None, format!("{e}")),
            Ok(sol) => {
                let cand = decision_of(sc, &cur, &vars, &sol.x);
                match finish_plan(sc, "p4", &cand) {
                    Err(e) => (None, format!("evaluation failed: {e}")),
                    Ok((plan, ev)) if !ev.feasible() => (
                        None,
                        format!(
                            "infeasible: {}",
                            plan.violations.first().cloned().unwrap_or_default()
                        ),
                    ),
                    Ok((plan, _)) => {
                        if plan.average_power_w <= cur_obj {
                            let gain = cur_obj - plan.average_power_w;
                            steps.push(P4Step {
                                objective_w: Some(plan.average_power_w),
                                accepted: true,
                                trust_radius_m: rho,
                                note: "accepted".into(),
                                seconds: t0.elapsed().as_secs_f64(),
                                solver_seconds,
                            });
                            cur = cand;
                            cur_obj = plan.average_power_w;
                            if gain <= opts.rel_tol * cur_obj {
                                break;
                            }
                            rho = (rho * 1.5).min(4.0 * opts.trust_radius_m);
                            continue;
                        }
                        (
                            Some(plan.average_power_w),
                            "worse than the current plan".into(),
                        )
                    }
                }
            }
        };
        steps.push(P4Step {
            objective_w: cand_obj,
            accepted: false,
            trust_radius_m: rho,
            note,
            seconds: t0.elapsed().as_secs_f64(),
            solver_seconds,
        });
        rho *= 0.5;
    }
    Ok(P4Result {
        decision: cur,
        objective_w: cur_obj,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clarabel::solver::SupportedConeT;

    #[test]
    fn path_segment_block_rows() {
        // a = (1, 1), b = (4, 5): |b − a| = 5, d̂ = (0.6, 0.8), n̂ = (−0.8, 0.6).
        // Rows at q: [n̂·(q − a)], [d̂·(q − a), 5 − d̂·(q − a)].
        // q = (2.5, 3), the midpoint: q − a = (1.5, 2) → [0], [2.5, 2.5].
        // q = (5, 1): q − a = (4, 0) → [−3.2], [2.4, 2.6] (off the line).
        // q = (7, 9): q − a = (6, 8) → [0], [10, −5] (on the line, past b).
        let [eq, ineq] = path_segment_block([0, 1], [1.0, 1.0], [4.0, 5.0]);
        assert!(matches!(eq.cone, SupportedConeT::ZeroConeT(1)));
        assert!(matches!(ineq.cone, SupportedConeT::NonnegativeConeT(2)));
        let rows = |x: [f64; 2]| {
            (
                eq.slacks[0].eval(&x),
                ineq.slacks[0].eval(&x),
                ineq.slacks[1].eval(&x),
            )
        };
        for (x, want) in [
            ([2.5, 3.0], (0.0, 2.5, 2.5)),
            ([5.0, 1.0], (-3.2, 2.4, 2.6)),
            ([7.0, 9.0], (0.0, 10.0, -5.0)),
        ] {
            let got = rows(x);
            assert!(
                (got.0 - want.0).abs() < 1e-12
                    && (got.1 - want.1).abs() < 1e-12
                    && (got.2 - want.2).abs() < 1e-12,
                "{x:?}: {got:?} != {want:?}"
            );
        }
    }

    #[test]
    fn segment_of_prefers_the_leaving_segment_at_a_vertex() {
        // Path (0,0) → (10,0) → (10,10): (5,0) is on segment 0, (10,3) on
        // segment 1, (5,0.5) nearest segment 0 (0.5 m off); the vertex (10,0)
        // is the end of 0 and the start of 1 → 1 (direction of travel); the
        // path's end (10,10) → the last segment, 1.
        let path = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert_eq!(segment_of(&path, [5.0, 0.0], 0), 0);
        assert_eq!(segment_of(&path, [10.0, 3.0], 0), 1);
        assert_eq!(segment_of(&path, [5.0, 0.5], 0), 0);
        assert_eq!(segment_of(&path, [10.0, 0.0], 0), 1);
        assert_eq!(segment_of(&path, [10.0, 10.0], 0), 1);
        // Out and back along the x axis: (5,0) lies on both segments; the
        // first at or after the previous waypoint's segment is taken.
        let back = [[0.0, 0.0], [10.0, 0.0], [0.0, 0.0]];
        assert_eq!(segment_of(&back, [5.0, 0.0], 0), 0);
        assert_eq!(segment_of(&back, [5.0, 0.0], 1), 1);
        // (3, 4) projects to (3, 0) on a → b = (0,0) → (10,0).
        assert_eq!(
            project_on_segment([3.0, 4.0], [0.0, 0.0], [10.0, 0.0]),
            [3.0, 0.0]
        );
    }
}
