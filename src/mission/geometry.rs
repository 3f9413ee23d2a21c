//! Distances in the plan's local frame (east, north metres), as the mission
//! conversion measures them: `hypot` norms, so the figures it writes (speeds,
//! merge deviations) are the same to the last bit.

use nalgebra::Vector2;

fn v2(a: [f64; 2]) -> Vector2<f64> {
    Vector2::from(a)
}

/// ‖v‖ (with `hypot`).
pub(crate) fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// ‖a − b‖ (with `hypot`).
pub(crate) fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = v2(a) - v2(b);
    d.x.hypot(d.y)
}

/// Where a slot that starts at q with velocity v ends: q + v·δt.
pub(crate) fn advance(q: [f64; 2], v: [f64; 2], dt: f64) -> [f64; 2] {
    [q[0] + v[0] * dt, q[1] + v[1] * dt]
}

/// Both coordinates finite.
pub(crate) fn finite2(v: [f64; 2]) -> bool {
    v[0].is_finite() && v[1].is_finite()
}

/// Distance of p from the segment a–b.
pub(crate) fn dist_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = v2(b) - v2(a);
    let ap = v2(p) - v2(a);
    let l2 = ab.dot(&ab);
    if l2 == 0.0 {
        return ap.x.hypot(ap.y);
    }
    let t = (ap.dot(&ab) / l2).clamp(0.0, 1.0);
    let off = ap - ab * t;
    off.x.hypot(off.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_hand_values() {
        // (5, 3) above the segment (0,0)–(10,0): 3; (13, 4) past its end: |(3, 4)| = 5;
        // a degenerate segment is a point.
        assert_eq!(dist_to_segment([5.0, 3.0], [0.0, 0.0], [10.0, 0.0]), 3.0);
        assert_eq!(dist_to_segment([13.0, 4.0], [0.0, 0.0], [10.0, 0.0]), 5.0);
        assert_eq!(dist_to_segment([3.0, 4.0], [0.0, 0.0], [0.0, 0.0]), 5.0);
        assert_eq!(dist([4.0, 1.0], [1.0, -3.0]), 5.0);
    }
}
