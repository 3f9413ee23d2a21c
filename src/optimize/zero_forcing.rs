//! Baseline 2's beamformers (Section IV): zero-forcing information beams
//! with power allocation, plus one dedicated sensing beam in sensing slots.
//!
//! - Directions: f_k\[n\] = column k of H (Hᴴ H)⁻¹, H = [h_1 … h_K] at q[n−1], so
//!   h_iᴴ f_k = δ_ik (no inter-user interference; needs M ≥ K).
//! - Sensing beam: s\[n\] = √(c_e P_d/M)·a₀, so s sᴴ = c_e R_d with the
//!   heuristic's per-target scale c_e (within the C3 tolerance; the hover
//!   slots were counted for it), and the target's SNR is what they were
//!   chosen for. Sensing slots carry no information beam (it would add to
//!   the C3 deviation); the users are served in the other slots.
//! - Power allocation: w_k = √p_k f_k gives SINR_k = p_k / N_k, so user k
//!   needs min Σ_n p_n ‖f_n‖² s.t. (1/N) Σ_n log2(1 + p_n/N_n) ≥ R_k, whose
//!   optimum is water-filling p_n = (λ/‖f_n‖² − N_n)⁺ (KKT of the convex
//!   problem), with λ found by bisection on the rate; N_n = σ² (no
//!   interference: zero-forcing, and no sensing beam where users are served).

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::channel::{steering_vector_cos, user_channel};
use crate::model::CVec;
use crate::optimize::heuristic::hover_slots;
use crate::optimize::schedule::{scheduled_beams, Grouping};
use crate::scenario::Scenario;

/// Relative rate margin of the allocation (so the exact evaluator's check
/// holds after rounding).
const RATE_MARGIN: f64 = 1e-6;

pub use crate::optimize::schedule::zf_directions;

/// Water-filling powers p_n = (λ/c_n − N_n)⁺ meeting (1/N) Σ log2(1 + p_n/N_n) ≥ r.
pub fn water_fill(cost: &[f64], noise: &[f64], r: f64) -> Option<Vec<f64>> {
    let n = cost.len() as f64;
    let rate = |lam: f64| -> f64 {
        cost.iter()
            .zip(noise)
            .map(|(c, nn)| ((lam / c - nn).max(0.0) / nn + 1.0).log2())
            .sum::<f64>()
            / n
    };
    let mut hi = cost
        .iter()
        .zip(noise)
        .filter(|(c, _)| c.is_finite())
        .map(|(c, nn)| c * nn)
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let mut guard = 0;
    while rate(hi) < r {
        hi *= 2.0;
        guard += 1;
        if guard > 2000 || !hi.is_finite() {
            return None;
        }
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if rate(mid) >= r {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(
        cost.iter()
            .zip(noise)
            .map(|(c, nn)| (hi / c - nn).max(0.0))
            .collect(),
    )
}

/// Beams and sensing beams of baseline 2 along fixed positions and schedule.
#[allow(clippy::type_complexity)]
pub fn zf_beams(
    sc: &Scenario,
    positions: &[[f64; 2]],
    sensing: &[Option<usize>],
) -> Result<(Vec<Vec<CVec>>, Vec<Option<CVec>>)> {
    let (m, k) = (sc.m(), sc.k());
    if m < k {
        return Err(Error::NotFound(format!(
            "baseline 2 needs zero-forcing with M = {m} antennas for K = {k} users (M ≥ K)"
        )));
    }
    let sp = sc.uav.antenna_spacing_wavelengths;
    let mut dirs = Vec::with_capacity(positions.len());
    let mut noise = vec![Vec::with_capacity(positions.len()); k];
    for (i, q) in positions.iter().enumerate() {
        let h: Vec<CVec> = sc
            .users
            .iter()
            .map(|u| user_channel(*q, u.position, sc.altitude(), m, sp, sc.beta0()))
            .collect();
        // Where zero-forcing is impossible, and in sensing slots, the slot
        // serves no user (its cost is infinite for the water-filling).
        let f = if sensing[i].is_some() {
            None
        } else {
            zf_directions(&h)
        };
        for nk in noise.iter_mut() {
            nk.push(sc.user_noise_w());
        }
        dirs.push(f);
    }
    if dirs.iter().all(|f| f.is_none()) {
        return Err(Error::NotFound(
            "baseline 2: the users' channels are parallel in every slot; zero-forcing is impossible".into(),
        ));
    }
    let mut beams = vec![vec![CVec::zeros(m); k]; positions.len()];
    for (kk, u) in sc.users.iter().enumerate() {
        let cost: Vec<f64> = dirs
            .iter()
            .map(|f| f.as_ref().map_or(f64::INFINITY, |f| f[kk].norm_squared()))
            .collect();
        let p = water_fill(&cost, &noise[kk], u.min_rate_bps_hz * (1.0 + RATE_MARGIN)).ok_or_else(
            || Error::NotFound(format!("user {}: no zero-forcing power allocation", u.name)),
        )?;
        for (i, pi) in p.iter().enumerate() {
            if let Some(f) = &dirs[i] {
                beams[i][kk] = &f[kk] * Complex64::new(pi.sqrt(), 0.0);
            }
        }
    }
    Ok((beams, sensing_beams(sc, sensing)?))
}

/// The dedicated sensing beams s = √(c_e P_d/M)·a₀ of the sensing slots
/// (s sᴴ = c_e R_d, the heuristic's per-target scale c_e).
fn sensing_beams(sc: &Scenario, sensing: &[Option<usize>]) -> Result<Vec<Option<CVec>>> {
    let m = sc.m();
    let a0 = steering_vector_cos(1.0, m, sc.uav.antenna_spacing_wavelengths);
    let scales = (0..sc.e())
        .map(|e| hover_slots(sc, e).map(|h| h.1))
        .collect::<Result<Vec<f64>>>()?;
    Ok(sensing
        .iter()
        .map(|e| e.map(|e| &a0 * Complex64::new((scales[e] * sc.p_d_w() / m as f64).sqrt(), 0.0)))
        .collect())
}

/// Baseline 2's beams by scheduling, where zero-forcing among all K users
/// ([`zf_beams`]) is impossible or breaks C1: zero-forcing among the users
/// that are separable in a slot, the slots shared out by channel quality,
/// water-filling over each user's slots within P_max
/// ([`scheduled_beams`] with [`Grouping::ZeroForcing`]); sensing slots
/// carry only the dedicated sensing beam, as in [`zf_beams`].
#[allow(clippy::type_complexity)]
pub fn scheduled_zf_beams(
    sc: &Scenario,
    positions: &[[f64; 2]],
    sensing: &[Option<usize>],
) -> Result<(Vec<Vec<CVec>>, Vec<Option<CVec>>)> {
    let (m, k) = (sc.m(), sc.k());
    let sp = sc.uav.antenna_spacing_wavelengths;
    let chans: Vec<Vec<CVec>> = positions
        .iter()
        .map(|q| {
            sc.users
                .iter()
                .map(|u| user_channel(*q, u.position, sc.altitude(), m, sp, sc.beta0()))
                .collect()
        })
        .collect();
    let fixed: Vec<Option<Vec<CVec>>> = sensing
        .iter()
        .map(|e| e.map(|_| vec![CVec::zeros(m); k]))
        .collect();
    let beams = scheduled_beams(sc, &chans, &fixed, Grouping::ZeroForcing)?;
    Ok((beams, sensing_beams(sc, sensing)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn water_fill_two_slots_hand_value() {
        // Costs 1, 1, noise 1 and 1, rate 1: equal split, log2(1 + p) = 1 → p = 1 each.
        let p = water_fill(&[1.0, 1.0], &[1.0, 1.0], 1.0).unwrap();
        assert!(
            (p[0] - 1.0).abs() < 1e-9 && (p[1] - 1.0).abs() < 1e-9,
            "{p:?}"
        );
        // Noise 1 and 100, rate 0.5 (sum of log2 = 1): p = λ − N, only slot 1
        // active if λ < 100: log2(1 + p₁) = 1 → p₁ = 1, λ = 2.
        let p = water_fill(&[1.0, 1.0], &[1.0, 100.0], 0.5).unwrap();
        assert!((p[0] - 1.0).abs() < 1e-9 && p[1] == 0.0, "{p:?}");
    }
}
