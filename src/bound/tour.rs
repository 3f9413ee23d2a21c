//! (b) Path: the UAV flies at least the shortest path start → the hover discs
//! of all targets (any order) → end (C7, C8). [`min_tour_length`] bounds it
//! from below: every order with a dual certificate (E ≤ 8), Held–Karp over
//! the disc-to-disc gaps (E ≤ 12), else a minimum spanning tree.

use nalgebra::Vector2;

type V2 = Vector2<f64>;

/// A disc: centre and radius.
pub type Disc = ([f64; 2], f64);

/// Orders refined at most by the permutation bound (after sorting by the
/// cheap certificate).
const MAX_REFINED_ORDERS: usize = 400;

/// How the shortest path (b) was bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathMethod {
    /// No target to visit: the straight line start → end.
    Direct,
    /// Every order of the targets, each with a dual (touring-discs) certificate.
    Permutations,
    /// Held–Karp over the disc-to-disc gaps (order-exact, discs relaxed).
    HeldKarp,
    /// Minimum spanning tree over the disc-to-disc gaps.
    SpanningTree,
}

fn v2(a: [f64; 2]) -> V2 {
    V2::from(a)
}

/// The unit vector from `from` to `to` (zero when they coincide).
fn unit(from: V2, to: V2) -> V2 {
    let d = (from - to).norm();
    if d <= 0.0 {
        V2::zeros()
    } else {
        (to - from) / d
    }
}

/// The dual certificate of the touring-discs problem: for |u_i| ≤ 1,
/// Σ_i ‖x_{i+1} − x_i‖ ≥ Σ_i u_i·(c_{i+1} − c_i) − Σ_{i interior} r_i ‖u_{i−1} − u_i‖
/// for every x_i in the disc (c_i, r_i); `pts` holds start, the discs in order, end
/// (radius 0 at start and end).
fn dual_tour_bound(pts: &[(V2, f64)], u: &[V2]) -> f64 {
    let mut s = 0.0;
    for i in 0..pts.len() - 1 {
        s += u[i].dot(&(pts[i + 1].0 - pts[i].0));
    }
    for i in 1..pts.len() - 1 {
        s -= pts[i].1 * (u[i - 1] - u[i]).norm();
    }
    s
}

/// A near-optimal point of the disc (c, r) for min ‖x − a‖ + ‖x − b‖ (only used
/// to pick the dual directions; any choice gives a valid certificate).
fn best_in_disc(a: V2, b: V2, c: V2, r: f64) -> V2 {
    let ab = b - a;
    let l2 = ab.dot(&ab);
    let t = if l2 > 0.0 {
        ((c - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let p = V2::new(a.x + t * ab.x, a.y + t * ab.y);
    if (p - c).norm() <= r {
        return p;
    }
    let at = |th: f64| V2::new(c.x + r * th.cos(), c.y + r * th.sin());
    let f = |th: f64| {
        let x = at(th);
        (x - a).norm() + (x - b).norm()
    };
    let steps = 64;
    let step = std::f64::consts::TAU / steps as f64;
    let best = (0..steps)
        .map(|i| i as f64 * step)
        .min_by(|x, y| f(*x).total_cmp(&f(*y)))
        .unwrap_or(0.0);
    // Golden-section search around the best grid angle.
    let (mut lo, mut hi) = (best - step, best + step);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let x1 = hi - g * (hi - lo);
        let x2 = lo + g * (hi - lo);
        if f(x1) <= f(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    at(0.5 * (lo + hi))
}

/// Certified lower bound on the length of the tour through the discs in this
/// order, with the dual directions of the centre path (cheap).
fn centre_order_bound(pts: &[(V2, f64)]) -> f64 {
    let u: Vec<V2> = (0..pts.len() - 1)
        .map(|i| unit(pts[i].0, pts[i + 1].0))
        .collect();
    dual_tour_bound(pts, &u)
}

/// Certified lower bound on the length of the tour through the discs in this
/// order, with the dual directions of a near-optimal touching path.
fn refined_order_bound(pts: &[(V2, f64)]) -> f64 {
    let mut x: Vec<V2> = pts.iter().map(|p| p.0).collect();
    for _ in 0..40 {
        for i in 1..pts.len() - 1 {
            x[i] = best_in_disc(x[i - 1], x[i + 1], pts[i].0, pts[i].1);
        }
    }
    let u: Vec<V2> = (0..pts.len() - 1).map(|i| unit(x[i], x[i + 1])).collect();
    dual_tour_bound(pts, &u)
}

/// Gap between two discs: every leg between them is at least this long.
pub(crate) fn gap(a: Disc, b: Disc) -> f64 {
    ((v2(a.0) - v2(b.0)).norm() - a.1 - b.1).max(0.0)
}

/// Every order of 0..e (Heap's algorithm, in its order of generation).
fn orders(e: usize) -> Vec<Vec<usize>> {
    let mut perm: Vec<usize> = (0..e).collect();
    let mut out = vec![perm.clone()];
    let mut c = vec![0usize; e];
    let mut i = 0;
    while i < e {
        if c[i] < i {
            if i % 2 == 0 {
                perm.swap(0, i);
            } else {
                perm.swap(c[i], i);
            }
            out.push(perm.clone());
            c[i] += 1;
            i = 0;
        } else {
            c[i] = 0;
            i += 1;
        }
    }
    out
}

/// Every order of the discs: the centre-path certificate of each, then the
/// refined certificate lazily from the most promising order (the minimum
/// over the orders is the bound).
fn permutations_bound(start: [f64; 2], end: [f64; 2], discs: &[Disc]) -> f64 {
    let pts_of = |p: &[usize]| -> Vec<(V2, f64)> {
        std::iter::once((v2(start), 0.0))
            .chain(p.iter().map(|&i| (v2(discs[i].0), discs[i].1)))
            .chain(std::iter::once((v2(end), 0.0)))
            .collect()
    };
    let mut orders: Vec<(f64, Vec<usize>)> = orders(discs.len())
        .into_iter()
        .map(|p| (centre_order_bound(&pts_of(&p)), p))
        .collect();
    orders.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best_refined = f64::INFINITY;
    for (j, (lb0, p)) in orders.iter().enumerate() {
        if *lb0 >= best_refined || j >= MAX_REFINED_ORDERS {
            return best_refined.min(*lb0);
        }
        let r = refined_order_bound(&pts_of(p)).max(*lb0);
        best_refined = best_refined.min(r);
    }
    best_refined
}

/// Held–Karp: best[mask][last] = shortest gap-path start → the discs of
/// `mask` ending at `last`; the bound is the best full path on to the end.
fn held_karp(s: Disc, t: Disc, discs: &[Disc]) -> f64 {
    let e = discs.len();
    let full = (1usize << e) - 1;
    let mut best = vec![f64::INFINITY; (full + 1) * e];
    for j in 0..e {
        best[(1 << j) * e + j] = gap(s, discs[j]);
    }
    for mask in 1..=full {
        for last in 0..e {
            let v = best[mask * e + last];
            if !v.is_finite() || mask & (1 << last) == 0 {
                continue;
            }
            for nxt in 0..e {
                if mask & (1 << nxt) != 0 {
                    continue;
                }
                let m2 = mask | (1 << nxt);
                let w = v + gap(discs[last], discs[nxt]);
                if w < best[m2 * e + nxt] {
                    best[m2 * e + nxt] = w;
                }
            }
        }
    }
    (0..e)
        .map(|j| best[full * e + j] + gap(discs[j], t))
        .fold(f64::INFINITY, f64::min)
}

/// Prim's minimum spanning tree over start, discs, end (gap weights): a
/// Hamiltonian path is a spanning tree, so no path is shorter.
pub(crate) fn spanning_tree(s: Disc, t: Disc, discs: &[Disc]) -> f64 {
    let nodes: Vec<Disc> = std::iter::once(s)
        .chain(discs.iter().copied())
        .chain(std::iter::once(t))
        .collect();
    let n = nodes.len();
    let mut in_tree = vec![false; n];
    let mut dist = vec![f64::INFINITY; n];
    dist[0] = 0.0;
    let mut total = 0.0;
    for _ in 0..n {
        let (j, _) = (0..n)
            .filter(|&j| !in_tree[j])
            .map(|j| (j, dist[j]))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a node outside the tree");
        in_tree[j] = true;
        total += dist[j];
        for k in 0..n {
            if !in_tree[k] {
                dist[k] = dist[k].min(gap(nodes[j], nodes[k]));
            }
        }
    }
    total
}

/// (b) A lower bound on the length of any path start → a point of every disc
/// (any order) → end.
pub fn min_tour_length(start: [f64; 2], end: [f64; 2], discs: &[Disc]) -> (f64, PathMethod) {
    match discs.len() {
        0 => ((v2(start) - v2(end)).norm(), PathMethod::Direct),
        1..=8 => (
            permutations_bound(start, end, discs),
            PathMethod::Permutations,
        ),
        9..=12 => (
            held_karp((start, 0.0), (end, 0.0), discs),
            PathMethod::HeldKarp,
        ),
        _ => (
            spanning_tree((start, 0.0), (end, 0.0), discs),
            PathMethod::SpanningTree,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heaps_algorithm_gives_every_order_once() {
        // 4! = 24 distinct orders, the identity first.
        let o = orders(4);
        assert_eq!(o.len(), 24);
        assert_eq!(o[0], vec![0, 1, 2, 3]);
        let set: std::collections::BTreeSet<_> = o.into_iter().collect();
        assert_eq!(set.len(), 24);
    }

    #[test]
    fn tour_through_one_disc_is_the_exact_touching_path() {
        // (0,0) → disc (10,10) r 5 → (20,0): best touch point (10,5), 2√125 = 22.3607.
        // The centre-direction certificate alone gives 2√200 − 5·√2 = 21.213.
        let (l, m) = min_tour_length([0.0, 0.0], [20.0, 0.0], &[([10.0, 10.0], 5.0)]);
        assert_eq!(m, PathMethod::Permutations);
        let exact = 2.0 * 125f64.sqrt();
        assert!(l <= exact + 1e-12 && l > exact - 1e-6, "{l}");
    }

    #[test]
    fn held_karp_and_spanning_tree_on_a_line() {
        // Points x = 1..9 (radius 0) between 0 and 10: every order is ≥ 10, the
        // sorted one is exactly 10 (Held–Karp, 9 points).
        let pts: Vec<_> = (1..=9).map(|i| ([i as f64, 0.0], 0.0)).collect();
        let (l, m) = min_tour_length([0.0, 0.0], [10.0, 0.0], &pts);
        assert_eq!(m, PathMethod::HeldKarp);
        assert!((l - 10.0).abs() < 1e-12, "{l}");
        // 13 points x = 1..13, radius 0.25: MST = 14 edges of 1 − 0.5 (inner)
        // and 1 − 0.25 (the two ends): 12·0.5 + 2·0.75 = 7.5.
        let pts: Vec<_> = (1..=13).map(|i| ([i as f64, 0.0], 0.25)).collect();
        let (l, m) = min_tour_length([0.0, 0.0], [14.0, 0.0], &pts);
        assert_eq!(m, PathMethod::SpanningTree);
        assert!((l - 7.5).abs() < 1e-12, "{l}");
    }
}
