//! The convex minorant of the propulsion power P(V) (Zeng's model) as a
//! lower convex hull of step points, and (c) Jensen: the flying slots cost
//! at least the convex minorant of P on [0, v_max] (C10) at their average speed.

use super::relax::Relaxed;
use crate::model::power::{blade_and_parasite_power, induced_power};
use crate::scenario::Rotor;

/// Cells of the grids on which P(V) is minorised (split among the caps).
pub(crate) const CELL_BUDGET: usize = 1 << 17;

/// A lower convex hull of points sorted by x.
#[derive(Debug, Clone)]
pub(crate) struct Hull {
    pts: Vec<(f64, f64)>,
}

impl Hull {
    pub(crate) fn new(points: impl Iterator<Item = (f64, f64)>) -> Hull {
        let mut h: Vec<(f64, f64)> = Vec::new();
        for p in points {
            while h.len() >= 2 {
                let (a, b) = (h[h.len() - 2], h[h.len() - 1]);
                // Drop b when it lies on or above the chord a → p.
                if (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0) <= 0.0 {
                    h.pop();
                } else {
                    break;
                }
            }
            h.push(p);
        }
        Hull { pts: h }
    }

    /// min over the points of y − κx (= min over the hull vertices).
    pub(crate) fn min_affine(&self, kappa: f64) -> f64 {
        // Slopes of the hull edges increase; the minimiser is the first vertex
        // whose outgoing edge has slope ≥ κ.
        let p = &self.pts;
        let (mut lo, mut hi) = (0usize, p.len() - 1);
        while lo < hi {
            let mid = (lo + hi) / 2;
            let slope = (p[mid + 1].1 - p[mid].1) / (p[mid + 1].0 - p[mid].0);
            if slope >= kappa {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        p[lo].1 - kappa * p[lo].0
    }

    /// The piecewise-linear convex function through the hull, at x in its range.
    pub(crate) fn eval(&self, x: f64) -> f64 {
        let p = &self.pts;
        let i = p.partition_point(|q| q.0 < x).clamp(1, p.len() - 1);
        let (a, b) = (p[i - 1], p[i]);
        if b.0 <= a.0 {
            return a.1.min(b.1);
        }
        a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
    }

    /// (x, y) of the lowest vertex.
    pub(crate) fn lowest(&self) -> (f64, f64) {
        self.pts
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a non-empty hull")
    }

    /// Largest edge slope.
    pub(crate) fn max_slope(&self) -> f64 {
        self.pts
            .windows(2)
            .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0))
            .fold(0.0, f64::max)
    }
}

/// On the cell [a, b] of [0, c], P(V) ≥ (blade + parasite)(a) + induced(b)
/// (the first part rises with V, the second falls): a step minorant of P.
/// `both_ends` gives the points (a, lo) and (b, lo) of every step (whose hull
/// is a convex minorant of P on [0, c]); otherwise only (b, lo), enough for
/// min_{V ≤ c} P(V) − κV ≥ min_cells (lo − κ b) with κ ≥ 0.
pub(crate) fn step_hull(rotor: &Rotor, c: f64, cells: usize, both_ends: bool) -> Hull {
    let h = c / cells as f64;
    let mut pts = Vec::with_capacity(if both_ends { 2 * cells } else { cells });
    let mut rise_a = blade_and_parasite_power(rotor, 0.0);
    for i in 0..cells {
        let a = i as f64 * h;
        let b = if i + 1 == cells {
            c
        } else {
            (i + 1) as f64 * h
        };
        let rise_b = blade_and_parasite_power(rotor, b);
        let lo = rise_a + induced_power(rotor, b);
        if both_ends {
            pts.push((a, lo));
        }
        pts.push((b, lo));
        rise_a = rise_b;
    }
    Hull::new(pts.into_iter())
}

/// (c) The flying slots' propulsion (a sum over slots, W) by Jensen on the
/// convex minorant φ of P on [0, v_max]: `flying`·φ(max(path/(flying·δt), v_φ)),
/// v_φ the minimiser of φ (time is loose: a slower average costs no less).
pub(crate) fn jensen_bound(
    rotor: &Rotor,
    rel: &Relaxed,
    path: f64,
    flying: usize,
    dt: f64,
    infeasible: &mut Vec<String>,
) -> f64 {
    let cells_each = (CELL_BUDGET / 4).max(1024);
    let phi = step_hull(rotor, rel.v_max, cells_each, true);
    let (v_phi, p_phi) = phi.lowest();
    if flying == 0 {
        if path > 0.0 {
            infeasible.push("no slot is left to fly the path".into());
        }
        0.0
    } else {
        let v_avg = path / (flying as f64 * dt);
        if v_avg > rel.v_max {
            infeasible.push(format!(
                "the path of ≥ {path:.1} m needs an average {v_avg:.2} m/s > v_max over the {flying} flying slots"
            ));
            flying as f64 * p_phi
        } else {
            flying as f64 * phi.eval(v_avg.max(v_phi))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::power::propulsion_power;

    #[test]
    fn power_minorants_stay_below_p() {
        let r = crate::model::power::paper_rotor();
        let phi = step_hull(&r, 15.0, 4096, true);
        for i in 0..=3000 {
            let v = 15.0 * i as f64 / 3000.0;
            assert!(phi.eval(v) <= propulsion_power(&r, v) + 1e-12, "φ({v})");
        }
        // Its minimum is just below P(10.21) = 126.14 W, and at 5 m/s it is
        // the chord from P(0) = 168.6 W to the tangent point near 6.3 m/s:
        // 142.66 W < P(5) = 143.73 W.
        let (v, p) = phi.lowest();
        assert!(
            (v - 10.21).abs() < 0.05 && p <= 126.1387 && p > 126.12,
            "{v} {p}"
        );
        assert!((phi.eval(5.0) - 142.658).abs() < 0.02, "{}", phi.eval(5.0));
        // w(5, 0) = min_{V ≤ 5} P(V) = P(5) = 143.733 W (P falls up to v*).
        let w5 = step_hull(&r, 5.0, 1 << 15, false).min_affine(0.0);
        assert!(w5 <= 143.7332 && w5 > 143.72, "{w5}");
    }
}
