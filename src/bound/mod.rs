//! A certified lower bound on the average power (the objective of P1) that
//! ANY feasible plan of a scenario must spend (issue 9). It uses only the
//! scenario and the models, so it sits upstream of the optimiser; the proof
//! of every ingredient is in the README ("Lower bound: proof").
//!
//! Ingredients (all valid for every plan that the evaluator accepts, i.e. with
//! the evaluator's 1e-6 relative tolerance on every constraint, see [`SLACK`]):
//!
//! - (a) sensing ([`sensing`]): each target e needs n_e ≥ ⌈SNR_e^th / s_e⌉ hover slots (C4),
//!   s_e the best per-slot SNR that C3 and C1 allow (straight above the
//!   target, C7), each flown at P(0) (C10) and transmitting Tr(R) ≥ (1 − tol)·P_d (C3);
//! - (b) path ([`tour`]): the UAV flies at least the shortest path start → the hover
//!   discs of all targets (any order) → end (C7, C8);
//! - (c) Jensen (`hull`): the flying slots cost at least the convex minorant of P(V) on
//!   [0, v_max] (C10) at their average speed;
//! - (d) ramps (`ramps`): a speed profile changes by at most a_max·δt per slot (C9) and
//!   is at rest at every hover and at the start / end, so every leg between
//!   two rest points pays its ramp slots (a Lagrangian bound over λ ≥ 0 on the
//!   distance, exact over the slot allocation);
//! - (e) rates ([`rates`]): C2 with interference dropped and Jensen / water-filling over the
//!   best channel gain each slot's reachable positions can give.
//!
//! [`quick_infeasibility`] ([`quick`]) tries the cheap proofs that no plan
//! exists (E > N, Σ n_e > N, a path out of reach) before anything costly.

mod hull;
pub mod quick;
mod ramps;
pub mod rates;
mod reach;
mod relax;
pub mod sensing;
pub mod tour;

use std::fmt;

pub use quick::quick_infeasibility;
pub use rates::water_filling_power;
pub use relax::{HOVER_SPEED_SLACK, SLACK};
pub use sensing::best_slot_snr;
pub use tour::{min_tour_length, PathMethod};

use crate::model::power::{blade_and_parasite_power, induced_power};
use crate::scenario::Scenario;

/// The final value is lowered by this relative amount against floating-point
/// rounding in the sums.
const ROUNDING_GUARD: f64 = 1e-9;

/// The bound and its ingredients. Powers ending in `_w` are averages over the
/// N slots, i.e. on the scale of the plan's `average_power_w`.
#[derive(Debug, Clone, PartialEq)]
pub struct LowerBound {
    /// The certified lower bound on `average_power_w`.
    pub lower_bound_w: f64,
    /// Propulsion part: hover slots + the flying slots (max of (c) and (d)).
    pub propulsion_w: f64,
    /// Transmit part: max of the sensing and the rate bounds.
    pub transmit_w: f64,
    /// (a) n_e per target.
    pub hover_slots: Vec<usize>,
    /// (a) the hover slots' propulsion, Σ n_e · P(0) / N.
    pub hover_w: f64,
    /// (b) lower bound on the distance flown, m.
    pub min_path_m: f64,
    /// (b) how the path was bounded.
    pub path_method: PathMethod,
    /// N − Σ n_e.
    pub flying_slots: usize,
    /// Legs between rest points that (d) accounts for.
    pub legs: usize,
    /// (c) the flying slots' propulsion by Jensen on the convex minorant.
    pub jensen_w: f64,
    /// (d) the flying slots' propulsion with the ramps.
    pub ramps_w: f64,
    /// (a) the sensing slots' transmit power.
    pub sensing_transmit_w: f64,
    /// (e) the users' rate requirements.
    pub rate_transmit_w: f64,
    /// Set when the bound's own relaxation has no solution: then no plan is
    /// feasible and the value is only the part that could be computed.
    pub infeasible: Option<String>,
}

impl fmt::Display for LowerBound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "lower bound {:.4} W = propulsion {:.4} W (hover {:.4} W for {:?} slots; {} flying slots over ≥ {:.2} m in {} legs: \
             Jensen {:.4} W, ramps {:.4} W) + transmit {:.5} W (sensing {:.5} W, rates {:.3e} W)",
            self.lower_bound_w,
            self.propulsion_w,
            self.hover_w,
            self.hover_slots,
            self.flying_slots,
            self.min_path_m,
            self.legs,
            self.jensen_w,
            self.ramps_w,
            self.transmit_w,
            self.sensing_transmit_w,
            self.rate_transmit_w
        )?;
        if let Some(r) = &self.infeasible {
            write!(f, "; no plan can be feasible: {r}")?;
        }
        Ok(())
    }
}

/// The certified lower bound of `sc` (see the module docs and the README).
pub fn lower_bound(sc: &Scenario) -> LowerBound {
    let rel = relax::relaxed(sc);
    let n = sc.n_slots();
    let nf = n as f64;
    let dt = sc.dt();
    let rotor = &sc.uav.rotor;

    // (a) hover slots and the sensing slots' transmit power.
    let sensing = sensing::sensing_part(sc, &rel);
    let mut infeasible = sensing.infeasible;
    let hover_slots = sensing.hover_slots;
    let n_hover: usize = hover_slots.iter().sum();
    if infeasible.is_empty() && n_hover > n {
        infeasible.push(format!("the targets need {n_hover} sensing slots, N = {n}"));
    }
    if infeasible.is_empty() {
        infeasible.extend(reach::unreachable_targets(sc, &rel, &hover_slots));
    }
    let n_hover_c = n_hover.min(n);
    let flying = n - n_hover_c;
    // A hover slot flies at ≤ ε_v: P ≥ (blade + parasite)(0) + induced(ε_v).
    let p_hover = blade_and_parasite_power(rotor, 0.0) + induced_power(rotor, rel.eps_v);

    // (b) the path through the hover discs of the targets that must be sensed.
    let discs: Vec<tour::Disc> = sc
        .targets
        .iter()
        .zip(&hover_slots)
        .filter(|(_, &ne)| ne > 0)
        .map(|(t, _)| (t.position, relax::up(t.hover_radius_m)))
        .collect();
    let (path, path_method) = min_tour_length(sc.mission.start, sc.mission.end, &discs);
    let path = (path - rel.eps_dist).max(0.0);

    // (c) Jensen, (d) the legs between rest points with their ramps.
    // The path's reasons follow from the ones above when there are any
    // (no slot left to fly once the sensing slots fill N): stated only alone.
    let mut path_reasons = Vec::new();
    let jensen = hull::jensen_bound(rotor, &rel, path, flying, dt, &mut path_reasons);
    let legs = ramps::rest_legs(sc, &rel, &discs);
    let ramp_total = ramps::ramp_bound(rotor, &rel, &legs, (path, flying, dt), &mut path_reasons);
    if infeasible.is_empty() {
        infeasible.extend(path_reasons);
    }
    let flying_w = jensen.max(ramp_total);

    // (e) the users' rates.
    infeasible.extend(rates::unreachable_rates(sc, &rel));
    let mut rate_tx = rates::rate_transmit_total(sc, &rel);
    if rate_tx > nf * rel.p_max {
        infeasible.push("the users' rates need more than P_max in every slot (C1, C2)".into());
        rate_tx = nf * rel.p_max;
    }
    let sensing_tx = sensing.transmit_w;
    let transmit = sensing_tx.max(rate_tx);
    let propulsion = n_hover_c as f64 * p_hover + flying_w;
    let guard = 1.0 - ROUNDING_GUARD;
    LowerBound {
        lower_bound_w: (propulsion + transmit) / nf * guard,
        propulsion_w: propulsion / nf,
        transmit_w: transmit / nf,
        hover_slots,
        hover_w: n_hover_c as f64 * p_hover / nf,
        min_path_m: path,
        path_method,
        flying_slots: flying,
        legs: legs.len(),
        jensen_w: jensen / nf,
        ramps_w: ramp_total / nf,
        sensing_transmit_w: sensing_tx / nf,
        rate_transmit_w: rate_tx / nf,
        infeasible: if infeasible.is_empty() {
            None
        } else {
            Some(infeasible.join("; "))
        },
    }
}

/// (average − bound) / bound: how far a plan's average power is above the
/// bound, as a fraction (0.01 = 1 % above).
pub fn gap_to_bound(average_power_w: f64, lower_bound_w: f64) -> f64 {
    (average_power_w - lower_bound_w) / lower_bound_w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn best_slot_snr_and_hover_slots_on_fig3() {
        // Straight above, R = (1 + tol)·R_d: SNR = 1.1 × 4.66274 (the R_d value of
        // model::sensing's test: ϑβ₀²·P_d·M/(16π H⁴ σ_e²) = 6e-6/1.28680e-6) = 5.12902.
        let sc = fig3();
        let s = best_slot_snr(&sc, 0);
        assert!((s - 1.1 * 4.66274).abs() < 1e-4, "{s}");
        // 0 dB = 1 ≤ 5.129: one slot each.
        assert_eq!(lower_bound(&sc).hover_slots, vec![1, 1]);
        // 10 dB = 10: ⌈10/5.129⌉ = 2; 7.1 dB = 5.1286 < 5.12902: still 1; 7.11 dB = 5.140: 2.
        let mut sc2 = sc.clone();
        for (db, want) in [(10.0, 2), (7.1, 1), (7.11, 2)] {
            sc2.targets[0].snr_min_db = db;
            assert_eq!(lower_bound(&sc2).hover_slots[0], want, "{db} dB");
        }
    }

    #[test]
    fn sensing_transmit_floor_is_one_minus_tol_times_pd() {
        // Tr R ≥ P_d − tol·P_d = 0.9 W in each of the 2 sensing slots: 1.8 W / 55 slots.
        let b = lower_bound(&fig3());
        assert!(
            (b.sensing_transmit_w - 1.8 / 55.0).abs() < 1e-8,
            "{}",
            b.sensing_transmit_w
        );
        // 6.902 dB = 4.9 still fits one slot (≤ 5.129), but needs Tr R ≥ 4.9/4.66274 =
        // 1.05088 W > 0.9 W there: (1.05088 + 0.9)/55.
        let mut sc = fig3();
        sc.targets[0].snr_min_db = 10.0 * 4.9f64.log10();
        let b = lower_bound(&sc);
        assert_eq!(b.hover_slots, vec![1, 1]);
        let want = (4.9 / 4.66274 + 0.9) / 55.0;
        assert!(
            (b.sensing_transmit_w - want).abs() < 2e-7,
            "{}",
            b.sensing_transmit_w
        );
        // 30 dB = 1000 needs ⌈1000/5.129⌉ = 195 slots > max_sensing_slots = 5.
        let mut sc = fig3();
        sc.targets[0].snr_min_db = 30.0;
        let b = lower_bound(&sc);
        assert!(
            b.infeasible.as_deref().is_some_and(|r| r.contains("t1")),
            "{b}"
        );
    }

    #[test]
    fn water_filling_hand_values() {
        // Equal gains: N(2^R − 1)/g = 3·(2 − 1)/4 = 0.75 for R = 1 bit per slot.
        assert!((water_filling_power(&[4.0; 3], 3.0) - 0.75).abs() < 1e-12);
        // Gains 1 and 1/4, 1 bit: μ = 2 fills only the first: p = 2 − 1 = 1.
        assert!((water_filling_power(&[0.25, 1.0], 1.0) - 1.0).abs() < 1e-12);
        // 4 bits: μ = 8, p = (8 − 1) + (8 − 4) = 11; log2 8 + log2 2 = 4.
        assert!((water_filling_power(&[1.0, 0.25], 4.0) - 11.0).abs() < 1e-9);
        assert_eq!(water_filling_power(&[1.0], 0.0), 0.0);
        assert!(water_filling_power(&[0.0], 1.0).is_infinite());
    }

    #[test]
    fn rate_transmit_is_the_closed_form_when_the_user_is_always_reachable() {
        // Start = end = the user's position: every slot can be straight above it,
        // ‖h‖²/σ² = β₀²M/(H²σ²) = 1e-6·6/(1600·1e-14) = 3.75e5 per W.
        // Per user (2^R − 1)/g = 1/3.75e5 W per slot, 2 users: 5.3333e-6 W.
        let mut sc = fig3();
        sc.targets.clear();
        sc.mission.start = [150.0, 220.0];
        sc.mission.end = [150.0, 220.0];
        sc.users[1].position = [150.0, 220.0];
        let b = lower_bound(&sc);
        // (R relaxed by the evaluator's tolerance to 1/(1 + 1e-6).)
        let want = 2.0 * (2f64.powf(1.0 / (1.0 + SLACK)) - 1.0) / 3.75e5;
        assert!(
            (b.rate_transmit_w - want).abs() < 1e-12,
            "{}",
            b.rate_transmit_w
        );
        // On fig3 the first and last slots are far from the users: more than that.
        assert!(lower_bound(&fig3()).rate_transmit_w > 2.0 / 3.75e5);
    }

    #[test]
    fn tour_on_fig3_between_turn_bound_and_centre_path() {
        // Centre path 141.421 + 200 + 141.421 = 482.843 m; the two 45° turns
        // save at most 5·2 sin(22.5°) = 3.827 m each: ≥ 475.19 m.
        let sc = fig3();
        let discs: Vec<_> = sc.targets.iter().map(|t| (t.position, 5.0)).collect();
        let (l, _) = min_tour_length(sc.mission.start, sc.mission.end, &discs);
        assert!(l > 475.19 && l < 482.843, "{l}");
    }

    #[test]
    fn fig3_breakdown_hand_values() {
        let b = lower_bound(&fig3());
        assert!(b.infeasible.is_none(), "{b}");
        // (a) hover: 2 × 168.6 W / 55.
        assert!(
            (b.hover_w - 2.0 * 168.6 / 55.0).abs() < 1e-9,
            "{}",
            b.hover_w
        );
        assert_eq!(b.flying_slots, 53);
        assert_eq!(b.legs, 3);
        // (c) time is loose (475 m / 53 slots = 8.97 m/s < v*): 53·P(v*)/55 = 121.5518 W,
        // less the minorant's grid error.
        assert!(
            b.jensen_w <= 121.5518 && b.jensen_w > 121.545,
            "{}",
            b.jensen_w
        );
        // (d) three rest-to-rest legs, each with two slots capped at 5 m/s and two at
        // 10 m/s: 53·P(v*) + 3·2·(P(5) + P(10) − 2P(v*)) = 6685.349 + 105.72 W → 123.4740 W / slot.
        assert!(
            b.ramps_w <= 123.4741 && b.ramps_w > 123.468,
            "{}",
            b.ramps_w
        );
        assert!((b.propulsion_w - (b.hover_w + b.ramps_w)).abs() < 1e-9);
        // Total: 6.1309 + 123.4728 + 0.0327 = 129.636 W.
        assert!((b.lower_bound_w - 129.636).abs() < 0.002, "{b}");
    }

    #[test]
    fn too_short_a_mission_is_proven_infeasible() {
        // 400 m of legs in 20 s cannot be flown at 15 m/s.
        let mut sc = fig3();
        sc.mission.duration_s = 20.0;
        let b = lower_bound(&sc);
        assert!(b.infeasible.is_some(), "{b}");
        assert!(b.lower_bound_w.is_finite());
    }

    #[test]
    fn gap_is_a_fraction_of_the_bound() {
        // (101 − 100)/100 = 0.01.
        assert!((gap_to_bound(101.0, 100.0) - 0.01).abs() < 1e-15);
    }
}
