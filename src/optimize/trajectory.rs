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

use std::time::Instant;

use crate::error::Result;
use crate::evaluate::{finish_plan, Decision};
use crate::model::channel::{rate, sinr, user_channel};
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
}

impl Default for P4Options {
    fn default() -> Self {
        P4Options {
            trust_radius_m: 20.0,
            min_radius_m: 0.05,
            max_steps: 20,
            rel_tol: 1e-4,
            settings: SolveSettings::default(),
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

/// Builds P4 around the decision `d` with trust radius ρ.
pub fn build_p4(sc: &Scenario, d: &Decision, rho: f64) -> (ConicProblem, P4Vars) {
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
    };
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

/// The decision of a P4 solution (beams and schedule as in `d`).
pub fn decision_of(d: &Decision, vars: &P4Vars, x: &[f64]) -> Decision {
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
        let (prob, vars) = build_p4(sc, &cur, rho);
        let sol = prob.solve("P4", &opts.settings);
        let solver_seconds = sol.as_ref().map_or(0.0, |s| s.seconds + s.failed_seconds);
        let (cand_obj, note) = match sol {
            Err(e) => (None, format!("{e}")),
            Ok(sol) => {
                let cand = decision_of(&cur, &vars, &sol.x);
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
