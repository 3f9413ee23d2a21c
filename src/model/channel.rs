//! Communication model (Section II-B): steering vector, LoS user channels,
//! SINR and average rate.

use num_complex::Complex64;

use super::{horizontal_distance, CVec};

/// cos θ(q, d) = H / √(‖q − d‖² + H²): the angle of departure from the array
/// axis (nadir-pointing), with the bracket of the paper's printed θ corrected
/// (paper-errata item 2).
pub fn cos_theta(q: [f64; 2], d: [f64; 2], altitude: f64) -> f64 {
    let r = horizontal_distance(q, d);
    altitude / (r * r + altitude * altitude).sqrt()
}

/// ULA steering vector a_m = exp(j 2π (d̂/λ) (m−1) cos θ), m = 1..M, for a given cos θ.
pub fn steering_vector_cos(cos_theta: f64, m: usize, spacing_wavelengths: f64) -> CVec {
    CVec::from_iterator(
        m,
        (0..m).map(|i| {
            Complex64::from_polar(
                1.0,
                2.0 * std::f64::consts::PI * spacing_wavelengths * i as f64 * cos_theta,
            )
        }),
    )
}

/// a(q, d): the steering vector from the UAV at q (altitude H) toward a ground point d.
pub fn steering_vector(q: [f64; 2], d: [f64; 2], altitude: f64, m: usize, spacing: f64) -> CVec {
    steering_vector_cos(cos_theta(q, d, altitude), m, spacing)
}

/// h_k = β₀ a(q, d_k) / √(‖q − d_k‖² + H²), the free-space LoS channel as the
/// paper prints it (so |h_kᴴ w|² scales with β₀²/dist²).
pub fn user_channel(
    q: [f64; 2],
    d_k: [f64; 2],
    altitude: f64,
    m: usize,
    spacing: f64,
    beta0: f64,
) -> CVec {
    let r = horizontal_distance(q, d_k);
    let dist = (r * r + altitude * altitude).sqrt();
    steering_vector(q, d_k, altitude, m, spacing) * Complex64::new(beta0 / dist, 0.0)
}

/// |hᴴ w|²
pub fn gain(h: &CVec, w: &CVec) -> f64 {
    h.dotc(w).norm_sqr()
}

/// γ_k = |h_kᴴ w_k|² / (Σ_{i≠k} |h_kᴴ w_i|² + |h_kᴴ w_s|² + σ_k²), eq. (sinr); a
/// dedicated sensing beam w_s (baseline 2) is interference at every user.
pub fn sinr(
    h_k: &CVec,
    beams: &[CVec],
    k: usize,
    sensing_beam: Option<&CVec>,
    noise_w: f64,
) -> f64 {
    let signal = gain(h_k, &beams[k]);
    let interference: f64 = beams
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != k)
        .map(|(_, w)| gain(h_k, w))
        .sum::<f64>()
        + sensing_beam.map(|w| gain(h_k, w)).unwrap_or(0.0);
    signal / (interference + noise_w)
}

/// Spectral efficiency log2(1 + γ) of one slot.
pub fn rate(sinr: f64) -> f64 {
    (1.0 + sinr).log2()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steering_vector_nadir_half_wavelength_alternates() {
        // cos θ = 1, d̂/λ = 1/2: a_m = exp(jπ(m−1)) = +1, −1, +1, ...
        let a = steering_vector_cos(1.0, 6, 0.5);
        for (i, v) in a.iter().enumerate() {
            let want = if i % 2 == 0 { 1.0 } else { -1.0 };
            assert!(
                (v.re - want).abs() < 1e-12 && v.im.abs() < 1e-12,
                "a[{i}] = {v}"
            );
        }
    }

    #[test]
    fn cos_theta_straight_down_and_at_45_degrees() {
        // Directly above: cos θ = 1. At horizontal distance H: cos θ = 1/√2.
        assert!((cos_theta([3.0, 4.0], [3.0, 4.0], 40.0) - 1.0).abs() < 1e-15);
        assert!((cos_theta([0.0, 0.0], [40.0, 0.0], 40.0) - 0.5f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn sinr_single_user_hand_value() {
        // UAV at (0,0), H = 40, user at (30,0): dist = 50 m, cos θ = 0.8.
        // β₀ = 1e-3, M = 2, w = [1, 0] (1 W on antenna 1): |hᴴw|² = (β₀/50)² = 4e-10.
        // σ² = 1e-13 W → γ = 4e-10 / 1e-13 = 4000.
        let h = user_channel([0.0, 0.0], [30.0, 0.0], 40.0, 2, 0.5, 1e-3);
        let w = CVec::from_vec(vec![Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0)]);
        let g = sinr(&h, &[w], 0, None, 1e-13);
        assert!((g - 4000.0).abs() < 1e-6, "{g}");
        assert!((rate(3.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn sinr_with_interference_hand_value() {
        // Same geometry, M = 2, cos θ = 0.8, a = [1, e^{j0.8π}].
        // w_1 = [1, 0]: |hᴴw_1|² = 4e-10. w_2 = [0, 1]: |hᴴw_2|² = 4e-10 as well.
        // γ_1 = 4e-10 / (4e-10 + 1e-13) = 0.99975006...
        let h = user_channel([0.0, 0.0], [30.0, 0.0], 40.0, 2, 0.5, 1e-3);
        let w1 = CVec::from_vec(vec![Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0)]);
        let w2 = CVec::from_vec(vec![Complex64::new(0.0, 0.0), Complex64::new(1.0, 0.0)]);
        let g = sinr(&h, &[w1, w2], 0, None, 1e-13);
        assert!((g - 4e-10 / (4e-10 + 1e-13)).abs() < 1e-12, "{g}");
    }
}
