//! Plane geometry of waypoints. The scenario and plan types keep `[f64; 2]`
//! (their file formats); the arithmetic is nalgebra's [`Vector2`], and these
//! functions convert at the edges.

use nalgebra::Vector2;

/// A point or vector of the plane as nalgebra's [`Vector2`].
pub fn vec2(p: [f64; 2]) -> Vector2<f64> {
    Vector2::new(p[0], p[1])
}

/// A [`Vector2`] back as the plan's `[x, y]`.
pub fn point(v: Vector2<f64>) -> [f64; 2] {
    [v.x, v.y]
}

/// The unit vector from `a` towards `b`; zero when they are within 1e-12 m.
pub fn direction(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = vec2(b) - vec2(a);
    let len = d.norm();
    if len <= 1e-12 {
        [0.0, 0.0]
    } else {
        point(d / len)
    }
}

/// The point of the segment a → b nearest to q.
pub fn project_on_segment(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let (q, a, b) = (vec2(q), vec2(a), vec2(b));
    let ab = b - a;
    let l2 = ab.norm_squared();
    if l2 <= 1e-24 {
        return point(a);
    }
    let t = ((q - a).dot(&ab) / l2).clamp(0.0, 1.0);
    point(a + ab * t)
}

/// Distance (m) from q to the segment a → b.
pub fn distance_to_segment(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (vec2(q) - vec2(project_on_segment(q, a, b))).norm()
}

/// Distance (m) from q to the polyline `path` (at least two vertices;
/// infinite for fewer).
pub fn distance_to_path(path: &[[f64; 2]], q: [f64; 2]) -> f64 {
    path.windows(2)
        .map(|w| distance_to_segment(q, w[0], w[1]))
        .fold(f64::INFINITY, f64::min)
}

/// Whether `u` is on the left of the directed line a → b (or on it): the
/// cross product (b − a) × (u − a) is not negative.
pub fn is_left_of(a: [f64; 2], b: [f64; 2], u: [f64; 2]) -> bool {
    (vec2(b) - vec2(a)).perp(&(vec2(u) - vec2(a))) >= 0.0
}

/// The maximal runs of indices 0..n where `keep` holds, as (first, count)
/// (a trajectory's legs: the runs of moving slots).
pub fn runs(n: usize, keep: impl Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if keep(i) {
            let s = i;
            while i < n && keep(i) {
                i += 1;
            }
            out.push((s, i - s));
        } else {
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_hand_values() {
        // keep = (0, 1, 1, 0, 1): runs (1, 2) and (4, 1); none kept: none.
        let keep = [false, true, true, false, true];
        assert_eq!(runs(5, |i| keep[i]), vec![(1, 2), (4, 1)]);
        assert!(runs(3, |_| false).is_empty());
        assert_eq!(runs(3, |_| true), vec![(0, 3)]);
    }

    #[test]
    fn direction_and_projection_hand_values() {
        // (0,0) → (3,4): length 5, unit (0.6, 0.8); a point onto itself: zero.
        assert_eq!(direction([0.0, 0.0], [3.0, 4.0]), [0.6, 0.8]);
        assert_eq!(direction([1.0, 1.0], [1.0, 1.0]), [0.0, 0.0]);
        // (3, 4) projects to (3, 0) on (0,0) → (10,0), 4 m away; (−2, 1)
        // beyond the start clamps to (0, 0), √5 away.
        assert_eq!(
            project_on_segment([3.0, 4.0], [0.0, 0.0], [10.0, 0.0]),
            [3.0, 0.0]
        );
        assert_eq!(
            distance_to_segment([3.0, 4.0], [0.0, 0.0], [10.0, 0.0]),
            4.0
        );
        assert!(
            (distance_to_segment([-2.0, 1.0], [0.0, 0.0], [10.0, 0.0]) - 5f64.sqrt()).abs() < 1e-15
        );
        // Polyline (0,0) → (10,0) → (10,10): (12, 5) is 2 m from the second leg.
        let path = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert_eq!(distance_to_path(&path, [12.0, 5.0]), 2.0);
    }

    #[test]
    fn left_of_a_line() {
        // a → b along +x: (5, 1) is on the left, (5, −1) on the right, (5, 0) on it.
        assert!(is_left_of([0.0, 0.0], [10.0, 0.0], [5.0, 1.0]));
        assert!(!is_left_of([0.0, 0.0], [10.0, 0.0], [5.0, -1.0]));
        assert!(is_left_of([0.0, 0.0], [10.0, 0.0], [5.0, 0.0]));
    }
}
