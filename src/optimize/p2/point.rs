//! The SCA point of P2: (μᵗ, φ̄ᵗ, αᵗ), around which C2a and C11b are
//! linearised, and the point of a set of beams (the start of the SCA).

use crate::model::channel::sinr;
use crate::model::CVec;
use crate::optimize::p2::geometry::Geometry;
use crate::scenario::Scenario;

/// The SCA point (μᵗ, φ̄ᵗ, αᵗ) around which C2a and C11b are linearised.
#[derive(Debug, Clone)]
pub struct ScaPoint {
    /// μᵗ_k\[n\], the SINR at the point.
    pub mu: Vec<Vec<f64>>,
    /// φ̄ᵗ_k\[n\] = 1 + interference/σ² at the point.
    pub phi: Vec<Vec<f64>>,
    /// αᵗ per slot and candidate (same order as the candidates).
    pub alpha: Vec<Vec<f64>>,
}

/// The SCA point of a set of beams: μ = SINR (capped), φ̄ = 1 + interference/σ².
pub fn sca_point_from_beams(
    sc: &Scenario,
    geo: &Geometry,
    beams: &[Vec<CVec>],
    sensing: &[Option<usize>],
) -> ScaPoint {
    let noise = sc.user_noise_w();
    let n = beams.len();
    let mut mu = vec![vec![0.0; sc.k()]; n];
    let mut phi = vec![vec![1.0; sc.k()]; n];
    for i in 0..n {
        for kk in 0..sc.k() {
            let h = &geo.h[i][kk];
            let interf: f64 = beams[i]
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != kk)
                .map(|(_, w)| h.dotc(w).norm_sqr())
                .sum();
            mu[i][kk] = sinr(h, &beams[i], kk, None, noise);
            phi[i][kk] = 1.0 + interf / noise;
        }
    }
    let alpha = (0..n)
        .map(|i| {
            geo.candidates[i]
                .iter()
                .map(|(e, _)| if sensing[i] == Some(*e) { 1.0 } else { 0.0 })
                .collect()
        })
        .collect();
    ScaPoint { mu, phi, alpha }
}
