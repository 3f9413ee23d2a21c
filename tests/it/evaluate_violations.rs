//! The evaluator against broken plans: the heuristic plan for paper-fig3 is
//! accepted; every copy of it with one defect must be rejected naming the
//! constraint that the defect breaks, with the numbers in the message.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use isac_planner::decision::{finish_plan, Decision};
use isac_planner::evaluate::{evaluate, Evaluation, Violation, REL_TOL, SNR_DB_FLOOR};
use isac_planner::model::power::propulsion_power;
use isac_planner::model::CVec;
use isac_planner::optimize::heuristic::{heuristic_decision, Via};
use isac_planner::plan::Plan;
use isac_planner::scenario::Scenario;
use num_complex::Complex64;

use crate::common::{fig3_path, run};

fn fig3() -> Scenario {
    Scenario::from_path(&fig3_path()).expect("paper-fig3 scenario")
}

/// The heuristic plan for `sc`, checked to be accepted as it is.
fn heuristic_plan(sc: &Scenario) -> Plan {
    let d = heuristic_decision(sc, Via::Targets).expect("heuristic decision");
    let (plan, ev) = finish_plan(sc, "heuristic", &d).expect("finish_plan");
    assert!(
        ev.accepted(),
        "heuristic plan: {:?} {:?}",
        ev.violations,
        ev.mismatches
    );
    plan
}

fn eval(plan: &Plan, sc: &Scenario) -> Evaluation {
    evaluate(plan, sc).expect("plan fits the scenario's shape")
}

/// The names of the violated constraints.
fn kinds(ev: &Evaluation) -> BTreeSet<String> {
    ev.violations
        .iter()
        .map(|v| v.constraint.to_string())
        .collect()
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// The violations of one constraint.
fn of<'a>(ev: &'a Evaluation, constraint: &str) -> Vec<&'a Violation> {
    ev.violations
        .iter()
        .filter(|v| v.constraint.name() == constraint)
        .collect()
}

/// Index (0-based) of the hover slot(s) of `target`.
fn hover_slots(plan: &Plan, target: &str) -> Vec<usize> {
    plan.slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.sensing_target.as_deref() == Some(target))
        .map(|(i, _)| i)
        .collect()
}

fn speed(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// Index of a cruise slot i: i−1, i, i+1, i+2 all non-sensing, at speed > 5 m/s.
fn cruise_slot(plan: &Plan) -> usize {
    (1..plan.slots.len() - 2)
        .find(|&i| {
            (i - 1..=i + 2).all(|j| {
                plan.slots[j].sensing_target.is_none() && speed(plan.slots[j].velocity) > 5.0
            })
        })
        .expect("a cruise stretch")
}

/// Unit vector of the slot's velocity.
fn dir(v: [f64; 2]) -> [f64; 2] {
    let s = speed(v);
    [v[0] / s, v[1] / s]
}

/// v[i] ← (q[i+1] − q[i]) / δt for every slot, from the positions (and the end).
fn velocities_from_positions(plan: &mut Plan) {
    let dt = plan.slot_s;
    let n = plan.slots.len();
    for i in 0..n {
        let next = if i + 1 < n {
            plan.slots[i + 1].position
        } else {
            plan.end
        };
        let q = plan.slots[i].position;
        plan.slots[i].velocity = [(next[0] - q[0]) / dt, (next[1] - q[1]) / dt];
    }
}

/// Multiplies every beamformer of slot `i` by `f` (power by f²).
fn scale_beams(plan: &mut Plan, i: usize, f: f64) {
    for b in &mut plan.slots[i].beamformers {
        for c in b.iter_mut() {
            c[0] *= f;
            c[1] *= f;
        }
    }
}

fn slot_power(plan: &Plan, i: usize) -> f64 {
    plan.slots[i]
        .beamformers
        .iter()
        .flatten()
        .map(|c| c[0] * c[0] + c[1] * c[1])
        .sum()
}

/// The plan's slots as a decision, so finish_plan can restate its figures.
fn decision_of(plan: &Plan, sc: &Scenario) -> Decision {
    let to_vec = |b: &Vec<[f64; 2]>| {
        CVec::from_iterator(b.len(), b.iter().map(|c| Complex64::new(c[0], c[1])))
    };
    Decision {
        positions: plan.slots.iter().map(|s| s.position).collect(),
        velocities: plan.slots.iter().map(|s| s.velocity).collect(),
        sensing: plan
            .slots
            .iter()
            .map(|s| {
                s.sensing_target
                    .as_ref()
                    .map(|t| sc.target_index(t).expect("known target"))
            })
            .collect(),
        beams: plan
            .slots
            .iter()
            .map(|s| s.beamformers.iter().map(to_vec).collect())
            .collect(),
        sensing_beams: plan
            .slots
            .iter()
            .map(|s| s.sensing_beamformer.as_ref().map(to_vec))
            .collect(),
    }
}

/// The first number after `after` in `msg`.
fn number_after(msg: &str, after: &str) -> f64 {
    let rest = &msg[msg
        .find(after)
        .unwrap_or_else(|| panic!("{after:?} in {msg:?}"))
        + after.len()..];
    let tok: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || "+-.e".contains(*c))
        .collect();
    tok.parse()
        .unwrap_or_else(|_| panic!("a number after {after:?} in {msg:?}"))
}

#[test]
fn heuristic_plan_is_accepted_with_hand_checked_figures() {
    let sc = fig3();
    let plan = heuristic_plan(&sc);
    let ev = eval(&plan, &sc);
    assert!(ev.feasible() && ev.accepted());
    assert!(ev.violations.is_empty() && ev.mismatches.is_empty());
    assert!(plan.feasible && plan.violations.is_empty());
    assert_eq!(plan.slots.len(), 55);

    // Average power = mean of P(|v[n]|) + mean of Σ‖w‖²; energy = that × T.
    let f = &ev.figures;
    let prop: f64 = plan
        .slots
        .iter()
        .map(|s| propulsion_power(&sc.uav.rotor, speed(s.velocity)))
        .sum::<f64>()
        / 55.0;
    let tx: f64 = (0..55).map(|i| slot_power(&plan, i)).sum::<f64>() / 55.0;
    assert!(
        (f.propulsion_power_w - prop).abs() < 1e-9,
        "{} vs {prop}",
        f.propulsion_power_w
    );
    assert!(
        (f.transmit_power_w - tx).abs() < 1e-12,
        "{} vs {tx}",
        f.transmit_power_w
    );
    assert!((f.average_power_w - prop - tx).abs() < 1e-9);
    assert!((f.energy_j - 55.0 * f.average_power_w).abs() < 1e-6);
    // Hovering costs P_o + P_i = 168.6 W (erratum 1).
    for i in hover_slots(&plan, "t1")
        .into_iter()
        .chain(hover_slots(&plan, "t2"))
    {
        assert!(
            (f.slot_propulsion_w[i] - 168.6).abs() < 1e-9,
            "{}",
            f.slot_propulsion_w[i]
        );
    }
    // One nadir slot with Σ W = R_d: Γ = ϑ β₀² P_d M / (16 π H⁴ σ²)
    // = 1 · 1e-6 · 1 · 6 / (16 π · 40⁴ · 1e-14) = 4.6628 (6.686 dB).
    let gamma = 1e-6 * 6.0 / (16.0 * std::f64::consts::PI * 40f64.powi(4) * 1e-14);
    for e in 0..2 {
        assert_eq!(f.sensing_slots[e].len(), 1);
        assert!(
            (f.snr[e] / gamma - 1.0).abs() < 1e-9,
            "Γ_{e} = {} vs {gamma}",
            f.snr[e]
        );
        assert!((f.snr_db(e) - 6.6864).abs() < 1e-4);
    }
    for r in &f.rates_bps_hz {
        assert!(*r >= 1.0 && *r < 1.02, "rate {r}");
    }
}

#[test]
fn c1_transmit_power_over_p_max() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let i = cruise_slot(&plan);
    let p = slot_power(&plan, i);
    assert!(p > 0.0);
    // Same beam directions, 12 W in all (P_max = 40 dBm = 10 W): every SINR rises.
    scale_beams(&mut plan, i, (12.0 / p).sqrt());
    let ev = eval(&plan, &sc);
    assert_eq!(kinds(&ev), set(&["C1"]), "{:?}", ev.violations);
    let c1 = of(&ev, "C1");
    assert_eq!(c1.len(), 1);
    let msg = &c1[0].message;
    assert!(msg.starts_with(&format!("slot {}: ", i + 1)), "{msg}");
    assert!(
        (number_after(msg, "transmit power") - 12.0).abs() < 1e-5,
        "{msg}"
    );
    assert!(msg.contains("> P_max 10 W"), "{msg}");
    // The stated slot power no longer matches either.
    assert!(
        ev.mismatches
            .iter()
            .any(|m| m.starts_with(&format!("slot {} transmit_power_w", i + 1))),
        "{:?}",
        ev.mismatches
    );
    assert!(!ev.accepted());

    // Exactly at P_max is allowed (C1 is ≤).
    let mut plan = heuristic_plan(&sc);
    scale_beams(&mut plan, i, (10.0 / p).sqrt());
    assert!(of(&eval(&plan, &sc), "C1").is_empty());
}

#[test]
fn c2_rate_too_low() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    // Halve the amplitude (quarter the power) of every communication slot;
    // the sensing slots (C3, C4) stay as they are.
    for i in 0..plan.slots.len() {
        if plan.slots[i].sensing_target.is_none() {
            scale_beams(&mut plan, i, 0.5);
        }
    }
    let ev = eval(&plan, &sc);
    assert_eq!(kinds(&ev), set(&["C2"]), "{:?}", ev.violations);
    let c2 = of(&ev, "C2");
    assert_eq!(c2.len(), 2, "both users fall short: {c2:?}");
    for (k, v) in c2.iter().enumerate() {
        let name = &sc.users[k].name;
        assert!(
            v.message
                .starts_with(&format!("user {name}: average rate ")),
            "{}",
            v.message
        );
        let got = number_after(&v.message, "average rate");
        assert!(
            (got - ev.figures.rates_bps_hz[k]).abs() < 1e-6,
            "{} vs {}",
            v.message,
            ev.figures.rates_bps_hz[k]
        );
        assert!(got < 1.0 && got > 0.5, "{}", v.message);
        assert!(v.message.ends_with("< 1 bps/Hz"), "{}", v.message);
    }
}

#[test]
fn c3_sensing_covariance_far_from_r_d() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let h = hover_slots(&plan, "t1")[0];
    // Σ W = R_d exactly (SNR 6.7 dB needs no boost); doubled, ‖ΣW − R_d‖ = ‖R_d‖ = P_d = 1 W.
    scale_beams(&mut plan, h, 2f64.sqrt());
    let ev = eval(&plan, &sc);
    assert_eq!(kinds(&ev), set(&["C3"]), "{:?}", ev.violations);
    let msg = &of(&ev, "C3")[0].message;
    assert!(
        msg.starts_with(&format!("slot {} target t1: ", h + 1)),
        "{msg}"
    );
    assert!((number_after(msg, "= ") - 1.0).abs() < 1e-5, "{msg}");
    assert!(msg.ends_with("> 0.100000 W"), "{msg}");

    // Within the tolerance (5 % too much power) is fine.
    let mut plan = heuristic_plan(&sc);
    scale_beams(&mut plan, h, 1.05f64.sqrt());
    assert!(of(&eval(&plan, &sc), "C3").is_empty());

    // A dedicated sensing beam adds to the covariance (baseline 2's shape).
    let mut plan = heuristic_plan(&sc);
    let m = sc.m();
    plan.slots[h].sensing_beamformer = Some(vec![[0.5, 0.0]; m]);
    let ev = eval(&plan, &sc);
    assert!(!of(&ev, "C3").is_empty(), "{:?}", ev.violations);
}

#[test]
fn c4_snr_too_low() {
    let sc = fig3();
    let plan = heuristic_plan(&sc);
    // The plan reaches 6.686 dB for t1; ask for 7 dB.
    let mut strict = sc.clone();
    strict.targets[0].snr_min_db = 7.0;
    let ev = eval(&plan, &strict);
    assert_eq!(kinds(&ev), set(&["C4"]), "{:?}", ev.violations);
    // Every figure of the slots still matches; the plan's verdict is now
    // wrong, and so is its lower bound, which belongs to the scenario (7 dB
    // needs Tr R ≥ 5.01/4.66 W in t1's slot).
    let (bound, rest): (Vec<&String>, Vec<&String>) = ev
        .mismatches
        .iter()
        .partition(|m| m.starts_with("lower_bound_w") || m.starts_with("gap_to_bound"));
    assert_eq!(bound.len(), 2, "{bound:?}");
    assert_eq!(
        rest,
        [
            "feasible: stated true, recomputed false",
            "violations: 0 stated, 1 recomputed"
        ]
    );
    let msg = &of(&ev, "C4")[0].message;
    assert_eq!(msg, "target t1: SNR 6.6864 dB < 7 dB");

    // A target that is never sensed.
    let mut plan = heuristic_plan(&sc);
    let h = hover_slots(&plan, "t2")[0];
    plan.slots[h].sensing_target = None;
    let ev = eval(&plan, &sc);
    assert_eq!(kinds(&ev), set(&["C4"]), "{:?}", ev.violations);
    assert_eq!(
        of(&ev, "C4")[0].message,
        "target t2: SNR none (never sensed) < 0 dB"
    );
    assert_eq!(ev.figures.snr_db(1), SNR_DB_FLOOR);
    assert!(
        ev.mismatches
            .iter()
            .any(|m| m.contains("target t2 sensing_slots")),
        "{:?}",
        ev.mismatches
    );
}

#[test]
fn c5_slot_claimed_by_two_targets() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let h = hover_slots(&plan, "t1")[0];
    plan.targets[1].sensing_slots.push(h + 1);
    let ev = eval(&plan, &sc);
    assert_eq!(kinds(&ev), set(&["C5"]), "{:?}", ev.violations);
    assert_eq!(
        of(&ev, "C5")[0].message,
        format!("slot {} is listed as sensing both t1 and t2", h + 1)
    );
    assert!(
        ev.mismatches
            .iter()
            .any(|m| m.starts_with("target t2 sensing_slots")),
        "{:?}",
        ev.mismatches
    );
}

#[test]
fn c6_too_many_sensing_slots() {
    // 8 dB needs two nadir slots (one gives at most 7.10 dB within C3).
    let mut sc = fig3();
    sc.targets[0].snr_min_db = 8.0;
    let plan = heuristic_plan(&sc);
    assert_eq!(hover_slots(&plan, "t1").len(), 2);
    let mut strict = sc.clone();
    strict.targets[0].max_sensing_slots = 1;
    let ev = eval(&plan, &strict);
    assert_eq!(kinds(&ev), set(&["C6"]), "{:?}", ev.violations);
    assert_eq!(
        of(&ev, "C6")[0].message,
        "target t1: 2 sensing slots > max_sensing_slots 1"
    );
}

#[test]
fn c7_hover_outside_the_radius() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let h = hover_slots(&plan, "t1")[0];
    assert_eq!(plan.slots[h].velocity, [0.0, 0.0]);
    // Hover 6 m east of t1 (radius 5 m): shift the positions around the
    // hover, ramping over 8 slots either side, and refly the velocities so
    // the chain q[n] = q[n−1] + v[n]δt still holds.
    let ramp = 8usize;
    let shift = 6.0;
    for i in h - ramp..=h + 1 + ramp {
        let w = if i <= h {
            (i + ramp - h) as f64 / ramp as f64
        } else if i == h + 1 {
            1.0
        } else {
            (h + 1 + ramp - i) as f64 / ramp as f64
        };
        plan.slots[i].position[0] += shift * w;
    }
    velocities_from_positions(&mut plan);
    assert_eq!(
        plan.slots[h].velocity,
        [0.0, 0.0],
        "still at rest while sensing"
    );
    let ev = eval(&plan, &sc);
    let k = kinds(&ev);
    assert!(k.contains("C7"), "{:?}", ev.violations);
    for forbidden in ["kinematics", "start", "end", "C10", "C3"] {
        assert!(!k.contains(forbidden), "{forbidden}: {:?}", ev.violations);
    }
    let c7 = of(&ev, "C7");
    assert_eq!(c7.len(), 1);
    assert_eq!(
        c7[0].message,
        format!(
            "slot {} target t1: 6.000 m from the target > hover radius 5 m",
            h + 1
        )
    );
}

#[test]
fn c9_acceleration_jump() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let i = cruise_slot(&plan);
    // A 4 m/s sideways kick in slot i taken back in slot i+1: Δv = 4, 8, 4 m/s.
    let d = dir(plan.slots[i].velocity);
    let side = [-d[1] * 4.0, d[0] * 4.0];
    plan.slots[i].velocity[0] += side[0];
    plan.slots[i].velocity[1] += side[1];
    plan.slots[i + 1].velocity[0] -= side[0];
    plan.slots[i + 1].velocity[1] -= side[1];
    plan.slots[i + 1].position[0] += side[0] * sc.dt();
    plan.slots[i + 1].position[1] += side[1] * sc.dt();
    let ev = eval(&plan, &sc);
    let k = kinds(&ev);
    assert!(k.contains("C9"), "{:?}", ev.violations);
    assert!(k.is_subset(&set(&["C9", "C2"])), "{:?}", ev.violations);
    let c9 = of(&ev, "C9");
    assert_eq!(c9.len(), 1, "only the middle jump exceeds 5 m/s: {c9:?}");
    let msg = &c9[0].message;
    assert!(
        msg.starts_with(&format!("slots {}→{}: ", i + 1, i + 2)),
        "{msg}"
    );
    let dv = number_after(msg, "|Δv| =");
    assert!((dv - 8.0).abs() < 0.01, "{msg}");
    assert!(msg.ends_with("> a_max·δt = 5 m/s"), "{msg}");

    // Starting from rest faster than a_max·δt: C9 on slot 1.
    let mut slow = sc.clone();
    slow.uav.a_max_mps2 = 2.0;
    let ev = eval(&heuristic_plan(&sc), &slow);
    let c9 = of(&ev, "C9");
    assert!(
        c9.iter()
            .any(|v| v.message.starts_with("slot 1: speed ") && v.message.contains("from rest")),
        "{c9:?}"
    );
    assert!(
        c9.iter()
            .any(|v| v.message.contains("before rest at the end")),
        "{c9:?}"
    );
    assert!(
        c9.iter().all(|v| v.message.contains("a_max·δt = 2 m/s")),
        "{c9:?}"
    );
}

#[test]
fn c10_speed_over_v_max() {
    let sc = fig3();
    let plan = heuristic_plan(&sc);
    let (imax, vmax) = plan
        .slots
        .iter()
        .enumerate()
        .map(|(i, s)| (i, speed(s.velocity)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert!(vmax > 5.0 && vmax <= 15.0 * (1.0 + REL_TOL));
    // The same plan with v_max 1 m/s below its top speed.
    let mut slow = sc.clone();
    slow.uav.v_max_mps = (vmax - 1.0).floor();
    let ev = eval(&plan, &slow);
    assert_eq!(kinds(&ev), set(&["C10"]), "{:?}", ev.violations);
    let c10 = of(&ev, "C10");
    let top = c10
        .iter()
        .find(|v| v.message.starts_with(&format!("slot {}: ", imax + 1)))
        .expect("the fastest slot");
    assert_eq!(
        top.message,
        format!(
            "slot {}: speed {vmax:.4} m/s > v_max {} m/s",
            imax + 1,
            slow.uav.v_max_mps
        )
    );
    for v in &c10 {
        assert!(
            number_after(&v.message, "speed") > slow.uav.v_max_mps,
            "{}",
            v.message
        );
    }

    // Speeding up by 6 m/s in a cruise slot (and C9 trips too).
    let mut plan = heuristic_plan(&sc);
    let i = cruise_slot(&plan);
    let d = dir(plan.slots[i].velocity);
    let v0 = speed(plan.slots[i].velocity);
    plan.slots[i].velocity = [d[0] * (v0 + 6.0), d[1] * (v0 + 6.0)];
    plan.slots[i + 1].velocity[0] -= 6.0 * d[0];
    plan.slots[i + 1].velocity[1] -= 6.0 * d[1];
    plan.slots[i + 1].position[0] += 6.0 * d[0] * sc.dt();
    plan.slots[i + 1].position[1] += 6.0 * d[1] * sc.dt();
    let ev = eval(&plan, &sc);
    if v0 + 6.0 > 15.0 {
        let c10 = of(&ev, "C10");
        assert_eq!(c10.len(), 1, "{:?}", ev.violations);
        assert_eq!(
            c10[0].message,
            format!("slot {}: speed {:.4} m/s > v_max 15 m/s", i + 1, v0 + 6.0)
        );
    }
    assert!(!of(&ev, "C9").is_empty(), "{:?}", ev.violations);
    assert!(of(&ev, "kinematics").is_empty(), "{:?}", ev.violations);
}

#[test]
fn c10_sensing_while_moving() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let h = hover_slots(&plan, "t2")[0];
    assert!(plan.slots[h + 1].sensing_target.is_none());
    plan.slots[h].velocity = [0.5, 0.0];
    plan.slots[h + 1].velocity[0] -= 0.5;
    plan.slots[h + 1].position[0] += 0.5 * sc.dt();
    let ev = eval(&plan, &sc);
    let c10 = of(&ev, "C10");
    assert_eq!(c10.len(), 1, "{:?}", ev.violations);
    assert_eq!(
        c10[0].message,
        format!(
            "slot {}: sensing while moving at 0.5000 m/s (must hover, v = 0)",
            h + 1
        )
    );
    assert!(of(&ev, "kinematics").is_empty(), "{:?}", ev.violations);
    assert!(of(&ev, "C7").is_empty(), "{:?}", ev.violations);
}

#[test]
fn c11_unknown_sensing_target() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let h = hover_slots(&plan, "t1")[0];
    plan.slots[h].sensing_target = Some("t9".into());
    let ev = eval(&plan, &sc);
    assert_eq!(kinds(&ev), set(&["C11", "C4"]), "{:?}", ev.violations);
    assert_eq!(
        of(&ev, "C11")[0].message,
        format!(
            "slot {}: sensing_target \"t9\" is not a target of the scenario",
            h + 1
        )
    );
    // t1 lost its only sensing slot.
    assert_eq!(
        of(&ev, "C4")[0].message,
        "target t1: SNR none (never sensed) < 0 dB"
    );
}

#[test]
fn kinematics_broken_position_chain() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let i = cruise_slot(&plan);
    plan.slots[i].position[0] += 10.0;
    let ev = eval(&plan, &sc);
    let k = kinds(&ev);
    assert!(k.contains("kinematics"), "{:?}", ev.violations);
    assert!(
        k.is_subset(&set(&["kinematics", "C2"])),
        "{:?}",
        ev.violations
    );
    let kin = of(&ev, "kinematics");
    assert_eq!(kin.len(), 2, "into and out of the moved slot: {kin:?}");
    assert!(
        kin[0]
            .message
            .starts_with(&format!("slot {} starts at ", i + 1)),
        "{}",
        kin[0].message
    );
    assert!(
        kin[1]
            .message
            .starts_with(&format!("slot {} starts at ", i + 2)),
        "{}",
        kin[1].message
    );
    for v in &kin {
        assert!(v.message.ends_with("(1.000e1 m apart)"), "{}", v.message);
    }

    // A non-finite position.
    let mut plan = heuristic_plan(&sc);
    plan.slots[i].position[1] = f64::NAN;
    let ev = eval(&plan, &sc);
    assert!(
        of(&ev, "kinematics")
            .iter()
            .any(|v| v.message == format!("slot {}: non-finite position or velocity", i + 1)),
        "{:?}",
        ev.violations
    );
}

#[test]
fn kinematics_slot_numbering() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    plan.slots[3].n = 99;
    let ev = eval(&plan, &sc);
    assert!(kinds(&ev).contains("kinematics"), "{:?}", ev.violations);
    assert!(
        of(&ev, "kinematics")
            .iter()
            .any(|v| v.message == "slot at index 3 is numbered 99 (expected 4)"),
        "{:?}",
        ev.violations
    );

    // Two slots swapped: numbering and chain both break.
    let mut plan = heuristic_plan(&sc);
    plan.slots.swap(10, 11);
    let ev = eval(&plan, &sc);
    let kin = of(&ev, "kinematics");
    assert!(
        kin.iter()
            .any(|v| v.message == "slot at index 10 is numbered 12 (expected 11)"),
        "{kin:?}"
    );
    assert!(
        kin.iter()
            .any(|v| v.message == "slot at index 11 is numbered 11 (expected 12)"),
        "{kin:?}"
    );
}

#[test]
fn start_and_end() {
    let sc = fig3();
    let plan0 = heuristic_plan(&sc);

    // Slot 1 begins 1 cm off the start; v[1] still lands on q[1].
    let mut plan = plan0.clone();
    let d = dir(plan.slots[0].velocity);
    plan.slots[0].position = [
        plan.slots[0].position[0] + 0.01 * d[0],
        plan.slots[0].position[1] + 0.01 * d[1],
    ];
    velocities_from_positions(&mut plan);
    let ev = eval(&plan, &sc);
    let k = kinds(&ev);
    assert!(k.contains("start"), "{:?}", ev.violations);
    assert!(
        !k.contains("kinematics") && !k.contains("end"),
        "{:?}",
        ev.violations
    );
    let msg = &of(&ev, "start")[0].message;
    assert_eq!(
        msg,
        &format!(
            "slot 1 starts at {:?}, the scenario's start is [50.0, 250.0]",
            plan.slots[0].position
        )
    );

    // The last slot stops 1 cm short of the end.
    let mut plan = plan0.clone();
    let last = plan.slots.len() - 1;
    let v = plan.slots[last].velocity;
    let d = dir(v);
    plan.slots[last].velocity = [v[0] - 0.01 * d[0], v[1] - 0.01 * d[1]];
    let ev = eval(&plan, &sc);
    let k = kinds(&ev);
    assert!(k.contains("end"), "{:?}", ev.violations);
    assert!(
        !k.contains("kinematics") && !k.contains("start"),
        "{:?}",
        ev.violations
    );
    let msg = &of(&ev, "end")[0].message;
    let q = plan.slots[last].position;
    let v = plan.slots[last].velocity;
    let q_end = [q[0] + v[0] * sc.dt(), q[1] + v[1] * sc.dt()];
    assert!(
        (q_end[0] - 450.0).hypot(q_end[1] - 250.0) > 0.009,
        "{q_end:?}"
    );
    assert_eq!(
        msg,
        &format!("the last slot ends at {q_end:?}, the scenario's end is [450.0, 250.0]")
    );

    // The plan's own start/end fields disagree with the scenario.
    let mut plan = plan0.clone();
    plan.end = [460.0, 250.0];
    let ev = eval(&plan, &sc);
    assert_eq!(kinds(&ev), set(&["kinematics"]), "{:?}", ev.violations);
    assert!(of(&ev, "kinematics")[0]
        .message
        .starts_with("plan start/end [50.0, 250.0]/[460.0, 250.0]"));
}

#[test]
fn summary_mismatches_reject_a_feasible_plan() {
    let sc = fig3();
    let plan0 = heuristic_plan(&sc);
    type Edit = fn(&mut Plan);
    let cases: [(&str, Edit); 10] = [
        ("average_power_w: stated", |p| p.average_power_w += 1.0),
        ("propulsion_power_w: stated", |p| {
            p.propulsion_power_w *= 0.99
        }),
        ("transmit_power_w: stated", |p| p.transmit_power_w = 0.0),
        ("energy_j: stated", |p| p.energy_j += 0.5),
        ("slot 7 propulsion_power_w", |p| {
            p.slots[6].propulsion_power_w += 1e-3
        }),
        ("user u2 rate_bps_hz", |p| p.users[1].rate_bps_hz = 2.0),
        ("target t1 snr_db", |p| p.targets[0].snr_db = 10.0),
        ("feasible: stated false, recomputed true", |p| {
            p.feasible = false
        }),
        ("violations: 1 stated, 0 recomputed", |p| {
            p.violations.push("C1 made up".into())
        }),
        ("scenario: plan is for \"other\"", |p| {
            p.scenario = "other".into()
        }),
    ];
    for (needle, edit) in cases {
        let mut plan = plan0.clone();
        edit(&mut plan);
        let ev = eval(&plan, &sc);
        assert!(ev.feasible(), "{needle}: {:?}", ev.violations);
        assert!(!ev.accepted(), "{needle}");
        assert_eq!(ev.mismatches.len(), 1, "{needle}: {:?}", ev.mismatches);
        assert!(
            ev.mismatches[0].starts_with(needle),
            "{needle}: {:?}",
            ev.mismatches
        );
    }
    // The numbers: stated and recomputed.
    let mut plan = plan0.clone();
    plan.average_power_w = 100.0;
    let ev = eval(&plan, &sc);
    assert_eq!(
        ev.mismatches[0],
        format!(
            "average_power_w: stated 100, recomputed {}",
            ev.figures.average_power_w
        )
    );
    // Users listed in another order.
    let mut plan = plan0.clone();
    plan.users.swap(0, 1);
    let ev = eval(&plan, &sc);
    assert!(
        ev.mismatches
            .iter()
            .any(|m| m == "users[0] is \"u2\", expected \"u1\""),
        "{:?}",
        ev.mismatches
    );
    // A missing target summary.
    let mut plan = plan0.clone();
    plan.targets.pop();
    let ev = eval(&plan, &sc);
    assert!(
        ev.mismatches
            .iter()
            .any(|m| m == "targets: 1 listed, the scenario has 2"),
        "{:?}",
        ev.mismatches
    );
    // Within 1e-6 relative is a match.
    let mut plan = plan0.clone();
    plan.average_power_w *= 1.0 + 1e-8;
    assert!(eval(&plan, &sc).accepted());
}

#[test]
fn plan_for_another_origin_is_not_accepted() {
    // The origin anchors every waypoint on Earth: a plan whose origin is not
    // the scenario's must not pass as this scenario's plan.
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    plan.origin.lat_deg += 0.01;
    let ev = eval(&plan, &sc);
    assert!(
        !ev.accepted(),
        "a plan 1.1 km north of the scenario's origin was accepted"
    );
    assert!(
        ev.mismatches.iter().any(|m| m.starts_with("origin")),
        "{:?}",
        ev.mismatches
    );
}

#[test]
fn finish_plan_states_the_violations_of_a_broken_decision() {
    let sc = fig3();
    let mut plan = heuristic_plan(&sc);
    let i = cruise_slot(&plan);
    let p = slot_power(&plan, i);
    scale_beams(&mut plan, i, (12.0 / p).sqrt());
    let (restated, ev) = finish_plan(&sc, "heuristic", &decision_of(&plan, &sc)).unwrap();
    assert!(!restated.feasible);
    assert_eq!(restated.violations.len(), 1);
    assert!(
        restated.violations[0].starts_with(&format!("C1 slot {}: transmit power 12.0000", i + 1)),
        "{:?}",
        restated.violations
    );
    assert_eq!(kinds(&ev), set(&["C1"]));
    // Its stated figures are right, so re-evaluating it finds no mismatch.
    let again = eval(&restated, &sc);
    assert!(again.mismatches.is_empty(), "{:?}", again.mismatches);
    assert_eq!(again.violations, ev.violations);
}

#[test]
fn plan_of_the_wrong_shape_is_bad_input() {
    let sc = fig3();
    let plan0 = heuristic_plan(&sc);
    let err = |plan: &Plan| evaluate(plan, &sc).expect_err("bad input").to_string();

    let mut plan = plan0.clone();
    plan.slots.pop();
    assert_eq!(
        err(&plan),
        "plan has 54 slots, scenario \"paper-fig3\" has N = 55"
    );

    let mut plan = plan0.clone();
    plan.slots[4].beamformers.pop();
    assert_eq!(
        err(&plan),
        "slot 5: 1 beamformers, the scenario has K = 2 users"
    );

    let mut plan = plan0.clone();
    plan.slots[4].beamformers[1].pop();
    assert_eq!(
        err(&plan),
        "slot 5: beamformer 2 has 5 entries, the scenario has M = 6 antennas"
    );

    let mut plan = plan0.clone();
    plan.slots[4].beamformers[0][2][1] = f64::INFINITY;
    assert_eq!(err(&plan), "slot 5: beamformer 1 has a non-finite entry");

    let mut plan = plan0.clone();
    plan.slot_s = 2.0;
    assert_eq!(err(&plan), "plan slot_s 2 != scenario slot_s 1");

    let mut plan = plan0.clone();
    plan.altitude_m = 50.0;
    assert_eq!(err(&plan), "plan altitude_m 50 != scenario altitude_m 40");
}

#[test]
fn hand_built_one_slot_plan() {
    // M = 1, K = 1, E = 0, N = 1, hovering at the origin; the user at (30, 0)
    // with H = 40: distance 50 m, |h|² = (β₀/50)² = 4e-10 with β₀ = -30 dB.
    // 1 W on the single antenna, σ² = -110 dBm = 1e-14 W: SINR = 40000.
    let text = r#"
[mission]
name = "one-slot"
duration_s = 2.0
slot_s = 2.0
altitude_m = 40.0
start = [0.0, 0.0]
end = [0.0, 0.0]

[origin]
lat_deg = 0.0
lon_deg = 0.0

[uav]
v_max_mps = 15.0
a_max_mps2 = 5.0
antennas = 1
p_max_dbm = 40.0

[uav.rotor]
blade_profile_power_w = 80.0
induced_power_w = 88.6
blade_angular_velocity_rps = 300.0
rotor_radius_m = 0.4
mean_induced_velocity_mps = 4.03
fuselage_drag_ratio = 0.6
air_density_kgpm3 = 1.225
rotor_solidity = 0.05
rotor_disc_area_m2 = 0.503

[channel]
beta0_db = -30.0
noise_dbm = -110.0

[sensing]
noise_dbm = -110.0
desired_power_dbm = 30.0
beampattern_tolerance = 0.1

[[users]]
name = "u"
position = [30.0, 0.0]
min_rate_bps_hz = 15.0
"#;
    let sc = Scenario::from_toml_str(text, Path::new("one-slot.toml")).unwrap();
    assert_eq!((sc.n_slots(), sc.m(), sc.k(), sc.e()), (1, 1, 1, 0));
    let d = Decision::from_velocities(
        &sc,
        vec![[0.0, 0.0]],
        vec![None],
        vec![vec![CVec::from_element(1, Complex64::new(0.6, 0.8))]],
    );
    let (plan, ev) = finish_plan(&sc, "hand", &d).unwrap();
    let f = &ev.figures;
    let rate = 40001f64.log2();
    assert!(
        (f.rates_bps_hz[0] - rate).abs() < 1e-9,
        "{} vs {rate}",
        f.rates_bps_hz[0]
    );
    assert!((f.transmit_power_w - 1.0).abs() < 1e-12);
    assert!((f.propulsion_power_w - 168.6).abs() < 1e-9);
    assert!((f.average_power_w - 169.6).abs() < 1e-9);
    assert!(
        (f.energy_j - 339.2).abs() < 1e-9,
        "energy = average × T = 169.6 W × 2 s"
    );
    assert!(ev.accepted(), "{:?}", ev.violations);
    assert!(plan.targets.is_empty());

    // Asking for 15.3 bps/Hz (> 15.2878) fails C2 with the exact rate.
    let mut strict = sc.clone();
    strict.users[0].min_rate_bps_hz = 15.3;
    let ev = eval(&plan, &strict);
    assert_eq!(ev.violations.len(), 1);
    assert_eq!(
        ev.violations[0].to_string(),
        format!("C2 user u: average rate {rate:.6} bps/Hz < 15.3 bps/Hz")
    );
}

// ---- the binary

fn write_plan(dir: &Path, name: &str, plan: &Plan) -> PathBuf {
    let path = dir.join(name);
    plan.write(&path).expect("write plan");
    path
}

fn evaluate_cli(plan: &Path) -> (i32, String, String) {
    let out = run([
        "evaluate".as_ref(),
        plan.as_os_str(),
        fig3_path().as_os_str(),
    ]);
    (out.code, out.stdout, out.stderr)
}

#[test]
fn cli_evaluate_accepts_the_good_plan_and_rejects_broken_ones() {
    let sc = fig3();
    let dir = tempfile::tempdir().unwrap();
    let plan0 = heuristic_plan(&sc);

    let (code, out, err) = evaluate_cli(&write_plan(dir.path(), "good.json", &plan0));
    assert_eq!(code, 0, "stdout:\n{out}\nstderr:\n{err}");
    assert!(out.contains("feasible: every constraint holds"), "{out}");
    assert!(
        out.contains("stated figures match the recomputed ones"),
        "{out}"
    );
    assert!(
        out.contains(&format!("average power {:.6} W", plan0.average_power_w)),
        "{out}"
    );

    // C1 in one slot.
    let mut plan = plan0.clone();
    let i = cruise_slot(&plan);
    let p = slot_power(&plan, i);
    scale_beams(&mut plan, i, (12.0 / p).sqrt());
    let (code, out, err) = evaluate_cli(&write_plan(dir.path(), "c1.json", &plan));
    assert_eq!(code, 1, "stdout:\n{out}\nstderr:\n{err}");
    assert!(out.contains("NOT feasible"), "{out}");
    assert!(
        out.contains(&format!("  C1 slot {}: transmit power 12.0000", i + 1)),
        "{out}"
    );
    assert!(out.contains("stated figures that do not match"), "{out}");
    assert!(err.starts_with("error: plan rejected: "), "{err}");
    assert!(err.contains("c1.json: 1 violated constraint(s), "), "{err}");
    assert!(err.trim_end().ends_with("mismatched figure(s)"), "{err}");

    // An unknown target (C11, and C4 for the target that lost its slot).
    let mut plan = plan0.clone();
    let h = hover_slots(&plan, "t1")[0];
    plan.slots[h].sensing_target = Some("t9".into());
    let (code, out, err) = evaluate_cli(&write_plan(dir.path(), "c11.json", &plan));
    assert_eq!(code, 1, "{err}");
    assert!(out.contains("  C11 slot"), "{out}");
    assert!(
        out.contains("  C4 target t1: SNR none (never sensed)"),
        "{out}"
    );

    // Feasible, but a stated figure is wrong.
    let mut plan = plan0.clone();
    plan.average_power_w += 1.0;
    let (code, out, err) = evaluate_cli(&write_plan(dir.path(), "mismatch.json", &plan));
    assert_eq!(code, 1, "{err}");
    assert!(out.contains("feasible: every constraint holds"), "{out}");
    assert!(out.contains("  average_power_w: stated"), "{out}");
    assert!(
        err.contains("0 violated constraint(s), 1 mismatched figure(s)"),
        "{err}"
    );
}

#[test]
fn cli_evaluate_bad_plan_files_are_bad_input() {
    let sc = fig3();
    let dir = tempfile::tempdir().unwrap();

    let bad_json = dir.path().join("truncated.json");
    let good = serde_json::to_string(&heuristic_plan(&sc)).unwrap();
    std::fs::write(&bad_json, &good[..good.len() / 2]).unwrap();
    let (code, _, err) = evaluate_cli(&bad_json);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("truncated.json: not a valid plan: line 1 column"),
        "{err}"
    );

    let mut plan = heuristic_plan(&sc);
    plan.format = "isac-plan/0".into();
    let (code, _, err) = evaluate_cli(&write_plan(dir.path(), "old.json", &plan));
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("format is \"isac-plan/0\", this tool reads \"isac-plan/1\""),
        "{err}"
    );

    let mut plan = heuristic_plan(&sc);
    plan.slots.truncate(50);
    let (code, _, err) = evaluate_cli(&write_plan(dir.path(), "short.json", &plan));
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("plan has 50 slots, scenario \"paper-fig3\" has N = 55"),
        "{err}"
    );

    let (code, _, err) = evaluate_cli(&dir.path().join("missing.json"));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("missing.json"), "{err}");
}
