//! P4's constraint blocks, one small function each (Section III-B): the
//! kinematics C8, speed C10, acceleration C9, hover and its disc C7, a fixed path's segment,
//! the trust region, ‖v‖³ and the linearised induced-power factor C17, and
//! C2c's average. Each returns conic [`Block`]s over the variable indices
//! given; the unit tests check them at hand-computed points.

use crate::model::horizontal_distance;
use crate::optimize::conic::{nonneg_block, pow_block, soc_block, zero_block, Affine, Block};
use crate::optimize::geometry::direction;

fn var2(i: [usize; 2], c: f64) -> [Affine; 2] {
    [Affine::var(i[0], c), Affine::var(i[1], c)]
}

/// C8: q[i+1] − q\[i\] − v\[i\]·δt = 0.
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

/// C7 (erratum 6) with C4 kept: a hover waypoint within ρ of its target,
/// ‖q − d_e‖ ≤ ρ, ρ at most the hover radius D (see
/// [`hover`](crate::optimize::p4::hover) for the ρ that keeps C4).
pub fn hover_disc_block(q: [usize; 2], target: [f64; 2], radius: f64) -> Block {
    let rows = (0..2)
        .map(|d| Affine::var(q[d], 1.0).plus_const(-target[d]))
        .collect();
    soc_block(Affine::constant(radius), rows)
}

/// C9: ‖v\[i\] − v[i−1]‖ ≤ a_max·δt; `prev` None means from (or to) rest.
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

/// The waypoint q on the segment a → b of a fixed path: q = a + t(b − a),
/// 0 ≤ t ≤ 1, as n̂·(q − a) = 0 (zero cone) and 0 ≤ d̂·(q − a) ≤ |b − a|
/// (two nonnegative rows), d̂ = (b − a)/|b − a| and n̂ = (−d̂_y, d̂_x). A
/// degenerate segment (a = b) takes d̂ = (1, 0) and so pins q = a.
pub fn path_segment_block(q: [usize; 2], a: [f64; 2], b: [f64; 2]) -> [Block; 2] {
    let len = horizontal_distance(a, b);
    let d = if len <= 1e-12 {
        [1.0, 0.0]
    } else {
        direction(a, b)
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

/// The trust region |q_d − qᵗ_d| ≤ ρ on both coordinates.
pub fn trust_block(q: [usize; 2], q_t: [f64; 2], rho: f64) -> Block {
    let mut rows = Vec::with_capacity(4);
    for d in 0..2 {
        rows.push(Affine::var(q[d], -1.0).plus_const(q_t[d] + rho));
        rows.push(Affine::var(q[d], 1.0).plus_const(rho - q_t[d]));
    }
    nonneg_block(rows)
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

/// C2c's average: Σ_n r_k\[n\] + (the fixed slots' exact rates, nats) ≥ N·R_min·ln 2.
pub fn rate_sum_block(r: &[usize], fixed_nats: f64, n_slots: usize, r_min: f64) -> Block {
    let mut e = Affine::constant(fixed_nats - n_slots as f64 * r_min * std::f64::consts::LN_2);
    for &ri in r {
        e = e.plus_var(ri, 1.0);
    }
    nonneg_block(vec![e])
}

/// Whether x is in the block's cone (to 1e-9), for the cones P4 uses.
#[cfg(test)]
pub(crate) fn holds(b: &Block, x: &[f64]) -> bool {
    use clarabel::solver::SupportedConeT;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::power::induced_factor;
    use clarabel::solver::SupportedConeT;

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
        // From rest: ‖v‖ = ‖(3, 4)‖ = 5 ≤ 5.
        assert!(holds(&accel_block(None, [0, 1], 5.0), &[3.0, 4.0]));
        assert!(!holds(&accel_block(None, [0, 1], 4.9), &[3.0, 4.0]));
    }

    #[test]
    fn hover_fix_and_trust_blocks() {
        // Hover: v = (0, 0) holds, (0, 0.1) does not.
        assert!(holds(&hover_block([0, 1]), &[0.0, 0.0]));
        assert!(!holds(&hover_block([0, 1]), &[0.0, 0.1]));
        // q = (2, −3) exactly.
        assert!(holds(&fix_point_block([0, 1], [2.0, -3.0]), &[2.0, -3.0]));
        assert!(!holds(&fix_point_block([0, 1], [2.0, -3.0]), &[2.0, -2.9]));
        // |q − (10, 20)| ≤ 5 per coordinate: (15, 16) holds, (15.1, 20) and
        // (10, 14.9) do not.
        let t = trust_block([0, 1], [10.0, 20.0], 5.0);
        assert!(holds(&t, &[15.0, 16.0]));
        assert!(!holds(&t, &[15.1, 20.0]));
        assert!(!holds(&t, &[10.0, 14.9]));
    }

    #[test]
    fn hover_disc_block_is_c7() {
        // Target (10, 20), ρ = 5: q = (13, 24) is 5 m away (3-4-5) and holds;
        // (13.1, 24) is 5.08 m away and (10, 25.01) 5.01 m: both break it.
        let b = hover_disc_block([0, 1], [10.0, 20.0], 5.0);
        assert!(holds(&b, &[13.0, 24.0]));
        assert!(holds(&b, &[10.0, 20.0]));
        assert!(!holds(&b, &[13.1, 24.0]));
        assert!(!holds(&b, &[10.0, 25.01]));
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
        // A degenerate segment a = b = (2, 2) pins q there: d̂ = (1, 0),
        // rows [q_y − 2], [q_x − 2, 2 − q_x].
        let [eq, ineq] = path_segment_block([0, 1], [2.0, 2.0], [2.0, 2.0]);
        assert!(holds(&eq, &[2.0, 2.0]) && holds(&ineq, &[2.0, 2.0]));
        assert!(!holds(&ineq, &[2.1, 2.0]));
        assert!(!holds(&eq, &[2.0, 2.1]));
    }
}
