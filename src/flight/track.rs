//! The track and the planned path as numbers: the time each sample stands
//! for, the planned polyline, distances to it.

use nalgebra::Vector2;

use super::TrackSample;
use crate::plan::Plan;

/// The duration each sample stands for (midpoint rule, capped).
pub(crate) fn weights(track: &[TrackSample], cap: f64) -> Vec<f64> {
    let n = track.len();
    (0..n)
        .map(|i| {
            let prev = if i > 0 {
                (track[i].time_s - track[i - 1].time_s).clamp(0.0, cap)
            } else {
                0.0
            };
            let next = if i + 1 < n {
                (track[i + 1].time_s - track[i].time_s).clamp(0.0, cap)
            } else {
                0.0
            };
            0.5 * (prev + next)
        })
        .collect()
}

/// Distance from p to the segment a–b.
pub(crate) fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (p, a) = (Vector2::from(p), Vector2::from(a));
    let d = Vector2::from(b) - a;
    let len2 = d.dot(&d);
    let t = if len2 > 0.0 {
        ((p - a).dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// The planned path q\[0\], …, q\[N\].
pub(crate) fn planned_path(plan: &Plan) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = plan.slots.iter().map(|s| s.position).collect();
    p.push(plan.end);
    p
}

/// |v| (with `hypot`).
pub(crate) fn speed(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_hand_values() {
        // (5, 3) above (0,0)–(10,0): 3; (13, 4) past the end: |(3, 4)| = 5.
        assert_eq!(segment_distance([5.0, 3.0], [0.0, 0.0], [10.0, 0.0]), 3.0);
        assert_eq!(segment_distance([13.0, 4.0], [0.0, 0.0], [10.0, 0.0]), 5.0);
        assert_eq!(
            segment_distance([3.0, 4.0], [1.0, 1.0], [1.0, 1.0]),
            13f64.sqrt()
        );
    }
}
