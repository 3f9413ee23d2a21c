//! Propulsion power of a rotary-wing UAV (Zeng, Xu and Zhang, 2019), the
//! model of the paper's Section II-C with its printed typo corrected
//! (paper-errata item 1):
//!
//! P(V) = P_o (1 + 3V²/U_tip²) + P_i (√(1 + V⁴/(4v₀⁴)) − V²/(2v₀²))^½ + ½ r₀ ρ s A_r V³,
//! U_tip = Ω r; hovering costs P(0) = P_o + P_i.

use crate::scenario::Rotor;

/// P(V) in W for horizontal speed V in m/s.
pub fn propulsion_power(rotor: &Rotor, speed: f64) -> f64 {
    blade_and_parasite_power(rotor, speed) + induced_power(rotor, speed)
}

/// The part of P(V) that rises with speed: blade profile power
/// P_o (1 + 3V²/U_tip²) plus parasite power ½ r₀ ρ s A_r V³ (increasing in V ≥ 0).
pub fn blade_and_parasite_power(rotor: &Rotor, speed: f64) -> f64 {
    let v = speed.abs();
    let u_tip = rotor.blade_angular_velocity_rps * rotor.rotor_radius_m;
    let blade = rotor.blade_profile_power_w * (1.0 + 3.0 * v * v / (u_tip * u_tip));
    let parasite = 0.5
        * rotor.fuselage_drag_ratio
        * rotor.air_density_kgpm3
        * rotor.rotor_solidity
        * rotor.rotor_disc_area_m2
        * v
        * v
        * v;
    blade + parasite
}

/// The part of P(V) that falls with speed: induced power P_i·y(V) (decreasing in V ≥ 0).
pub fn induced_power(rotor: &Rotor, speed: f64) -> f64 {
    rotor.induced_power_w * induced_factor(speed.abs(), rotor.mean_induced_velocity_mps)
}

/// y(V) = (√(1 + V⁴/(4v₀⁴)) − V²/(2v₀²))^½: the induced-power factor, which is
/// the y of Section III-B (1/y² = y² + V²/v₀², C17). Written as
/// 1/√(√(1 + x²) + x) with x = V²/(2v₀²), which is the same number without
/// the cancellation at high speed.
pub fn induced_factor(speed: f64, v0: f64) -> f64 {
    let x = speed * speed / (2.0 * v0 * v0);
    1.0 / ((1.0 + x * x).sqrt() + x).sqrt()
}

/// P(0) = P_o + P_i, the hover power.
pub fn hover_power(rotor: &Rotor) -> f64 {
    propulsion_power(rotor, 0.0)
}

/// The speed in [0, v_max] that minimises P (golden-section search; P is
/// unimodal on [0, ∞) for every physical parameter set) and P there.
pub fn min_power_speed(rotor: &Rotor, v_max: f64) -> (f64, f64) {
    let (mut a, mut b) = (0.0, v_max);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if propulsion_power(rotor, c) <= propulsion_power(rotor, d) {
            b = d;
        } else {
            a = c;
        }
    }
    let v = 0.5 * (a + b);
    (v, propulsion_power(rotor, v))
}

#[cfg(test)]
pub(crate) fn paper_rotor() -> Rotor {
    Rotor {
        blade_profile_power_w: 80.0,
        induced_power_w: 88.6,
        blade_angular_velocity_rps: 300.0,
        rotor_radius_m: 0.4,
        mean_induced_velocity_mps: 4.03,
        fuselage_drag_ratio: 0.6,
        air_density_kgpm3: 1.225,
        rotor_solidity: 0.05,
        rotor_disc_area_m2: 0.503,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_power_is_po_plus_pi() {
        // P(0) = 80 + 88.6 = 168.6 W.
        assert!((propulsion_power(&paper_rotor(), 0.0) - 168.6).abs() < 1e-12);
    }

    #[test]
    fn power_at_15_mps() {
        // U_tip = 120: blade = 80(1 + 3·225/14400) = 83.75;
        // x = 225/(2·16.2409) = 6.92695, y = 1/√(√(1+x²)+x) = 0.26735 → induced 23.687;
        // parasite = 0.5·0.6·1.225·0.05·0.503·3375 = 31.196. Sum 138.69 W.
        let p = propulsion_power(&paper_rotor(), 15.0);
        assert!((p - 138.69).abs() < 0.005, "{p}");
    }

    #[test]
    fn minimum_on_0_15_is_126_14_at_10_21() {
        let (v, p) = min_power_speed(&paper_rotor(), 15.0);
        assert!((v - 10.21).abs() < 0.005, "{v}");
        assert!((p - 126.14).abs() < 0.005, "{p}");
    }

    #[test]
    fn induced_factor_satisfies_c17_identity() {
        // 1/y² = y² + V²/v₀² (Section III-B), e.g. V = 7, v₀ = 4.03.
        let y = induced_factor(7.0, 4.03);
        assert!((1.0 / (y * y) - (y * y + 49.0 / (4.03 * 4.03))).abs() < 1e-12);
    }
}
