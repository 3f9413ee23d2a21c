//! Sensing model (Section II-B): the per-slot echo SNR, the accumulated SNR
//! Γ_e of C4, and the desired covariance R_d of C3.

use num_complex::Complex64;

use super::channel::{steering_vector, steering_vector_cos};
use super::{horizontal_distance, CMat};

/// The constant c_e(q) of one sensing slot, so that the slot's SNR is
/// c_e · aᴴ R a with R = Σ_k w_k w_kᴴ:
/// c_e = ϑ_e β₀² / (16 π Ψ⁴ σ_e²), Ψ = √(‖q − d_e‖² + H²) (eq. (1), Γ_e).
pub fn snr_scale(
    q: [f64; 2],
    d_e: [f64; 2],
    altitude: f64,
    rcs: f64,
    beta0: f64,
    noise_w: f64,
) -> f64 {
    let r = horizontal_distance(q, d_e);
    let psi2 = r * r + altitude * altitude;
    rcs * beta0 * beta0 / (16.0 * std::f64::consts::PI * psi2 * psi2 * noise_w)
}

/// The SNR one sensing slot contributes to Γ_e: ϑ β₀² aᴴ R a / (16π Ψ⁴ σ_e²).
#[allow(clippy::too_many_arguments)]
pub fn sensing_snr(
    q: [f64; 2],
    d_e: [f64; 2],
    altitude: f64,
    m: usize,
    spacing: f64,
    rcs: f64,
    beta0: f64,
    noise_w: f64,
    covariance: &CMat,
) -> f64 {
    let a = steering_vector(q, d_e, altitude, m, spacing);
    let gain = a.dotc(&(covariance * &a)).re;
    snr_scale(q, d_e, altitude, rcs, beta0, noise_w) * gain
}

/// R_d = (P_d / M) a₀ a₀ᴴ with a₀ the steering vector straight down
/// (cos θ = 1), so Tr(R_d) = ‖R_d‖_F = P_d (C3's reference beampattern).
pub fn desired_covariance(m: usize, spacing: f64, p_d: f64) -> CMat {
    let a0 = steering_vector_cos(1.0, m, spacing);
    (&a0 * a0.adjoint()) * Complex64::new(p_d / m as f64, 0.0)
}

/// Frobenius norm of a complex matrix.
pub fn frobenius(x: &CMat) -> f64 {
    x.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn desired_covariance_trace_and_norm_equal_pd() {
        // R_d = (P_d/M) a₀a₀ᴴ, ‖a₀‖² = M: trace = P_d; rank one → ‖R_d‖_F = P_d.
        let r = desired_covariance(6, 0.5, 1.0);
        let tr: f64 = (0..6).map(|i| r[(i, i)].re).sum();
        assert!((tr - 1.0).abs() < 1e-12);
        assert!((frobenius(&r) - 1.0).abs() < 1e-12);
        // Half-wavelength nadir: a₀ = [+1, −1, ...], so R_d[0][1] = −1/6.
        assert!((r[(0, 1)].re + 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn sensing_snr_hover_above_target_hand_value() {
        // Hover exactly above the target, H = 40, M = 6, ϑ = 1, β₀ = 1e-3,
        // σ_e² = 1e-14 W, R = R_d with P_d = 1 W.
        // aᴴ R_d a = (P_d/M)|a₀ᴴa₀|² = (1/6)·36 = 6.
        // SNR = 1·1e-6·6 / (16π·40⁴·1e-14) = 6e-6 / (16π·2.56e6·1e-14)
        //     = 6e-6 / 1.28680e-6 = 4.66274 (6.686 dB).
        let r = desired_covariance(6, 0.5, 1.0);
        let snr = sensing_snr(
            [150.0, 150.0],
            [150.0, 150.0],
            40.0,
            6,
            0.5,
            1.0,
            1e-3,
            1e-14,
            &r,
        );
        let want = 6e-6 / (16.0 * std::f64::consts::PI * 2.56e6 * 1e-14);
        assert!((snr - want).abs() < 1e-9, "{snr} vs {want}");
        assert!((snr - 4.66274).abs() < 1e-4);
    }
}
