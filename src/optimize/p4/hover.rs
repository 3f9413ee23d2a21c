//! How far P4 may move a target's hover slots (C7 with C4 kept, erratum 8).
//!
//! With the nadir ULA of the model (cos θ = H/Ψ) a sensing slot's SNR
//! c_e(q)·aᴴRa depends on q only through the horizontal distance r to the
//! target, so C4 holds for every hover point within ρ of the target when
//! Σ_slots min_{0 ≤ r ≤ ρ} SNR_slot(r) ≥ Γ_th. [`hover_radius`] finds the
//! largest such ρ ≤ D − margin (D the hover radius of C7, the margin for
//! the flight: `flight_margin`) by bisection, the minimum over r sampled;
//! the exact evaluator judges every step anyway.

use crate::decision::Decision;
use crate::model::horizontal_distance;
use crate::model::sensing::sensing_snr;
use crate::model::{covariance, CMat};
use crate::optimize::hover_points::flight_margin;
use crate::scenario::Scenario;

/// Samples of r in [0, ρ] for the minimum of a slot's SNR.
const SAMPLES: usize = 16;
/// C4 is kept with this relative margin.
const SNR_MARGIN: f64 = 1e-6;

/// The SNR slot `i` (covariance `r_cov`) gives target e at horizontal distance `r`.
fn snr_at(sc: &Scenario, e: usize, r_cov: &CMat, r: f64) -> f64 {
    let t = &sc.targets[e];
    let q = [t.position[0] + r, t.position[1]];
    sensing_snr(
        q,
        t.position,
        sc.altitude(),
        sc.m(),
        sc.uav.antenna_spacing_wavelengths,
        t.rcs_m2,
        sc.beta0(),
        sc.sensing_noise_w(),
        r_cov,
    )
}

/// Σ over the slots of the least SNR within ρ of the target (sampled).
fn worst_snr(sc: &Scenario, e: usize, covs: &[CMat], rho: f64) -> f64 {
    covs.iter()
        .map(|c| {
            (0..=SAMPLES)
                .map(|j| snr_at(sc, e, c, rho * j as f64 / SAMPLES as f64))
                .fold(f64::INFINITY, f64::min)
        })
        .sum()
}

/// The radius ρ ≤ D around target e within which P4 may move e's hover
/// slots of `d` keeping C4 (module doc); None when it must pin them (no
/// such ρ reaches the slots' current distance, or e is not sensed).
pub fn hover_radius(sc: &Scenario, d: &Decision, e: usize) -> Option<f64> {
    let t = &sc.targets[e];
    let slots: Vec<usize> = (0..d.sensing.len())
        .filter(|&i| d.sensing[i] == Some(e))
        .collect();
    let now = slots
        .iter()
        .map(|&i| horizontal_distance(d.positions[i], t.position))
        .fold(0.0, f64::max);
    let max = t.hover_radius_m - flight_margin(t.hover_radius_m);
    // (A point the last solve left on the disc's edge, to its tolerance, is on it.)
    if slots.is_empty() || now > max * (1.0 + 1e-6) {
        return None;
    }
    let max = max.max(now);
    let covs: Vec<CMat> = slots
        .iter()
        .map(|&i| covariance(&d.beams[i], d.sensing_beams[i].as_ref()))
        .collect();
    let need = sc.snr_threshold(e) * (1.0 + SNR_MARGIN);
    let ok = |rho: f64| worst_snr(sc, e, &covs, rho) >= need;
    if ok(max) {
        return Some(max);
    }
    if !ok(now) {
        return None;
    }
    let (mut lo, mut hi) = (now, max);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn hover_radius_is_d_with_margin_and_shrinks_with_the_threshold() {
        // paper-fig3's heuristic senses each target straight above it with
        // ≈6.2 dB against 0 dB: the whole disc of D − 1 m = 4 m keeps C4
        // (SNR at 4 m: Ψ⁴ grows by (1616/1600)² = 1.020, −0.09 dB), so ρ = 4 m.
        let sc = fig3();
        let d = crate::optimize::heuristic::heuristic_decision(
            &sc,
            crate::optimize::heuristic::Via::Targets,
        )
        .expect("heuristic");
        let rho = hover_radius(&sc, &d, 0).expect("movable");
        assert!((rho - 4.0).abs() < 1e-12, "{rho}");
        // The SNR straight above, Γ(0): a threshold just below it leaves a
        // disc smaller than D, just above it none at all.
        let g0: f64 = (0..d.sensing.len())
            .filter(|&i| d.sensing[i] == Some(0))
            .map(|i| snr_at(&sc, 0, &covariance(&d.beams[i], None), 0.0))
            .sum();
        let db = crate::scenario::lin_to_db(g0);
        let tight = sc.with_snr_threshold_db(db - 0.05);
        let rho = hover_radius(&tight, &d, 0).expect("a smaller disc");
        // (Ψ⁴ alone costs 0.05 dB at r ≈ 3.0 m: (1 + r²/1600)² = 10^0.005.)
        assert!(rho > 0.0 && rho < 3.1, "{rho}");
        assert!(hover_radius(&sc.with_snr_threshold_db(db + 0.05), &d, 0).is_none());
    }
}
