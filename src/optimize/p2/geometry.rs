//! The fixed geometry of one P2 instance along a given trajectory: the
//! users' channels, the sensing candidates of the presolve (C7, C10: α_{e,n}
//! exists only where the trajectory hovers at rest within the hover radius
//! of target e), and the checks that need nothing but the geometry.

use nalgebra::Vector2;
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::channel::{steering_vector, user_channel};
use crate::model::sensing::snr_scale;
use crate::model::{horizontal_distance, CMat, CVec};
use crate::scenario::Scenario;

/// The fixed geometry of one P2 instance.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// H̄_k\[n\] = h_k h_kᴴ / σ².
    pub hbar: Vec<Vec<CMat>>,
    /// h_k\[n\] (for rates of extracted beams).
    pub h: Vec<Vec<CVec>>,
    /// Candidate targets per slot with G_e\[n\] = c_e(q) a aᴴ, so the slot's SNR is Tr(W G).
    pub candidates: Vec<Vec<(usize, CMat)>>,
}

/// Channels and sensing candidates along a fixed trajectory (the presolve of C7/C10).
pub fn geometry(sc: &Scenario, positions: &[[f64; 2]], velocities: &[[f64; 2]]) -> Geometry {
    let m = sc.m();
    let sp = sc.uav.antenna_spacing_wavelengths;
    let noise = sc.user_noise_w();
    let mut hbar = Vec::with_capacity(positions.len());
    let mut hs = Vec::with_capacity(positions.len());
    let mut candidates = Vec::with_capacity(positions.len());
    for (q, v) in positions.iter().zip(velocities) {
        let h: Vec<CVec> = sc
            .users
            .iter()
            .map(|u| user_channel(*q, u.position, sc.altitude(), m, sp, sc.beta0()))
            .collect();
        hbar.push(
            h.iter()
                .map(|hk| (hk * hk.adjoint()) / Complex64::new(noise, 0.0))
                .collect(),
        );
        hs.push(h);
        let at_rest = Vector2::from(*v).norm() <= 1e-9;
        let mut c = Vec::new();
        if at_rest {
            for (e, t) in sc.targets.iter().enumerate() {
                if horizontal_distance(*q, t.position) <= t.hover_radius_m * (1.0 - 1e-9) {
                    let a = steering_vector(*q, t.position, sc.altitude(), m, sp);
                    let scale = snr_scale(
                        *q,
                        t.position,
                        sc.altitude(),
                        t.rcs_m2,
                        sc.beta0(),
                        sc.sensing_noise_w(),
                    );
                    c.push((e, (&a * a.adjoint()) * Complex64::new(scale, 0.0)));
                }
            }
        }
        candidates.push(c);
    }
    Geometry {
        hbar,
        h: hs,
        candidates,
    }
}

/// The presolve's α = 1: when target e's candidate slots are exactly as
/// many as the fewest hover slots that can reach its threshold (the
/// heuristic's count at the best per-slot SNR C3 allows, hovering above it),
/// and none of them can sense another target, C4 needs every one of them:
/// α = 1 there. (Measured on scale-n300: with α free, the penalty −τΣα
/// dominates the objective and Clarabel's relative gap stalls at ~2e-6.)
pub fn forced_candidates(sc: &Scenario, geo: &Geometry) -> Vec<bool> {
    let need: Vec<Option<usize>> = (0..sc.e())
        .map(|e| {
            crate::optimize::heuristic::hover_slots(sc, e)
                .ok()
                .map(|h| h.0)
        })
        .collect();
    let count: Vec<usize> = (0..sc.e())
        .map(|e| {
            geo.candidates
                .iter()
                .filter(|c| c.iter().any(|(ce, _)| *ce == e))
                .count()
        })
        .collect();
    geo.candidates
        .iter()
        .map(|c| c.len() == 1 && need[c[0].0] == Some(count[c[0].0]))
        .collect()
}

/// Checks that no user's rate target is out of reach even with all of
/// P_max on that user alone in every slot (no interference): if so, names it.
pub fn check_rates_reachable(sc: &Scenario, geo: &Geometry) -> Result<()> {
    let n = geo.h.len() as f64;
    for (kk, u) in sc.users.iter().enumerate() {
        let best: f64 = geo
            .h
            .iter()
            .map(|hs| (1.0 + sc.p_max_w() * hs[kk].norm_squared() / sc.user_noise_w()).log2())
            .sum::<f64>()
            / n;
        if best < u.min_rate_bps_hz {
            return Err(Error::NotFound(format!(
                "user {}: needs an average {} bps/Hz, but even all of P_max = {} W on it alone in every slot gives only {:.4} bps/Hz on this trajectory",
                u.name,
                u.min_rate_bps_hz,
                sc.p_max_w(),
                best
            )));
        }
    }
    Ok(())
}
