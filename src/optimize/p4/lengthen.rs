//! P4's lengthening step: the one move that leaves a straight leg.
//!
//! **Why the trust-region SCA stops at straight legs** (issue 15, measured
//! on paper-fig3, where all 9 steps were rejected, each candidate 1e-7 W
//! worse than its start, i.e. the model's optimum was the start itself).
//! Between two rest points a leg of m slots has fixed end points, so flying
//! it faster than the straight line allows means flying a longer path. On a
//! straight leg the path length is stationary in the sideways displacement h
//! of the waypoints (it grows as h²), and so is the true objective: a
//! straight leg is a saddle point of P4 whenever its cruise speed is below
//! the power-minimising speed V* (P(V) falls until V*, 10.21 m/s there).
//! The surrogate cannot see that: C17 enters through the tangent of ‖v‖² at
//! vᵗ, which gives no credit at all for a velocity component across vᵗ, while
//! the convex blade and parasite terms charge it exactly, so the model's
//! optimum is the straight leg at every trust radius. Neither the trust
//! region nor the acceptance rule can change that, and the tangent is the
//! best global lower bound (any concave minorant of ‖v‖² tight at vᵗ lies
//! below it). From a slightly bent leg the SCA does move, but the majoriser
//! grows the bend by only a few per cent per step (the true curvature in h
//! is the small P′(V)/V, the majoriser's the large blade and parasite part).
//!
//! **The move.** Every leg whose speed profile is below the one a V* cruise
//! would fly (ramps at a_max from and to rest) is bent sideways by a sine
//! bump h·sin(πs/L) along its arc length s, h chosen so that the bent path
//! is as long as that profile flies, and re-timed along it with that
//! profile; each leg bends to the side where the fixed beams give its users
//! more rate. The result is only a linearisation point: P4 is solved around
//! it (C8–C10 hard, rates linearised there, the trust region centred there)
//! and the solution is judged by the exact evaluator against the current
//! plan, like every step ([`solve`](crate::optimize::p4::solve)).

use crate::decision::Decision;
use crate::model::power::{min_power_speed, propulsion_power};
use crate::optimize::geometry::{point, runs, vec2};
use crate::optimize::p4::rates::slot_rate;
use crate::scenario::Scenario;

/// A leg is lengthened only when its path grows by at least this (relative).
const MIN_GROWTH: f64 = 1e-4;

/// The legs of `d`: maximal runs of moving slots, as (first slot, count).
pub fn legs(d: &Decision) -> Vec<(usize, usize)> {
    runs(d.velocities.len(), |i| {
        d.sensing[i].is_none() && vec2(d.velocities[i]).norm_squared() > 1e-18
    })
}

/// Speeds of an m-slot leg cruising at c, ramping by dv per slot from rest
/// (`from_rest`) and to rest (`to_rest`).
pub fn cruise_profile(m: usize, c: f64, dv: f64, from_rest: bool, to_rest: bool) -> Vec<f64> {
    (0..m)
        .map(|j| {
            let up = if from_rest { (j + 1) as f64 * dv } else { c };
            let down = if to_rest { (m - j) as f64 * dv } else { c };
            c.min(up).min(down)
        })
        .collect()
}

/// The length of a polyline.
pub fn polyline_length(pts: &[[f64; 2]]) -> f64 {
    pts.windows(2)
        .map(|w| (vec2(w[1]) - vec2(w[0])).norm())
        .sum()
}

/// The polyline with every interior vertex moved sideways by
/// h·sin(π s/L) (s its arc length, L the total) along the unit normal of
/// its neighbours' chord, to the left of the direction of travel for h > 0.
pub fn bulge(pts: &[[f64; 2]], h: f64) -> Vec<[f64; 2]> {
    let len = polyline_length(pts);
    let mut out = pts.to_vec();
    if len <= 0.0 || pts.len() < 3 {
        return out;
    }
    let mut s = 0.0;
    for j in 1..pts.len() - 1 {
        s += (vec2(pts[j]) - vec2(pts[j - 1])).norm();
        let t = vec2(pts[j + 1]) - vec2(pts[j - 1]);
        if t.norm() <= 1e-12 {
            continue;
        }
        let t = t / t.norm();
        let amp = h * (std::f64::consts::PI * s / len).sin();
        out[j] = [pts[j][0] - amp * t.y, pts[j][1] + amp * t.x];
    }
    out
}

/// The points at arc lengths `dists` (non-decreasing, from 0) along a
/// polyline; past its end, its last point.
pub fn resample(pts: &[[f64; 2]], dists: &[f64]) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(dists.len());
    let (mut seg, mut base) = (0, 0.0);
    for &s in dists {
        loop {
            if seg + 1 >= pts.len() {
                out.push(pts[pts.len() - 1]);
                break;
            }
            let (a, b) = (vec2(pts[seg]), vec2(pts[seg + 1]));
            let l = (b - a).norm();
            if s <= base + l {
                let f = if l > 0.0 { (s - base) / l } else { 0.0 };
                out.push(point(a + (b - a) * f.clamp(0.0, 1.0)));
                break;
            }
            base += l;
            seg += 1;
        }
    }
    out
}

/// The leg through `pts` (its m + 1 waypoints, rest point to rest point)
/// bent to length `target` (bump amplitude h by bisection, to the left for
/// `left`) and re-timed with the slot speeds `speeds` scaled to that
/// length: the new m + 1 waypoints, or None if it is already as long.
pub fn bent_leg(
    pts: &[[f64; 2]],
    speeds: &[f64],
    target: f64,
    left: bool,
) -> Option<Vec<[f64; 2]>> {
    let len = polyline_length(pts);
    if target <= len * (1.0 + MIN_GROWTH) || len <= 0.0 {
        return None;
    }
    let sign = if left { 1.0 } else { -1.0 };
    let length_at = |h: f64| polyline_length(&bulge(pts, sign * h));
    let mut hi = len;
    if length_at(hi) < target {
        return None;
    }
    let mut lo = 0.0;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if length_at(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let path = bulge(pts, sign * hi);
    let scale = polyline_length(&path) / speeds.iter().sum::<f64>();
    let mut dists = Vec::with_capacity(speeds.len() + 1);
    let mut s = 0.0;
    dists.push(0.0);
    for u in speeds {
        s += u * scale;
        dists.push(s);
    }
    let mut out = resample(&path, &dists);
    *out.last_mut().expect("m + 1 points") = pts[pts.len() - 1];
    Some(out)
}

/// How much rate (Σ_k over the leg's slots of r_k/R_k) the fixed beams of
/// `d` give at the waypoints `pts` of the leg starting at slot `s0`.
fn rate_score(sc: &Scenario, d: &Decision, s0: usize, pts: &[[f64; 2]]) -> f64 {
    let mut score = 0.0;
    for (j, q) in pts[..pts.len() - 1].iter().enumerate() {
        let i = s0 + j;
        for (k, u) in sc.users.iter().enumerate() {
            let r = slot_rate(sc, *q, &d.beams[i], d.sensing_beams[i].as_ref(), k);
            score += r / u.min_rate_bps_hz.max(1e-9);
        }
    }
    score
}

/// `d` with every leg slower than a V* cruise bent towards it (module doc):
/// each leg's extra length is `share` of what the V* profile would fly.
/// None when no leg is worth it (estimated gain at most `min_gain_w`).
pub fn lengthened(sc: &Scenario, d: &Decision, share: f64, min_gain_w: f64) -> Option<Decision> {
    let n = d.velocities.len();
    let dt = sc.dt();
    let rotor = &sc.uav.rotor;
    let (v_star, _) = min_power_speed(rotor, sc.uav.v_max_mps);
    let dv = sc.uav.a_max_mps2 * dt;
    let mut out = d.clone();
    let mut gain = 0.0;
    for (s0, m) in legs(d) {
        let from_rest = s0 > 0 || sc.mission.start_at_rest;
        let to_rest = s0 + m < n || sc.mission.end_at_rest;
        let ideal = cruise_profile(m, v_star, dv, from_rest, to_rest);
        let mut pts: Vec<[f64; 2]> = d.positions[s0..s0 + m].to_vec();
        pts.push(d.positions.get(s0 + m).copied().unwrap_or(sc.mission.end));
        let len = polyline_length(&pts);
        let target = len + share * (ideal.iter().sum::<f64>() * dt - len);
        let bent = [true, false]
            .into_iter()
            .filter_map(|left| bent_leg(&pts, &ideal, target, left))
            .map(|p| (rate_score(sc, d, s0, &p), p))
            .max_by(|a, b| a.0.total_cmp(&b.0));
        let Some((_, p)) = bent else { continue };
        let before: f64 = (0..m)
            .map(|j| propulsion_power(rotor, vec2(d.velocities[s0 + j]).norm()))
            .sum();
        let mut after = 0.0;
        for j in 0..m {
            let v = point((vec2(p[j + 1]) - vec2(p[j])) / dt);
            after += propulsion_power(rotor, vec2(v).norm());
            out.positions[s0 + j] = p[j];
            out.velocities[s0 + j] = v;
        }
        gain += (before - after) / n as f64;
    }
    (gain > min_gain_w).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cruise_profile_ramps_from_and_to_rest() {
        // m = 6, c = 10.2, dv = 5: from and to rest 5, 10, 10.2, 10.2, 10, 5;
        // not from rest 10.2, 10.2, 10.2, 10.2, 10, 5.
        let p = cruise_profile(6, 10.2, 5.0, true, true);
        assert_eq!(p, vec![5.0, 10.0, 10.2, 10.2, 10.0, 5.0]);
        let p = cruise_profile(6, 10.2, 5.0, false, true);
        assert_eq!(p, vec![10.2, 10.2, 10.2, 10.2, 10.0, 5.0]);
    }

    #[test]
    fn bulge_and_resample_hand_values() {
        // Straight (0,0) → (10,0) → (20,0): the middle vertex is at s = 10
        // of L = 20, sin(π/2) = 1, so h = 3 moves it to (10, 3) (left of +x)
        // and h = −3 to (10, −3); the length becomes 2·√(100 + 9) = 20.881.
        let pts = [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]];
        let b = bulge(&pts, 3.0);
        assert_eq!(b[1], [10.0, 3.0]);
        assert_eq!(bulge(&pts, -3.0)[1], [10.0, -3.0]);
        assert!((polyline_length(&b) - 2.0 * 109f64.sqrt()).abs() < 1e-12);
        // Along (0,0) → (10,0) → (10,10): s = 5 → (5,0), 15 → (10,5), 30 →
        // past the end, (10,10).
        let l = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        let r = resample(&l, &[0.0, 5.0, 15.0, 30.0]);
        assert_eq!(r, vec![[0.0, 0.0], [5.0, 0.0], [10.0, 5.0], [10.0, 10.0]]);
    }

    #[test]
    fn lengthened_bends_paper_fig3s_slow_legs_and_keeps_their_ends() {
        // paper-fig3's heuristic: three straight legs (start → t1, t1 → t2,
        // t2 → end) of 141, 200 and 141 m below a 10.21 m/s cruise; all three
        // bend (the middle one to ≈214 m = 5 + 10 + 18·10.21 + 10 + 5), their
        // rest points and the hover slots stay, and C8 holds.
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml");
        let sc = Scenario::from_path(&path).expect("bundled scenario");
        let d = crate::optimize::heuristic::heuristic_decision(
            &sc,
            crate::optimize::heuristic::Via::Targets,
        )
        .expect("heuristic");
        let l = legs(&d);
        assert_eq!(l.len(), 3, "{l:?}");
        let out = lengthened(&sc, &d, 1.0, 0.0).expect("worth it");
        let n = d.positions.len();
        for i in 0..n {
            let next = out.positions.get(i + 1).copied().unwrap_or(sc.mission.end);
            let step = vec2(next) - vec2(out.positions[i]) - vec2(out.velocities[i]);
            assert!(step.norm() < 1e-9, "C8 at slot {i}");
            if d.sensing[i].is_some() {
                assert_eq!(out.positions[i], d.positions[i]);
            }
        }
        let (s0, m) = l[1];
        let len: f64 = (s0..s0 + m).map(|i| vec2(out.velocities[i]).norm()).sum();
        assert!(len > 210.0 && len < 214.5, "{len}");
        // Bent to the V* cruise, the legs are not worth bending again.
        assert!(lengthened(&sc, &out, 1.0, 1e-3).is_none());
    }

    #[test]
    fn bent_leg_has_the_target_length_and_keeps_its_ends() {
        // A 4-slot leg (0,0) → (40,0) at 10 m/s; bent to 44 m with the
        // speeds 5, 10, 10, 5 (sum 30, scaled by 44/30): the end points stay,
        // the path is 44 m long (to the bisection's precision), the first
        // step is 5·44/30 = 7.33 m and the bump is on the left (y > 0).
        let pts: Vec<[f64; 2]> = (0..=4).map(|j| [10.0 * j as f64, 0.0]).collect();
        let speeds = [5.0, 10.0, 10.0, 5.0];
        let p = bent_leg(&pts, &speeds, 44.0, true).expect("longer");
        assert_eq!(p[0], [0.0, 0.0]);
        assert_eq!(p[4], [40.0, 0.0]);
        assert!(p[2][1] > 0.0);
        let first = (vec2(p[1]) - vec2(p[0])).norm();
        assert!((first - 5.0 * 44.0 / 30.0).abs() < 1e-6, "{first}");
        // The re-timed points lie on the bent polyline, whose length is the
        // target; the chord-to-chord path through them is not longer.
        assert!(polyline_length(&p) <= 44.0 + 1e-9);
        assert!(polyline_length(&p) > 43.0);
        assert!(bent_leg(&pts, &speeds, 40.0, true).is_none());
    }
}
