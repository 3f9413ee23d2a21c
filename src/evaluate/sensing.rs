//! The sensing side: C11 (the indicator names a target), C3 (beampattern),
//! C7 (hover radius), C4 (accumulated SNR Γ_e), C6 (sensing slots per
//! target) and C5 (one target per slot, on the plan's stated schedule).

use std::collections::HashMap;

use super::beams::SlotBeams;
use super::tolerance::within;
use super::violation::{Constraint, Violation};
use crate::model::sensing::{desired_covariance, frobenius, sensing_snr};
use crate::model::{covariance, horizontal_distance, CMat};
use crate::plan::Plan;
use crate::scenario::{lin_to_db, Scenario};

/// What the sensing slots add up to.
pub(crate) struct Sensed {
    /// Γ_e per target, linear.
    pub snr: Vec<f64>,
    /// The slots (1-based) sensing each target.
    pub slots: Vec<Vec<usize>>,
}

/// C11, C3 and C7 in every sensing slot, accumulating Γ_e (C4).
fn sense_slots(
    plan: &Plan,
    sc: &Scenario,
    beams: &[SlotBeams],
    out: &mut Vec<Violation>,
) -> Sensed {
    let m = sc.m();
    let r_d = desired_covariance(m, sc.uav.antenna_spacing_wavelengths, sc.p_d_w());
    let c3_bound = sc.sensing.beampattern_tolerance * sc.p_d_w();
    let mut snr = vec![0.0; sc.e()];
    let mut slots = vec![Vec::new(); sc.e()];
    let mut push = |c: Constraint, msg: String| out.push(Violation::new(c, msg));
    for (s, (b, sb)) in plan.slots.iter().zip(beams) {
        let Some(name) = &s.sensing_target else {
            continue;
        };
        let Some(e) = sc.target_index(name) else {
            push(
                Constraint::SensingIndicator,
                format!(
                    "slot {}: sensing_target \"{name}\" is not a target of the scenario",
                    s.n
                ),
            );
            continue;
        };
        let t = &sc.targets[e];
        slots[e].push(s.n);
        let r: CMat = covariance(b, sb.as_ref());
        let dev = frobenius(&(&r - &r_d));
        if !within(dev, c3_bound) {
            push(
                Constraint::Beampattern,
                format!(
                    "slot {} target {name}: ‖ΣW − R_d‖_F = {dev:.6} W > {c3_bound:.6} W",
                    s.n
                ),
            );
        }
        let dist = horizontal_distance(s.position, t.position);
        if !within(dist, t.hover_radius_m) {
            push(
                Constraint::HoverRadius,
                format!(
                    "slot {} target {name}: {dist:.3} m from the target > hover radius {} m",
                    s.n, t.hover_radius_m
                ),
            );
        }
        snr[e] += sensing_snr(
            s.position,
            t.position,
            sc.altitude(),
            m,
            sc.uav.antenna_spacing_wavelengths,
            t.rcs_m2,
            sc.beta0(),
            sc.sensing_noise_w(),
            &r,
        );
    }
    Sensed { snr, slots }
}

/// C4 and C6 per target.
fn check_targets(sc: &Scenario, sensed: &Sensed, out: &mut Vec<Violation>) {
    for (e, t) in sc.targets.iter().enumerate() {
        let th = sc.snr_threshold(e);
        let snr = sensed.snr[e];
        if !within(th, snr) {
            let got = if snr > 0.0 {
                format!("{:.4} dB", lin_to_db(snr))
            } else {
                "none (never sensed)".into()
            };
            out.push(Violation::new(
                Constraint::SensingSnr { target: e },
                format!("target {}: SNR {got} < {} dB", t.name, t.snr_min_db),
            ));
        }
        let count = sensed.slots[e].len();
        if count as i64 > t.max_sensing_slots {
            out.push(Violation::new(
                Constraint::SensingSlots { target: e },
                format!(
                    "target {}: {count} sensing slots > max_sensing_slots {}",
                    t.name, t.max_sensing_slots
                ),
            ));
        }
    }
}

/// C5 on the plan's stated schedule: a slot claimed by two targets.
fn check_schedule(plan: &Plan, out: &mut Vec<Violation>) {
    let mut claimed = HashMap::new();
    for ts in &plan.targets {
        for &n in &ts.sensing_slots {
            if let Some(other) = claimed.insert(n, ts.name.clone()) {
                if other != ts.name {
                    out.push(Violation::new(
                        Constraint::OneTargetPerSlot,
                        format!("slot {n} is listed as sensing both {other} and {}", ts.name),
                    ));
                }
            }
        }
    }
}

/// Every sensing constraint (C3–C7, C11); returns Γ_e and the sensing slots.
pub(crate) fn check_sensing(
    plan: &Plan,
    sc: &Scenario,
    beams: &[SlotBeams],
    out: &mut Vec<Violation>,
) -> Sensed {
    let sensed = sense_slots(plan, sc, beams, out);
    check_targets(sc, &sensed, out);
    check_schedule(plan, out);
    sensed
}
