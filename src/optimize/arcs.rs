//! Legs lengthened into circular arcs, so the UAV can fly a chosen cruise
//! speed when the time between two rest points is long for the straight
//! line: the second initial point of Algorithm 1 (flown near the
//! power-minimising speed, since P(V) falls until ≈10.2 m/s) and the
//! trajectory of baseline 2 (flown at v_max).
//!
//! A leg is a maximal run of moving slots between two rest points (start,
//! hover slots, end) of a feasible trajectory. It keeps its slots and its end
//! points; its speed profile ramps from rest with 0.6·a_max to the cruise
//! speed c and back, and its path is the circular arc through both end points
//! whose length is the profile's distance. The radius is kept above
//! c²/(0.75·a_max), so the turn and the ramp together stay within C9.

use nalgebra::Vector2;

use crate::optimize::geometry::{point, runs, vec2};
use crate::optimize::heuristic::Trajectory;

/// Share of a_max used by the ramps (the rest is left to the turn).
const RAMP_SHARE: f64 = 0.6;
/// Share of a_max the centripetal part may use at cruise speed.
const TURN_SHARE: f64 = 0.75;
/// Largest half-angle of an arc (a full circle is π).
const MAX_HALF_ANGLE: f64 = 0.9 * std::f64::consts::PI;

/// Speeds of an m-slot leg from rest to rest with cruise speed c.
pub fn ramp_profile(m: usize, c: f64, dv: f64) -> Vec<f64> {
    (0..m)
        .map(|j| c.min((j + 1) as f64 * dv).min((m - j) as f64 * dv))
        .collect()
}

/// The half-angle φ of the arc with chord `chord` and length `length`
/// (sin φ/φ = chord/length), by bisection; 0 for a straight leg.
pub fn half_angle(chord: f64, length: f64) -> f64 {
    if length <= chord * (1.0 + 1e-12) || length <= 0.0 {
        return 0.0;
    }
    let ratio = chord / length;
    let (mut lo, mut hi) = (1e-12, std::f64::consts::PI);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid.sin() / mid > ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The point at arc length s along the arc from a to b with half-angle φ,
/// bulging to the left of a→b when `left` (a straight line when φ = 0).
pub fn arc_point(a: [f64; 2], b: [f64; 2], phi: f64, left: bool, s: f64, length: f64) -> [f64; 2] {
    let (va, vb) = (vec2(a), vec2(b));
    let ab = vb - va;
    let chord = ab.norm();
    if phi <= 1e-9 || chord <= 0.0 {
        let f = if length > 0.0 { s / length } else { 0.0 };
        return point(va + ab * f);
    }
    let e = ab / chord;
    let nrm = if left {
        Vector2::new(-e.y, e.x)
    } else {
        Vector2::new(e.y, -e.x)
    };
    let r = chord / (2.0 * phi.sin());
    let mid = (va + vb) * 0.5;
    let c = mid - nrm * r * phi.cos();
    let start = (a[1] - c.y).atan2(a[0] - c.x);
    // Turning from a towards the apex c + r·n: right-hand (clockwise) when
    // the bulge is on the left.
    let sign = if left { -1.0 } else { 1.0 };
    let ang = start + sign * (s / r);
    point(c + Vector2::new(ang.cos(), ang.sin()) * r)
}

/// The legs (first slot, slot count) of a trajectory: maximal runs of
/// slots with v ≠ 0.
pub fn legs(traj: &Trajectory) -> Vec<(usize, usize)> {
    runs(traj.velocities.len(), |j| {
        vec2(traj.velocities[j]).norm_squared() > 1e-18
    })
}

/// Replaces every leg of `traj` by an arc flown with cruise speed up to
/// `cruise` (m/s), from rest to rest; `left(a, b)` chooses each arc's side.
/// A leg whose straight line already needs more than `cruise` keeps its
/// speed-profile shape with the cruise speed the straight line needs.
pub fn lengthen(
    traj: &Trajectory,
    cruise: f64,
    a_max: f64,
    dt: f64,
    end: [f64; 2],
    left: &dyn Fn([f64; 2], [f64; 2]) -> bool,
) -> Trajectory {
    let mut out = traj.clone();
    let n = traj.positions.len();
    let dv = RAMP_SHARE * a_max * dt;
    for (s0, m) in legs(traj) {
        let a = traj.positions[s0];
        let b = if s0 + m < n {
            traj.positions[s0 + m]
        } else {
            end
        };
        let chord = (vec2(b) - vec2(a)).norm();
        let dist = |c: f64| ramp_profile(m, c, dv).iter().sum::<f64>() * dt;
        // The lowest cruise speed that covers the chord: if even `cruise`
        // cannot, leave this leg as it is.
        if dist(cruise) < chord {
            continue;
        }
        let ok = |c: f64| {
            let len = dist(c);
            let phi = half_angle(chord, len);
            if phi > MAX_HALF_ANGLE {
                return false;
            }
            phi <= 1e-9 || c * c / (chord / (2.0 * phi.sin())) <= TURN_SHARE * a_max
        };
        let mut c = cruise;
        if !ok(c) {
            // Bisection for the fastest cruise speed the arc allows (the
            // straight line at the slowest covering speed always does).
            let (mut lo, mut hi) = (0.0, cruise);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if dist(mid) < chord || ok(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            c = lo;
            if dist(c) < chord {
                continue;
            }
        }
        let speeds = ramp_profile(m, c, dv);
        let len: f64 = speeds.iter().sum::<f64>() * dt;
        let phi = half_angle(chord, len);
        let side = left(a, b);
        let mut s = 0.0;
        let mut pts = Vec::with_capacity(m + 1);
        pts.push(a);
        for u in &speeds {
            s += u * dt;
            pts.push(arc_point(a, b, phi, side, s.min(len), len));
        }
        *pts.last_mut().expect("m ≥ 1") = b;
        for j in 0..m {
            out.positions[s0 + j] = pts[j];
            out.velocities[s0 + j] = point((vec2(pts[j + 1]) - vec2(pts[j])) / dt);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_profile_hand_values() {
        // m = 5, c = 10, dv = 3: min(10, 3(j+1), 3(5−j)) = 3, 6, 9, 6, 3.
        assert_eq!(ramp_profile(5, 10.0, 3.0), vec![3.0, 6.0, 9.0, 6.0, 3.0]);
        // m = 6, c = 4, dv = 3: 3, 4, 4, 4, 4, 3.
        assert_eq!(
            ramp_profile(6, 4.0, 3.0),
            vec![3.0, 4.0, 4.0, 4.0, 4.0, 3.0]
        );
    }

    #[test]
    fn half_angle_of_a_semicircle() {
        // A semicircle of radius 1: chord 2, length π, φ = π/2.
        let phi = half_angle(2.0, std::f64::consts::PI);
        assert!((phi - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert_eq!(half_angle(2.0, 2.0), 0.0);
    }

    #[test]
    fn arc_point_semicircle_apex_and_end() {
        // a = (0,0), b = (2,0), semicircle bulging left (+y): centre (1,0),
        // apex (1,1) at s = π/2, b at s = π.
        let pi = std::f64::consts::PI;
        let apex = arc_point([0.0, 0.0], [2.0, 0.0], pi / 2.0, true, pi / 2.0, pi);
        assert!(
            (apex[0] - 1.0).abs() < 1e-9 && (apex[1] - 1.0).abs() < 1e-9,
            "{apex:?}"
        );
        let end = arc_point([0.0, 0.0], [2.0, 0.0], pi / 2.0, true, pi, pi);
        assert!(
            (end[0] - 2.0).abs() < 1e-9 && end[1].abs() < 1e-9,
            "{end:?}"
        );
        let right = arc_point([0.0, 0.0], [2.0, 0.0], pi / 2.0, false, pi / 2.0, pi);
        assert!((right[1] + 1.0).abs() < 1e-9, "{right:?}");
    }
}
