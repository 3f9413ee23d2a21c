//! [`Figures`]: what the evaluator recomputes from a plan's slots.

use super::tolerance::SNR_DB_FLOOR;
use crate::scenario::lin_to_db;

/// Figures recomputed from the slots.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// The objective of P1: (1/N) Σ_n [Σ_k ‖w_k\[n\]‖² + P(|v\[n\]|)], W.
    pub average_power_w: f64,
    /// (1/N) Σ_n P(|v\[n\]|), W.
    pub propulsion_power_w: f64,
    /// (1/N) Σ_n Σ_k ‖w_k\[n\]‖², W.
    pub transmit_power_w: f64,
    /// average_power_w × T, J.
    pub energy_j: f64,
    /// Σ_k ‖w_k\[n\]‖² per slot.
    pub slot_transmit_w: Vec<f64>,
    /// P(|v\[n\]|) per slot.
    pub slot_propulsion_w: Vec<f64>,
    /// Average rate per user (C2).
    pub rates_bps_hz: Vec<f64>,
    /// Γ_e per target, linear (C4).
    pub snr: Vec<f64>,
    /// Sensing slots per target (1-based).
    pub sensing_slots: Vec<Vec<usize>>,
    /// The scenario's certified lower bound on average power (`crate::bound`).
    pub lower_bound_w: f64,
    /// (average_power_w − lower_bound_w) / lower_bound_w.
    pub gap_to_bound: f64,
}

impl Figures {
    /// Γ_e in dB, floored at [`SNR_DB_FLOOR`].
    pub fn snr_db(&self, e: usize) -> f64 {
        if self.snr[e] > 0.0 {
            lin_to_db(self.snr[e]).max(SNR_DB_FLOOR)
        } else {
            SNR_DB_FLOOR
        }
    }
}
