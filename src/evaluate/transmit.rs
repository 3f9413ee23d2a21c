//! The communication side: C1 (transmit power per slot, with the slots'
//! power figures) and C2 (the users' average rates).

use super::beams::SlotBeams;
use super::tolerance::within;
use super::violation::{Constraint, Violation};
use crate::model::channel::{rate, sinr, user_channel};
use crate::model::power::propulsion_power;
use crate::model::transmit_power;
use crate::plan::Plan;
use crate::scenario::Scenario;

/// Per-slot power: Σ_k ‖w_k[n]‖² (transmit) and P(|v[n]|) (propulsion).
pub(crate) struct SlotPowers {
    /// Σ_k ‖w_k[n]‖² (+ the sensing beam) per slot, W.
    pub transmit_w: Vec<f64>,
    /// P(|v[n]|) per slot, W.
    pub propulsion_w: Vec<f64>,
}

/// C1 in every slot, and the slots' transmit and propulsion power.
pub(crate) fn check_power(
    plan: &Plan,
    sc: &Scenario,
    beams: &[SlotBeams],
    out: &mut Vec<Violation>,
) -> SlotPowers {
    let p_max = sc.p_max_w();
    let n_slots = plan.slots.len();
    let mut transmit_w = Vec::with_capacity(n_slots);
    let mut propulsion_w = Vec::with_capacity(n_slots);
    for (s, (b, sb)) in plan.slots.iter().zip(beams) {
        let p = transmit_power(b, sb.as_ref());
        if !within(p, p_max) {
            out.push(Violation::new(
                Constraint::TransmitPower,
                format!("slot {}: transmit power {p:.6} W > P_max {p_max} W", s.n),
            ));
        }
        transmit_w.push(p);
        let speed = nalgebra::Vector2::from(s.velocity).norm();
        propulsion_w.push(propulsion_power(&sc.uav.rotor, speed));
    }
    SlotPowers {
        transmit_w,
        propulsion_w,
    }
}

/// C2: every user's average rate (1/N) Σ_n log2(1 + SINR_k[n]) against its
/// minimum; returns the rates.
pub(crate) fn check_rates(
    plan: &Plan,
    sc: &Scenario,
    beams: &[SlotBeams],
    out: &mut Vec<Violation>,
) -> Vec<f64> {
    let (k, m) = (sc.k(), sc.m());
    let noise = sc.user_noise_w();
    let mut rates = vec![0.0; k];
    for (s, (b, sb)) in plan.slots.iter().zip(beams) {
        for (ki, u) in sc.users.iter().enumerate() {
            let hk = user_channel(
                s.position,
                u.position,
                sc.altitude(),
                m,
                sc.uav.antenna_spacing_wavelengths,
                sc.beta0(),
            );
            rates[ki] += rate(sinr(&hk, b, ki, sb.as_ref(), noise));
        }
    }
    for (ki, u) in sc.users.iter().enumerate() {
        rates[ki] /= plan.slots.len() as f64;
        if !within(u.min_rate_bps_hz, rates[ki]) {
            out.push(Violation::new(
                Constraint::Rate { user: ki },
                format!(
                    "user {}: average rate {:.6} bps/Hz < {} bps/Hz",
                    u.name, rates[ki], u.min_rate_bps_hz
                ),
            ));
        }
    }
    rates
}
