//! The options of P2: the SCA loop's limits and how each round is solved.

use crate::optimize::conic::SolveSettings;

/// Options of the inner SCA loop of P2.
#[derive(Debug, Clone)]
pub struct P2Options {
    /// Penalty factor τ of the linearised binary constraint C11b (W per unit
    /// of α); default 2·P_max/N, more than any one slot's share of the
    /// objective, so a fractional α never pays.
    pub tau: Option<f64>,
    /// Largest number of SCA rounds.
    pub max_rounds: usize,
    /// Stop when the objective (transmit plus the fixed trajectory's
    /// propulsion) changes by less than this, relative.
    pub rel_tol: f64,
    /// Every user's rate target is multiplied by this (1 = the scenario's);
    /// the alternating optimisation asks for more so that P4 has room.
    pub rate_scale: f64,
    /// Also stop when a round changes the objective by less than this (W);
    /// the alternating optimisation sets it from its own tolerance.
    pub min_gain_w: f64,
    /// How each SCA round is solved (see [`P2Method`]).
    pub method: P2Method,
    /// When the slot decomposition prices with Clarabel (see
    /// [`ExactPricing`]).
    pub exact_pricing: ExactPricing,
    /// Clarabel's settings for every conic solve.
    pub settings: SolveSettings,
}

/// How one SCA round of P2 is solved.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum P2Method {
    /// [`P2Method::Slots`] when N·K exceeds [`SLOTS_ABOVE`], else joint.
    #[default]
    Auto,
    /// One SDP over all slots.
    Joint,
    /// Decomposition over the slots ([`crate::optimize::p2::slots`]).
    Slots,
}

/// N·K above which [`P2Method::Auto`] decomposes (measured: the joint SDP
/// takes ~2 s a round at N·K = 110 (paper-fig3) and does not finish a round
/// in 25 min at N·K = 1200 (scale-n300)).
pub const SLOTS_ABOVE: usize = 400;

impl P2Method {
    /// Whether a P2 with `n` slots and `k` users is decomposed.
    pub fn decomposes(self, n: usize, k: usize) -> bool {
        match self {
            P2Method::Auto => n * k > SLOTS_ABOVE,
            P2Method::Joint => false,
            P2Method::Slots => true,
        }
    }
}

/// When the decomposition prices the communication slots with Clarabel
/// (one small SDP per slot: scale-n600 ~7.5 s a pass on two cores, against
/// ~50 ms for a cheap pass).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ExactPricing {
    /// Whenever the cheap columns stop gaining and the cheap bound still
    /// leaves more than the tolerance: the round ends with a proven gap.
    #[default]
    UntilProven,
    /// Only while the master still leans on the rate slack, and then once
    /// the cheap columns stall or the shortfall did not halve since the
    /// previous master; with the rates met, the round ends as soon as the
    /// cheap columns gain less than a hundredth of the tolerance per
    /// iteration, with the cheap bound's gap (valid, looser). For P2
    /// inside the planners, where the round is one step of a local SCA
    /// and the plan's own lower bound is computed apart.
    ForRatesOnly,
}

impl Default for P2Options {
    fn default() -> Self {
        P2Options {
            tau: None,
            max_rounds: 30,
            rel_tol: 1e-6,
            min_gain_w: 0.0,
            rate_scale: 1.0,
            method: P2Method::Auto,
            exact_pricing: ExactPricing::default(),
            settings: SolveSettings::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_decomposes_above_the_threshold() {
        // paper-fig3: N·K = 55·2 = 110 ≤ 400, joint; scale-n300: 300·4 = 1200 > 400.
        assert!(!P2Method::Auto.decomposes(55, 2));
        assert!(P2Method::Auto.decomposes(300, 4));
        assert!(P2Method::Slots.decomposes(1, 1));
        assert!(!P2Method::Joint.decomposes(300, 4));
    }
}
