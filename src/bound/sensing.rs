//! (a) Sensing: each target e needs n_e ≥ ⌈SNR_e^th / s_e⌉ hover slots (C4),
//! s_e the best per-slot SNR that C3 and C1 allow (straight above the target,
//! C7), each transmitting Tr(R) ≥ (1 − tol)·P_d (C3).

use super::relax::{down, Relaxed};
use crate::model::sensing::snr_scale;
use crate::scenario::Scenario;

/// (a) The best SNR one sensing slot of target `e` can add to Γ_e (C4):
/// c_e(q)·aᴴRa ≤ c_e(d_e) · M · min(P_d + ‖R − R_d‖_F, Tr R) with
/// c_e(q) = ϑβ₀²/(16πΨ⁴σ_e²) largest at Ψ = H (straight above), aᴴR_d a ≤ P_d M,
/// |aᴴ(R − R_d)a| ≤ ‖R − R_d‖_F ‖a‖² (C3), aᴴRa ≤ ‖a‖² λ_max(R) ≤ M Tr R (C1).
pub fn best_slot_snr(sc: &Scenario, e: usize) -> f64 {
    best_slot_snr_with(
        sc,
        e,
        sc.sensing.beampattern_tolerance * sc.p_d_w(),
        sc.p_max_w(),
    )
}

/// [`best_slot_snr`] with the C3 deviation and P_max given (relaxed by the bound).
pub(crate) fn best_slot_snr_with(sc: &Scenario, e: usize, c3_dev: f64, p_max: f64) -> f64 {
    let t = &sc.targets[e];
    let c = snr_scale(
        t.position,
        t.position,
        sc.altitude(),
        t.rcs_m2,
        sc.beta0(),
        sc.sensing_noise_w(),
    );
    c * sc.m() as f64 * (sc.p_d_w() + c3_dev).min(p_max)
}

/// Smallest count n with n·per_slot ≥ need, rounded so that a float error can
/// only lower it.
fn slots_needed(need: f64, per_slot: f64) -> usize {
    if need <= 0.0 {
        return 0;
    }
    let x = need / per_slot * (1.0 - 1e-12);
    (x.ceil().max(1.0)) as usize
}

/// What (a) gives: the hover slots per target and their transmit power.
pub(crate) struct SensingPart {
    /// n_e per target.
    pub hover_slots: Vec<usize>,
    /// Σ_e of the least transmit power over target e's sensing slots (a sum over slots, W).
    pub transmit_w: f64,
    /// Why no plan can be feasible (a target needs more than N_s^max slots).
    pub infeasible: Vec<String>,
}

/// (a) for every target: n_e, and the sensing slots' transmit power
/// Σ_e max(n_e·(P_d − dev), SNR_e^th / (M·c_e(d_e))).
pub(crate) fn sensing_part(sc: &Scenario, rel: &Relaxed) -> SensingPart {
    let mut infeasible = Vec::new();
    let mut hover_slots = Vec::with_capacity(sc.e());
    let mut transmit_w = 0.0;
    for (e, t) in sc.targets.iter().enumerate() {
        let th = down(sc.snr_threshold(e));
        let per_slot = best_slot_snr_with(sc, e, rel.c3_dev, rel.p_max);
        let ne = slots_needed(th, per_slot);
        if ne as i64 > t.max_sensing_slots {
            infeasible.push(format!(
                "target {}: its SNR threshold {} dB needs {ne} sensing slots even at the best per-slot SNR \
                 {:.2} dB that C3 and P_max allow (hovering straight above it), but max_sensing_slots = {} (C4, C6)",
                t.name,
                t.snr_min_db,
                10.0 * per_slot.log10(),
                t.max_sensing_slots
            ));
        }
        // Tr R ≥ ‖R‖_F ≥ ‖R_d‖_F − ‖R − R_d‖_F = P_d − dev (C3), and
        // Σ_slots M·c_e(d_e)·Tr R ≥ Σ_slots SNR ≥ th (C4).
        let c_nadir = per_slot / (sc.p_d_w() + rel.c3_dev).min(rel.p_max);
        let floor = (sc.p_d_w() - rel.c3_dev).max(0.0);
        transmit_w += (ne as f64 * floor).max(if ne > 0 { th / c_nadir } else { 0.0 });
        hover_slots.push(ne);
    }
    SensingPart {
        hover_slots,
        transmit_w,
        infeasible,
    }
}
