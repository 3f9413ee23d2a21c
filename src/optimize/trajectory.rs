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
//! - Rates as the paper builds them: per moving slot and user, s_k ≥
//!   ‖q − d_k‖² + H² (C18), the user's own gain J_k and the other beams'
//!   gains expanded to first order in s_k (eq. (J_tilde); C2a-hat with the
//!   DC bound of the product μ'β, C2b-hat), log(1 + μ') through the
//!   exponential cone, and C2c's average over the slots (fixed slots — the
//!   start, hover slots, a fixed path's corners — count their exact rate).
//! - Because the expansions are not bounds, q moves inside a trust region
//!   (shrunk on rejection) and a step is accepted only if the exact evaluator
//!   says the new plan is feasible and its true objective is not larger.
//! - Baseline 1 (Section IV, erratum 10) runs P4 on a fixed polyline
//!   ([`P4Options::path`]): each moving waypoint stays on the segment it lies
//!   on ([`path_segment_block`]), re-assigned after every step, so only the
//!   speed profile along the path's arc length is free (same C9, C10 and
//!   propulsion surrogate).

use std::time::Instant;

use crate::error::Result;
use crate::decision::{finish_plan, Decision};
use crate::model::channel::{rate, sinr, steering_vector_cos, user_channel};
use crate::model::horizontal_distance;
use crate::model::power::induced_factor;
use crate::model::CVec;
use crate::optimize::conic::{
    log_block, nonneg_block, pow_block, soc_block, square_le_block, zero_block, Affine, Block,
    ConicProblem, SolveSettings,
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

/// G(s) = β₀²·|a(s)ᴴ w|², the beam's gain at a user at squared distance s
/// (a(s) the steering vector at cos θ = H/√s), so |h_kᴴ w|² = G(s_k)/s_k;
/// the paper's J_k[n] (eq. (J)) is G for the user's own beam.
pub fn beam_gain(sc: &Scenario, s: f64, w: &CVec) -> f64 {
    let a = steering_vector_cos(
        sc.altitude() / s.sqrt(),
        sc.m(),
        sc.uav.antenna_spacing_wavelengths,
    );
    sc.beta0().powi(2) * a.dotc(w).norm_sqr()
}

/// One user's rate rows in one moving slot of P4, in s' = s_k/sᵗ_k (so the
/// solver sees O(1) numbers) and the scaled auxiliaries μ = t·μ', β = u·β'
/// of the SCA point (t, u = μᵗ, βᵗ at least 1):
/// - C18: s_k ≥ ‖q − d_k‖² + H², i.e. ‖(q − d_k)/√sᵗ‖² ≤ s' − H²/sᵗ;
/// - C2b-hat: Σ_{i≠k} J̃_i(s') + s' ≤ u·β', interference of the other beams
///   (and of a sensing beam) at the user in units of σ²sᵗ;
/// - C2a-hat with the product's DC bound (erratum 3, as in P2):
///   ½(μ' + β')² ≤ J̃_k(s')/(t·u) + μ'ᵗμ' + β'ᵗβ' − ½(μ'ᵗ² + β'ᵗ²);
/// - C2c per slot: r ≤ ln(1 + t·μ') (exponential cone).
///
/// J̃(s') = J(1) + J'(1)(s' − 1) is the first-order expansion of each
/// gain in s (eq. (J_tilde)), not a bound; hence P4's trust region and its
/// acceptance of a step only after the exact evaluator.
#[derive(Debug, Clone)]
pub struct RateRows {
    /// (J(1), J'(1)) of the user's own beam, in units of σ²sᵗ.
    pub own: (f64, f64),
    /// Σ over the other beams of (J(1), J'(1)), same units.
    pub others: (f64, f64),
    /// sᵗ = ‖qᵗ − d_k‖² + H² (m²).
    pub s_t: f64,
    pub user: [f64; 2],
    pub altitude: f64,
}

impl RateRows {
    /// The expansions at the slot's current position `q_t` for user k.
    pub fn at(
        sc: &Scenario,
        q_t: [f64; 2],
        beams: &[CVec],
        sb: Option<&CVec>,
        k: usize,
    ) -> RateRows {
        let user = sc.users[k].position;
        let r = horizontal_distance(q_t, user);
        let s_t = r * r + sc.altitude() * sc.altitude();
        let unit = sc.user_noise_w() * s_t;
        // Value and derivative in s' at 1 (central difference, step 1e-6).
        let expand = |w: &CVec| {
            let g = |sp: f64| beam_gain(sc, s_t * sp, w) / unit;
            let h = 1e-6;
            (g(1.0), (g(1.0 + h) - g(1.0 - h)) / (2.0 * h))
        };
        let own = expand(&beams[k]);
        let others = beams
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, w)| w)
            .chain(sb)
            .map(expand)
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        RateRows {
            own,
            others,
            s_t,
            user,
            altitude: sc.altitude(),
        }
    }

    /// SINR and β = interference/(σ²sᵗ) + 1 at the point (s' = 1).
    pub fn point(&self) -> (f64, f64) {
        let beta = self.others.0 + 1.0;
        (self.own.0 / beta, beta)
    }

    /// The blocks, for variables q (2), s', μ', β', r.
    pub fn blocks(&self, q: [usize; 2], sp: usize, mu: usize, beta: usize, r: usize) -> Vec<Block> {
        let (mu_t, beta_t) = self.point();
        let (t, u) = (mu_t.max(1.0), beta_t.max(1.0));
        let inv = 1.0 / self.s_t.sqrt();
        let c18 = {
            let w = Affine::var(sp, 1.0).plus_const(-self.altitude * self.altitude / self.s_t);
            let z: Vec<Affine> = (0..2)
                .map(|d| Affine::var(q[d], inv).plus_const(-self.user[d] * inv))
                .collect();
            // ‖z‖² ≤ w as ‖(z, w/2 − 1/2)‖ ≤ w/2 + 1/2.
            let half = w.scale(0.5);
            let mut rest = z;
            rest.push(half.clone().plus_const(-0.5));
            soc_block(half.plus_const(0.5), rest)
        };
        let lin = |(g, dg): (f64, f64)| Affine::var(sp, dg).plus_const(g - dg);
        let c2b = nonneg_block(vec![Affine::var(beta, u)
            .add_scaled(&lin(self.others), -1.0)
            .plus_var(sp, -1.0)]);
        let (mt, bt) = (mu_t / t, beta_t / u);
        let rhs = lin(self.own)
            .scale(1.0 / (t * u))
            .plus_var(mu, mt)
            .plus_var(beta, bt)
            .plus_const(-0.5 * (mt * mt + bt * bt));
        let c2a = square_le_block(Affine::var(mu, 1.0).plus_var(beta, 1.0), &rhs);
        let bounds = nonneg_block(vec![Affine::var(mu, 1.0), Affine::var(beta, 1.0)]);
        let c2c = log_block(Affine::var(r, 1.0), Affine::var(mu, t).plus_const(1.0));
        vec![c18, c2b, c2a, bounds, c2c]
    }
}

/// C2c's average: Σ_n r_k[n] + (the fixed slots' exact rates, nats) ≥ N·R_min·ln 2.
pub fn rate_sum_block(r: &[usize], fixed_nats: f64, n_slots: usize, r_min: f64) -> Block {
    let mut e = Affine::constant(fixed_nats - n_slots as f64 * r_min * std::f64::consts::LN_2);
    for &ri in r {
        e = e.plus_var(ri, 1.0);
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
    // Rates (C18, C2a-hat, C2b-hat, C2c): the paper's rows in every slot
    // whose waypoint moves; the exact rate, a constant, where it is fixed
    // (the start q[0], hover slots, a fixed path's corners).
    for (k, u) in sc.users.iter().enumerate() {
        let mut rs = Vec::with_capacity(n);
        let mut fixed = 0.0;
        for i in 0..n {
            let sb = d.sensing_beams[i].as_ref();
            let q = d.positions[i];
            let pinned =
                i == 0 || d.sensing[i].is_some() || vars.segments[i].is_some_and(|(a, b)| a == b);
            if pinned {
                fixed += slot_rate(sc, q, &d.beams[i], sb, k) * std::f64::consts::LN_2;
                continue;
            }
            let rows = RateRows::at(sc, q, &d.beams[i], sb, k);
            let (sp, mu, beta, r) = (p.add_vars(1), p.add_vars(1), p.add_vars(1), p.add_vars(1));
            for blk in rows.blocks(vars.q[i], sp, mu, beta, r) {
                p.push(blk);
            }
            rs.push(r);
        }
        p.push(rate_sum_block(
            &rs,
            fixed,
            n,
            u.min_rate_bps_hz * (1.0 + 1e-5) + 1e-7,
        ));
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
            Err(e) => (None, crate::error::Error::Solver(e).to_string()),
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

    /// Whether x is in the block's cone (to 1e-9), for the cones P4 uses.
    fn holds(b: &Block, x: &[f64]) -> bool {
        let v: Vec<f64> = b.slacks.iter().map(|e| e.eval(x)).collect();
        match b.cone {
            SupportedConeT::NonnegativeConeT(_) => v.iter().all(|s| *s >= -1e-9),
            SupportedConeT::ZeroConeT(_) => v.iter().all(|s| s.abs() <= 1e-9),
            SupportedConeT::SecondOrderConeT(_) => {
                v[0] + 1e-9 >= v[1..].iter().map(|s| s * s).sum::<f64>().sqrt()
            }
            SupportedConeT::ExponentialConeT() => v[1] * (v[0] / v[1]).exp() <= v[2] + 1e-9,
            SupportedConeT::PowerConeT(a) => v[0].powf(a) * v[1].powf(1.0 - a) + 1e-9 >= v[2].abs(),
            _ => panic!("cone not used by P4"),
        }
    }

    fn fig3() -> Scenario {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml");
        Scenario::from_path(&path).expect("bundled scenario")
    }

    #[test]
    fn beam_gain_follows_the_steering_phase_with_distance() {
        // paper-fig3: M = 6, half-wavelength spacing, H = 40 m, β₀ = 1e-3.
        // w = e₁: |a(s)ᴴ w|² = 1 at any s, so G = β₀² = 1e-6.
        // w = e₁ + e₂: |1 + e^{−jx}|² = 2 + 2 cos x with x = π·H/√s:
        // straight above (s = H²) x = π → 0; at s = 4H² x = π/2 → 2β₀².
        let sc = fig3();
        let h2 = 1600.0;
        let mut e1 = CVec::zeros(6);
        e1[0] = num_complex::Complex64::new(1.0, 0.0);
        let mut e12 = e1.clone();
        e12[1] = num_complex::Complex64::new(1.0, 0.0);
        for s in [h2, 4.0 * h2, 100.0 * h2] {
            assert!((beam_gain(&sc, s, &e1) - 1e-6).abs() < 1e-18);
        }
        assert!(beam_gain(&sc, h2, &e12).abs() < 1e-18);
        assert!((beam_gain(&sc, 4.0 * h2, &e12) - 2e-6).abs() < 1e-15);
    }

    #[test]
    fn rate_rows_hold_tightly_at_the_sca_point_and_match_the_exact_rate() {
        // At q = qᵗ, s' = 1, μ = SINR, β = interference/(σ²sᵗ) + 1 and
        // r = ln(1 + SINR) every row holds, C18 and C2a with equality: a
        // slightly larger μ' breaks C2a. And SINR there is the exact
        // evaluator's SINR of the slot (J(1)/(Σ J_i(1) + 1) in σ²sᵗ units).
        let sc = fig3();
        let d = crate::optimize::heuristic::heuristic_decision(
            &sc,
            crate::optimize::heuristic::Via::Targets,
        )
        .expect("heuristic");
        let i = 5;
        let q = d.positions[i];
        for k in 0..sc.k() {
            let rows = RateRows::at(&sc, q, &d.beams[i], None, k);
            let (mu_t, beta_t) = rows.point();
            let exact = slot_rate(&sc, q, &d.beams[i], None, k);
            assert!(
                ((1.0 + mu_t).log2() - exact).abs() < 1e-12,
                "{mu_t} vs rate {exact}"
            );
            let (t, u) = (mu_t.max(1.0), beta_t.max(1.0));
            // Variables: q 0..2, s' 2, μ' 3, β' 4, r 5.
            let mut x = vec![q[0], q[1], 1.0, mu_t / t, beta_t / u, mu_t.ln_1p()];
            let blocks = rows.blocks([0, 1], 2, 3, 4, 5);
            assert!(blocks.iter().all(|b| holds(b, &x)), "user {k}");
            // C18 tight: s' − H²/sᵗ = ‖q − d‖²/sᵗ.
            x[2] -= 1e-6;
            assert!(!holds(&blocks[0], &x));
            x[2] += 1e-6;
            x[3] *= 1.0 + 1e-4;
            assert!(!holds(&blocks[2], &x), "C2a not tight for user {k}");
        }
    }

    #[test]
    fn rate_sum_block_counts_fixed_slots() {
        // N = 4 slots, R = 1 bps/Hz: Σ r + fixed ≥ 4 ln 2 = 2.7726 nats.
        // r = (0.5, 0.5), fixed 1.8: 2.8 ≥ 2.7726 holds; fixed 1.7 does not.
        let b = rate_sum_block(&[0, 1], 1.8, 4, 1.0);
        assert!(holds(&b, &[0.5, 0.5]));
        let b = rate_sum_block(&[0, 1], 1.7, 4, 1.0);
        assert!(!holds(&b, &[0.5, 0.5]));
    }

    #[test]
    fn kinematics_speed_and_accel_blocks() {
        // C8 with δt = 2: q0 = (1, 1), v = (3, −1) → q1 = (7, −1).
        let k = kinematics_block([0, 1], [2, 3], [4, 5], 2.0);
        let mut x = vec![1.0, 1.0, 7.0, -1.0, 3.0, -1.0];
        assert!(holds(&k, &x));
        x[2] = 7.1;
        assert!(!holds(&k, &x));
        // C10: ‖(3, 4)‖ = 5 ≤ 5 holds, ≤ 4.9 does not.
        assert!(holds(&speed_block([0, 1], 5.0), &[3.0, 4.0]));
        assert!(!holds(&speed_block([0, 1], 4.9), &[3.0, 4.0]));
        // C9: ‖v1 − v0‖ = ‖(3, 4)‖ = 5 ≤ a·δt = 5.
        let a = accel_block(Some([0, 1]), [2, 3], 5.0);
        assert!(holds(&a, &[1.0, 1.0, 4.0, 5.0]));
        assert!(!holds(&a, &[1.0, 1.0, 4.1, 5.0]));
    }

    #[test]
    fn cube_and_induced_blocks_bound_the_propulsion_terms() {
        // ‖v‖ = 5: s = 5 and c = 125 = 5³ hold, c = 124 does not.
        let [soc, pow] = cube_blocks([0, 1], 2, 3);
        let x = [3.0, 4.0, 5.0, 125.0];
        assert!(holds(&soc, &x) && holds(&pow, &x));
        assert!(!holds(&pow, &[3.0, 4.0, 5.0, 124.0]));
        // C17 at its point: v = vᵗ = (3, 4), v₀ = 4.03, yᵗ the induced factor
        // there (y⁻² = y² + ‖v‖²/v₀²), t = y⁻²: both rows hold; a y 1 % below
        // the factor breaks the linearised row (t ≥ y⁻² then exceeds the tangent).
        let v0 = 4.03;
        let y_t = induced_factor(5.0, v0);
        assert!((y_t.powi(-2) - (y_t * y_t + 25.0 / (v0 * v0))).abs() < 1e-9);
        let [p, lin] = induced_blocks([0, 1], 2, 3, y_t, [3.0, 4.0], v0);
        let x = [3.0, 4.0, y_t, y_t.powi(-2)];
        assert!(holds(&p, &x) && holds(&lin, &x));
        let y = 0.99 * y_t;
        let x = [3.0, 4.0, y, y.powi(-2)];
        assert!(holds(&p, &x) && !holds(&lin, &x));
    }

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
