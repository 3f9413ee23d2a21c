//! P4's conic problem around a decision (the blocks of
//! [`blocks`](crate::optimize::p4::blocks) and
//! [`rates`](crate::optimize::p4::rates) assembled slot by slot) and the
//! decision of its solution.

use crate::decision::Decision;
use crate::model::power::induced_factor;
use crate::optimize::conic::{Affine, ConicProblem};
use crate::optimize::geometry::project_on_segment;
use crate::optimize::p4::blocks::{
    accel_block, cube_blocks, fix_point_block, hover_block, hover_disc_block, induced_blocks,
    kinematics_block, path_segment_block, rate_sum_block, speed_block, trust_block,
};
use crate::optimize::p4::hover::hover_radius;
use crate::optimize::p4::path::{corner_at, segment_of};
use crate::optimize::p4::rates::{slot_rate, RateRows};
use crate::scenario::Scenario;

/// Variable indices of one P4 instance (slot i is 0-based: it starts at
/// q\[i\] and flies v\[i\], so q[i+1] = q\[i\] + v\[i\]·δt).
#[derive(Debug, Clone)]
pub struct P4Vars {
    /// q\[i\], i = 0..=N (q\[N\] is the end point).
    pub q: Vec<[usize; 2]>,
    /// v\[i\] per slot.
    pub v: Vec<[usize; 2]>,
    /// Zeng's y (induced-power factor) per slot.
    pub y: Vec<usize>,
    /// t ≥ y⁻² per slot.
    pub t: Vec<usize>,
    /// s ≥ ‖v‖ per slot.
    pub s: Vec<usize>,
    /// c ≥ ‖v‖³ per slot.
    pub c: Vec<usize>,
    /// The path segment (a, b) that q\[i\] is held on, per slot (None: free,
    /// fixed or hovering).
    pub segments: Vec<Option<([f64; 2], [f64; 2])>>,
    /// Whether q\[i\] is fixed, per slot: the start q\[0\], a pinned hover
    /// slot, a fixed path's corner; its rate is then a constant.
    pub fixed: Vec<bool>,
}

/// The propulsion surrogate's coefficients, per slot and divided by N:
/// (1/N)·[P_o(1 + 3‖v‖²/U²) + P_i y + ½r₀ρsA ‖v‖³].
struct Propulsion {
    /// The cost of each v_d², (2/N)·3P_o/U² (the solver's ½xᵀPx).
    square: f64,
    /// The cost of y, P_i/N.
    induced: f64,
    /// The cost of c ≥ ‖v‖³, ½r₀ρsA/N.
    parasite: f64,
    /// v₀, the mean induced velocity in hover, m/s.
    v0: f64,
}

impl Propulsion {
    fn of(sc: &Scenario, n: usize) -> Propulsion {
        let rotor = &sc.uav.rotor;
        let u_tip = rotor.blade_angular_velocity_rps * rotor.rotor_radius_m;
        let parasite = 0.5
            * rotor.fuselage_drag_ratio
            * rotor.air_density_kgpm3
            * rotor.rotor_solidity
            * rotor.rotor_disc_area_m2;
        let inv_n = 1.0 / n as f64;
        Propulsion {
            square: 2.0 * inv_n * rotor.blade_profile_power_w * 3.0 / (u_tip * u_tip),
            induced: inv_n * rotor.induced_power_w,
            parasite: inv_n * parasite,
            v0: rotor.mean_induced_velocity_mps,
        }
    }
}

/// The surrogate's average propulsion power at the solution `x`, W: the
/// model's objective plus the constant P_o, an upper bound of the true
/// average propulsion at the solution's velocities (tight where x is the
/// linearisation point).
pub fn surrogate_propulsion_w(sc: &Scenario, vars: &P4Vars, x: &[f64]) -> f64 {
    let n = vars.v.len();
    let prop = Propulsion::of(sc, n);
    let model: f64 = (0..n)
        .map(|i| {
            let v2: f64 = vars.v[i].iter().map(|&j| x[j] * x[j]).sum();
            0.5 * prop.square * v2 + prop.induced * x[vars.y[i]] + prop.parasite * x[vars.c[i]]
        })
        .sum();
    model + sc.uav.rotor.blade_profile_power_w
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
    let prop = Propulsion::of(sc, n);
    let mut p = ConicProblem::new();
    let mut vars = P4Vars {
        q: Vec::with_capacity(n + 1),
        v: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        t: Vec::with_capacity(n),
        s: Vec::with_capacity(n),
        c: Vec::with_capacity(n),
        segments: vec![None; n],
        fixed: vec![false; n],
    };
    vars.fixed[0] = true;
    // Hover slots move within C7's disc where C4 allows (free trajectory
    // only: on baseline 1's fixed path they stay on its vertices).
    let radii: Vec<Option<f64>> = (0..sc.e())
        .map(|e| path.map_or_else(|| hover_radius(sc, d, e), |_| None))
        .collect();
    let mut seg_from = 0;
    for _ in 0..=n {
        let i = p.add_vars(2);
        vars.q.push([i, i + 1]);
    }
    p.push(fix_point_block(vars.q[0], sc.mission.start));
    p.push(fix_point_block(vars.q[n], sc.mission.end));
    let dv_max = sc.uav.a_max_mps2 * dt;
    for i in 0..n {
        add_slot_vars(&mut p, &mut vars);
        let v = vars.v[i];
        p.push(kinematics_block(vars.q[i], vars.q[i + 1], v, dt));
        p.push(speed_block(v, sc.uav.v_max_mps));
        if let Some(e) = d.sensing[i] {
            p.push(hover_block(v));
            match radii[e].filter(|_| i > 0) {
                Some(r) => {
                    p.push(hover_disc_block(vars.q[i], sc.targets[e].position, r));
                    p.push(trust_block(vars.q[i], d.positions[i], rho));
                }
                None => {
                    vars.fixed[i] = true;
                    p.push(fix_point_block(vars.q[i], d.positions[i]));
                }
            }
        } else if i > 0 {
            p.push(trust_block(vars.q[i], d.positions[i], rho));
        }
        if let Some(path) = path.filter(|p| p.len() >= 2) {
            seg_from = segment_of(path, d.positions[i], seg_from);
            if i > 0 && d.sensing[i].is_none() {
                hold_on_path(&mut p, &mut vars, path, i, d.positions[i], seg_from);
            }
        }
        let prev = if i > 0 { Some(vars.v[i - 1]) } else { None };
        if i > 0 || sc.mission.start_at_rest {
            p.push(accel_block(prev, v, dv_max));
        }
        if i == n - 1 && sc.mission.end_at_rest {
            p.push(accel_block(None, v, dv_max));
        }
        push_propulsion(&mut p, &prop, &vars, i, d.velocities[i]);
    }
    push_rates(&mut p, sc, d, &vars);
    (p, vars)
}

/// Slot i's variables v (2), y, t, s, c, in that order.
fn add_slot_vars(p: &mut ConicProblem, vars: &mut P4Vars) {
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
}

/// The moving waypoint q[i] (at `q_t` now) on the fixed path: on its corner
/// if it is on one, else on the segment `seg`.
fn hold_on_path(
    p: &mut ConicProblem,
    vars: &mut P4Vars,
    path: &[[f64; 2]],
    i: usize,
    q_t: [f64; 2],
    seg: usize,
) {
    if let Some(c) = corner_at(path, q_t) {
        // A waypoint on a corner of the fixed path stays there: the
        // straight flight between waypoints then never cuts the corner,
        // so the flown path is the polyline itself.
        vars.segments[i] = Some((c, c));
        vars.fixed[i] = true;
        p.push(fix_point_block(vars.q[i], c));
    } else {
        let (a, b) = (path[seg], path[seg + 1]);
        vars.segments[i] = Some((a, b));
        for blk in path_segment_block(vars.q[i], a, b) {
            p.push(blk);
        }
    }
}

/// Slot i's propulsion surrogate: its cost terms, ‖v‖³ and C17 linearised
/// at the slot's current velocity `v_t`.
fn push_propulsion(
    p: &mut ConicProblem,
    prop: &Propulsion,
    vars: &P4Vars,
    i: usize,
    v_t: [f64; 2],
) {
    let (v, y, t, s, c) = (vars.v[i], vars.y[i], vars.t[i], vars.s[i], vars.c[i]);
    let speed_t = (v_t[0] * v_t[0] + v_t[1] * v_t[1]).sqrt();
    for &vi in &v {
        p.add_square_cost(vi, prop.square);
    }
    p.add_cost(&Affine::var(y, 1.0), prop.induced);
    p.add_cost(&Affine::var(c, 1.0), prop.parasite);
    for b in cube_blocks(v, s, c) {
        p.push(b);
    }
    for b in induced_blocks(v, y, t, induced_factor(speed_t, prop.v0), v_t, prop.v0) {
        p.push(b);
    }
}

/// A moving slot whose rate for a user is below this share of the user's
/// R_min (bps/Hz, at the slot's current position) gets no rate rows for
/// that user and counts as zero rate there (see [`push_rates`]).
pub const NEGLIGIBLE_RATE_SHARE: f64 = 1e-3;

/// Whether user k's rate `rate_bps_hz` in one slot is negligible for P4
/// (below [`NEGLIGIBLE_RATE_SHARE`] of its R_min).
pub fn negligible_rate(rate_bps_hz: f64, min_rate_bps_hz: f64) -> bool {
    rate_bps_hz < NEGLIGIBLE_RATE_SHARE * min_rate_bps_hz
}

/// Rates (C18, C2a-hat, C2b-hat, C2c): the paper's rows in every slot whose
/// waypoint moves; the exact rate, a constant, where it is fixed (the start
/// q[0], hover slots, a fixed path's corners). A moving slot where the
/// user's rate is [`negligible_rate`] (a slot that does not serve it, as
/// under a scheduled initial point: scale-n600 serves one or two of its
/// eight users per slot) counts as zero there, without rows: conservative
/// (a rate is never negative), at most a thousandth of the user's total,
/// and several times fewer exponential cones for P4 to solve.
fn push_rates(p: &mut ConicProblem, sc: &Scenario, d: &Decision, vars: &P4Vars) {
    let n = d.positions.len();
    for (k, u) in sc.users.iter().enumerate() {
        let mut rs = Vec::with_capacity(n);
        let mut fixed = 0.0;
        for i in 0..n {
            let sb = d.sensing_beams[i].as_ref();
            let q = d.positions[i];
            if vars.fixed[i] {
                fixed += slot_rate(sc, q, &d.beams[i], sb, k) * std::f64::consts::LN_2;
                continue;
            }
            if negligible_rate(slot_rate(sc, q, &d.beams[i], sb, k), u.min_rate_bps_hz) {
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
            // Exactly at rest where P4 holds v = 0 (solver tolerance aside):
            // a pinned hover slot where it was, a run of movable ones at the
            // run's first point.
            out.velocities[i] = [0.0, 0.0];
            if vars.fixed[i] {
                out.positions[i] = d.positions[i];
            } else if i > 0 && d.sensing[i - 1].is_some() {
                out.positions[i] = out.positions[i - 1];
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negligible_rate_is_a_thousandth_of_r_min() {
        // R_min = 1.5 bps/Hz: the threshold is 1.5e-3; 1.4e-3 is negligible,
        // 1.6e-3 and a served slot's 2.0 are not; 0 always is.
        assert!(negligible_rate(1.4e-3, 1.5));
        assert!(!negligible_rate(1.6e-3, 1.5));
        assert!(!negligible_rate(2.0, 1.5));
        assert!(negligible_rate(0.0, 1.5));
    }

    #[test]
    fn unserved_users_get_no_rate_rows() {
        // paper-fig3's heuristic plan serves both users in (nearly) every
        // moving slot; with user 2's beams zeroed its rate is 0 (< 1e-3
        // R_min) everywhere: no rows for it, four variables (s', μ', β', r)
        // fewer per moving slot that served it.
        let sc = crate::scenario::bundled("paper-fig3");
        let d = crate::optimize::heuristic::heuristic_decision(
            &sc,
            crate::optimize::heuristic::Via::Targets,
        )
        .expect("heuristic");
        let (full, vars) = build_p4(&sc, &d, 20.0, None);
        // The moving slots where user 2 is served (rate ≥ 1e-3 R_min).
        let served = (0..d.positions.len())
            .filter(|&i| !vars.fixed[i])
            .filter(|&i| {
                let r = slot_rate(
                    &sc,
                    d.positions[i],
                    &d.beams[i],
                    d.sensing_beams[i].as_ref(),
                    1,
                );
                !negligible_rate(r, sc.users[1].min_rate_bps_hz)
            })
            .count();
        let moving = vars.fixed.iter().filter(|f| !**f).count();
        assert!(served + 2 >= moving && served > 40, "{served} of {moving}");
        let mut cut = d.clone();
        for b in &mut cut.beams {
            b[1].fill(num_complex::Complex64::new(0.0, 0.0));
        }
        let (fewer, _) = build_p4(&sc, &cut, 20.0, None);
        assert_eq!(full.n_vars - fewer.n_vars, 4 * served);
    }
}
