//! Baseline 1's fixed path in P4 (Section IV, erratum 10): which segment of
//! the polyline a waypoint lies on, and its corners.

use crate::model::horizontal_distance;
use crate::optimize::geometry::distance_to_segment;

/// A waypoint this close (m) to an interior vertex of a fixed path is on
/// that corner, and P4 keeps it there (see
/// [`build_p4`](crate::optimize::p4::build::build_p4)).
pub const CORNER_M: f64 = 1e-6;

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
        distance_to_segment(q, a, b)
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

/// The interior vertex of `path` (a corner) that q is on, if any.
pub fn corner_at(path: &[[f64; 2]], q: [f64; 2]) -> Option<[f64; 2]> {
    path[1..path.len() - 1]
        .iter()
        .find(|c| horizontal_distance(**c, q) <= CORNER_M)
        .copied()
}

#[cfg(test)]
mod tests {
    use super::*;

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
    }

    #[test]
    fn corners_are_interior_vertices_only() {
        // (10, 0) is the corner of (0,0) → (10,0) → (10,10); the end points
        // are not corners, nor is a point 1e-3 m off the corner.
        let path = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert_eq!(corner_at(&path, [10.0, 0.0]), Some([10.0, 0.0]));
        assert_eq!(corner_at(&path, [0.0, 0.0]), None);
        assert_eq!(corner_at(&path, [10.0, 10.0]), None);
        assert_eq!(corner_at(&path, [10.0, 1e-3]), None);
    }
}
