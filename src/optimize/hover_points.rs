//! Hover points off a target's centre for the heuristic: where the
//! polyline through the targets' centres is too long for T, the hover
//! point of each target moves within its hover disc (C7) toward the line of
//! its neighbours, as far as C4 still holds there with the heuristic's
//! sensing beam (issue 15: generator scenarios every scheme refused, whose
//! tour through the discs the bound does not rule out).
//!
//! The heuristic senses with one beam, the nadir steering vector a₀ with
//! power c·P_d (c ≤ [`max_scale`], inside C1 and C3). Hovering at
//! horizontal distance r from the target, its SNR falls with r (the path
//! loss Ψ⁻⁴ and the array gain |a(θ)ᴴa₀|² off nadir).

use nalgebra::Vector2;

use crate::model::channel::steering_vector_cos;
use crate::model::sensing::sensing_snr;
use crate::model::{horizontal_distance, CMat};
use crate::optimize::geometry::{point, project_on_segment, vec2};
use crate::scenario::Scenario;

/// The largest covariance scale c of the heuristic's sensing beam: C3
/// (c − 1 ≤ the beampattern tolerance, with a hair of margin) and C1
/// (c·P_d ≤ P_max).
pub fn max_scale(sc: &Scenario) -> f64 {
    (1.0 + sc.sensing.beampattern_tolerance * (1.0 - 1e-6)).min(sc.p_max_w() / sc.p_d_w())
}

/// The SNR (linear) at target e of one slot of the heuristic's sensing
/// beam √(c·P_d/M)·a₀ hovering at `q`.
pub fn nadir_beam_snr(sc: &Scenario, e: usize, q: [f64; 2], c: f64) -> f64 {
    let (m, spacing) = (sc.m(), sc.uav.antenna_spacing_wavelengths);
    let a0 = steering_vector_cos(1.0, m, spacing);
    let cov: CMat =
        &a0 * a0.adjoint() * num_complex::Complex64::new(c * sc.p_d_w() / m as f64, 0.0);
    let t = &sc.targets[e];
    sensing_snr(
        q,
        t.position,
        sc.altitude(),
        m,
        spacing,
        t.rcs_m2,
        sc.beta0(),
        sc.sensing_noise_w(),
        &cov,
    )
}

/// The scale c ≥ 1 with which `slots` hover slots at `q` meet target e's
/// threshold (C4, 1e-7 of margin); None above [`max_scale`].
pub fn hover_scale(sc: &Scenario, e: usize, q: [f64; 2], slots: usize) -> Option<f64> {
    let per_slot = nadir_beam_snr(sc, e, q, 1.0);
    let c = (sc.snr_threshold(e) * (1.0 + 1e-7) / (slots as f64 * per_slot)).max(1.0);
    (c <= max_scale(sc)).then_some(c)
}

/// How far inside C7's disc of radius `d` (m) a hover point off the
/// target's centre stays: the mission's default waypoint acceptance radius
/// (1 m), at most d/5, so that the flown hover point (the autopilot's
/// position hold, the mission items' 1e-7° coordinates) is still within d
/// of the target. (P4 keeps the same margin.)
pub fn flight_margin(d: f64) -> f64 {
    1.0f64.min(0.2 * d)
}

/// Samples of r for [`hover_reach`].
const SAMPLES: usize = 64;

/// How far from target e (m) `slots` hover slots may be and still meet C4
/// at the largest scale: the largest sampled r ≤ D − min(1 m, D/5) (the
/// flight margin P4 keeps too) such that every sample up to r meets it,
/// with 1e-6 of margin. None if the centre does not.
pub fn hover_reach(sc: &Scenario, e: usize, slots: usize) -> Option<f64> {
    let t = &sc.targets[e];
    let max = t.hover_radius_m - flight_margin(t.hover_radius_m);
    let need = sc.snr_threshold(e) * (1.0 + 1e-6);
    let c = max_scale(sc);
    let ok = |r: f64| {
        let q = [t.position[0] + r, t.position[1]];
        slots as f64 * nadir_beam_snr(sc, e, q, c) >= need
    };
    if max <= 0.0 || !ok(0.0) {
        return None;
    }
    let mut reach = 0.0;
    for j in 1..=SAMPLES {
        let r = max * j as f64 / SAMPLES as f64;
        if !ok(r) {
            break;
        }
        reach = r;
    }
    Some(reach)
}

/// The point of the disc of radius `rho` around `t` nearest to the segment
/// a → b: on the segment where it passes within `rho`, else on the disc's
/// edge toward the segment's nearest point.
pub fn pulled_point(t: [f64; 2], rho: f64, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let near = project_on_segment(t, a, b);
    let dist = horizontal_distance(t, near);
    if dist <= rho {
        return near;
    }
    let dir: Vector2<f64> = (vec2(near) - vec2(t)) / dist;
    point(vec2(t) + dir * rho)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulled_point_hand_values() {
        // Target at the origin, ρ = 2. Segment (−5, 1) → (5, 1) passes 1 m
        // away: the point is its nearest point (0, 1). Segment (−5, 4) →
        // (5, 4) passes 4 m away: the disc's edge toward it, (0, 2).
        let t = [0.0, 0.0];
        let p = pulled_point(t, 2.0, [-5.0, 1.0], [5.0, 1.0]);
        assert!((p[0]).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12, "{p:?}");
        let p = pulled_point(t, 2.0, [-5.0, 4.0], [5.0, 4.0]);
        assert!((p[0]).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12, "{p:?}");
        // A segment ending short of the target's foot: toward its end
        // (3, 4), 5 m away: 2·(3, 4)/5 = (1.2, 1.6).
        let p = pulled_point(t, 2.0, [3.0, 4.0], [10.0, 4.0]);
        assert!(
            (p[0] - 1.2).abs() < 1e-12 && (p[1] - 1.6).abs() < 1e-12,
            "{p:?}"
        );
    }
}
