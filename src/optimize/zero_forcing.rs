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

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::channel::{steering_vector_cos, user_channel};
use crate::model::{CMat, CVec};
use crate::optimize::heuristic::hover_slots;
use crate::scenario::Scenario;

/// Relative rate margin of the allocation (so the exact evaluator's check
/// holds after rounding).
const RATE_MARGIN: f64 = 1e-6;

/// The zero-forcing directions f_k at one position (columns of H(HᴴH)⁻¹),
/// None where the channels are (numerically) linearly dependent: the Gram
/// matrix's smallest eigenvalue below 1e-9 of its largest. (A ULA sees only
/// cos θ: two users at the same angle of departure have parallel channels.)
pub fn zf_directions(h: &[CVec]) -> Option<Vec<CVec>> {
    let m = h.first()?.len();
    let k = h.len();
    let hm = CMat::from_fn(m, k, |i, j| h[j][i]);
    let gram: DMatrix<Complex64> = hm.adjoint() * &hm;
    let eig = nalgebra::SymmetricEigen::new(gram.clone());
    let (lo, hi) = eig
        .eigenvalues
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
    if lo.is_nan() || lo <= 1e-9 * hi {
        return None;
    }
    let inv = gram.try_inverse()?;
    let f = &hm * inv;
    Some((0..k).map(|j| f.column(j).into_owned()).collect())
}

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
    let a0 = steering_vector_cos(1.0, m, sp);
    let scales = (0..sc.e())
        .map(|e| hover_slots(sc, e).map(|h| h.1))
        .collect::<Result<Vec<f64>>>()?;
    let beam = |e: usize| &a0 * Complex64::new((scales[e] * sc.p_d_w() / m as f64).sqrt(), 0.0);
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
    let sensing_beams = sensing.iter().map(|e| e.map(beam)).collect();
    Ok((beams, sensing_beams))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zf_directions_are_biorthogonal() {
        // h1 = (1, 0), h2 = (1, 1): h_iᴴ f_k = δ_ik by construction.
        let h = vec![
            CVec::from_vec(vec![Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0)]),
            CVec::from_vec(vec![Complex64::new(1.0, 0.0), Complex64::new(1.0, 0.0)]),
        ];
        let f = zf_directions(&h).unwrap();
        for (i, hi) in h.iter().enumerate() {
            for (k, fk) in f.iter().enumerate() {
                let v = hi.dotc(fk);
                let want = if i == k { 1.0 } else { 0.0 };
                assert!((v.re - want).abs() < 1e-12 && v.im.abs() < 1e-12);
            }
        }
    }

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
