//! The paper's physical models (Section II), as pure functions.
//!
//! - [`channel`]: ULA steering vector, user channels h_k, SINR (eq. (sinr)), rates (C2).
//! - [`sensing`]: the accumulated sensing SNR Γ_e (C4) and the desired covariance R_d (C3).
//! - [`power`]: Zeng's rotary-wing propulsion power P(V), with the paper's typo corrected.

pub mod channel;
pub mod power;
pub mod sensing;

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// A complex column vector (a beamformer or a steering vector).
pub type CVec = DVector<Complex64>;
/// A complex matrix (a covariance W).
pub type CMat = DMatrix<Complex64>;

/// Horizontal distance ‖q − d‖.
pub fn horizontal_distance(q: [f64; 2], d: [f64; 2]) -> f64 {
    ((q[0] - d[0]).powi(2) + (q[1] - d[1]).powi(2)).sqrt()
}

/// Σ_k w_k w_kᴴ (+ the dedicated sensing beam's outer product).
pub fn covariance(beams: &[CVec], sensing_beam: Option<&CVec>) -> CMat {
    let m = beams
        .first()
        .map(|b| b.len())
        .or(sensing_beam.map(|b| b.len()))
        .unwrap_or(0);
    let mut r = CMat::zeros(m, m);
    for w in beams.iter().chain(sensing_beam) {
        r += w * w.adjoint();
    }
    r
}

/// Σ_k ‖w_k‖² (+ ‖sensing beam‖²): the slot's transmit power (C1).
pub fn transmit_power(beams: &[CVec], sensing_beam: Option<&CVec>) -> f64 {
    beams
        .iter()
        .chain(sensing_beam)
        .map(|w| w.norm_squared())
        .sum()
}
