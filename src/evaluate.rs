//! The exact evaluator: from a plan's slots alone (positions, velocities,
//! beamformers, sensing targets) recompute every figure and every constraint
//! of P1 (C1–C11), the kinematics, start and end.
//!
//! Every other part of the tool trusts this module, not the optimiser: the
//! optimiser's iterates are accepted only when [`evaluate`] finds them feasible.

use std::fmt;

use num_complex::Complex64;

use crate::bound::{gap_to_bound, lower_bound, SLACK};
use crate::error::{Error, Result};
use crate::model::channel::{rate, sinr, user_channel};
use crate::model::power::propulsion_power;
use crate::model::sensing::{desired_covariance, frobenius, sensing_snr};
use crate::model::{covariance, horizontal_distance, transmit_power, CMat, CVec};
use crate::plan::{Plan, Slot, TargetSummary, UserSummary, PLAN_FORMAT};
use crate::scenario::{lin_to_db, Scenario};

/// Relative tolerance of every constraint check and figure comparison.
pub const REL_TOL: f64 = 1e-6;

// The lower bound holds for plans feasible to within its SLACK; the evaluator
// must not accept more than that.
const _: () = assert!(REL_TOL <= SLACK);

/// The dB value written for a target that is never sensed (Γ = 0), which
/// JSON cannot carry as −∞.
pub const SNR_DB_FLOOR: f64 = -300.0;

/// One violated constraint.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// `C1`..`C11`, `kinematics`, `start` or `end`.
    pub constraint: String,
    /// What is wrong, with the numbers.
    pub message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.constraint, self.message)
    }
}

/// Figures recomputed from the slots.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    pub average_power_w: f64,
    pub propulsion_power_w: f64,
    pub transmit_power_w: f64,
    pub energy_j: f64,
    /// Σ_k ‖w_k[n]‖² per slot.
    pub slot_transmit_w: Vec<f64>,
    /// P(|v[n]|) per slot.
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

/// The evaluator's verdict on one plan.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub figures: Figures,
    pub violations: Vec<Violation>,
    /// Stated figures of the plan that differ from the recomputed ones.
    pub mismatches: Vec<String>,
}

impl Evaluation {
    /// Every constraint holds.
    pub fn feasible(&self) -> bool {
        self.violations.is_empty()
    }
    /// Feasible and every stated figure matches.
    pub fn accepted(&self) -> bool {
        self.violations.is_empty() && self.mismatches.is_empty()
    }
}

/// The slot's K beamformers (and dedicated sensing beam) as vectors, checked
/// against the scenario's K and M.
pub(crate) fn beams_of(slot: &Slot, k: usize, m: usize) -> Result<(Vec<CVec>, Option<CVec>)> {
    let vec_of = |v: &Vec<[f64; 2]>, what: &str| -> Result<CVec> {
        if v.len() != m {
            return Err(Error::BadInput(format!(
                "slot {}: {what} has {} entries, the scenario has M = {m} antennas",
                slot.n,
                v.len()
            )));
        }
        if v.iter().any(|c| !c[0].is_finite() || !c[1].is_finite()) {
            return Err(Error::BadInput(format!(
                "slot {}: {what} has a non-finite entry",
                slot.n
            )));
        }
        Ok(CVec::from_iterator(
            m,
            v.iter().map(|c| Complex64::new(c[0], c[1])),
        ))
    };
    if slot.beamformers.len() != k {
        return Err(Error::BadInput(format!(
            "slot {}: {} beamformers, the scenario has K = {k} users",
            slot.n,
            slot.beamformers.len()
        )));
    }
    let beams = slot
        .beamformers
        .iter()
        .enumerate()
        .map(|(i, b)| vec_of(b, &format!("beamformer {}", i + 1)))
        .collect::<Result<Vec<_>>>()?;
    let sb = match &slot.sensing_beamformer {
        Some(b) => Some(vec_of(b, "sensing beamformer")?),
        None => None,
    };
    Ok((beams, sb))
}

fn near(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= REL_TOL * scale.abs().max(1.0)
}

fn within(value: f64, bound: f64) -> bool {
    value <= bound + REL_TOL * bound.abs().max(1e-9)
}

fn norm2(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Recomputes every figure and constraint of `plan` against `scenario`.
///
/// A plan whose shape does not fit the scenario (N, K, M, δt, H) is an
/// [`Error::BadInput`]; everything else is reported as violations.
pub fn evaluate(plan: &Plan, sc: &Scenario) -> Result<Evaluation> {
    let n_slots = sc.n_slots();
    let (k, m) = (sc.k(), sc.m());
    let dt = sc.dt();
    let h = sc.altitude();
    if plan.slots.len() != n_slots {
        return Err(Error::BadInput(format!(
            "plan has {} slots, scenario \"{}\" has N = {n_slots}",
            plan.slots.len(),
            sc.mission.name
        )));
    }
    if !near(plan.slot_s, dt, dt) {
        return Err(Error::BadInput(format!(
            "plan slot_s {} != scenario slot_s {dt}",
            plan.slot_s
        )));
    }
    if !near(plan.altitude_m, h, h) {
        return Err(Error::BadInput(format!(
            "plan altitude_m {} != scenario altitude_m {h}",
            plan.altitude_m
        )));
    }
    let mut beams = Vec::with_capacity(n_slots);
    for s in &plan.slots {
        beams.push(beams_of(s, k, m)?);
    }

    let mut v = Vec::new();
    let mut push = |c: &str, msg: String| {
        v.push(Violation {
            constraint: c.to_string(),
            message: msg,
        })
    };

    // --- kinematics, start, end (C8 as corrected: q[n] = q[n−1] + v[n]δt, erratum 7)
    for (i, s) in plan.slots.iter().enumerate() {
        if s.n != i + 1 {
            push(
                "kinematics",
                format!("slot at index {i} is numbered {} (expected {})", s.n, i + 1),
            );
        }
        if !(s
            .position
            .iter()
            .chain(s.velocity.iter())
            .all(|x| x.is_finite()))
        {
            push(
                "kinematics",
                format!("slot {}: non-finite position or velocity", s.n),
            );
        }
    }
    let scale = sc
        .mission
        .start
        .iter()
        .chain(sc.mission.end.iter())
        .fold(1.0f64, |a, x| a.max(x.abs()));
    let first = plan.slots[0].position;
    if norm2(sub(first, sc.mission.start)) > REL_TOL * scale {
        push(
            "start",
            format!(
                "slot 1 starts at {:?}, the scenario's start is {:?}",
                first, sc.mission.start
            ),
        );
    }
    for w in plan.slots.windows(2) {
        let want = [
            w[0].position[0] + w[0].velocity[0] * dt,
            w[0].position[1] + w[0].velocity[1] * dt,
        ];
        let gap = norm2(sub(w[1].position, want));
        if gap > REL_TOL * scale {
            push(
                "kinematics",
                format!(
                    "slot {} starts at {:?} but q[{}] + v[{}]·δt = {:?} ({gap:.3e} m apart)",
                    w[1].n,
                    w[1].position,
                    w[0].n - 1,
                    w[0].n,
                    want
                ),
            );
        }
    }
    let last = plan.slots.last().expect("N >= 1");
    let q_end = [
        last.position[0] + last.velocity[0] * dt,
        last.position[1] + last.velocity[1] * dt,
    ];
    if norm2(sub(q_end, sc.mission.end)) > REL_TOL * scale {
        push(
            "end",
            format!(
                "the last slot ends at {:?}, the scenario's end is {:?}",
                q_end, sc.mission.end
            ),
        );
    }
    if norm2(sub(plan.end, sc.mission.end)) > REL_TOL * scale
        || norm2(sub(plan.start, sc.mission.start)) > REL_TOL * scale
    {
        push(
            "kinematics",
            format!(
                "plan start/end {:?}/{:?} differ from the scenario's",
                plan.start, plan.end
            ),
        );
    }

    // --- C10 speed, C9 acceleration
    let v_max = sc.uav.v_max_mps;
    let dv_max = sc.uav.a_max_mps2 * dt;
    for s in &plan.slots {
        let speed = norm2(s.velocity);
        if !within(speed, v_max) {
            push(
                "C10",
                format!("slot {}: speed {speed:.4} m/s > v_max {v_max} m/s", s.n),
            );
        }
        if s.sensing_target.is_some() && speed > REL_TOL {
            push(
                "C10",
                format!(
                    "slot {}: sensing while moving at {speed:.4} m/s (must hover, v = 0)",
                    s.n
                ),
            );
        }
    }
    if sc.mission.start_at_rest {
        let d = norm2(plan.slots[0].velocity);
        if !within(d, dv_max) {
            push(
                "C9",
                format!("slot 1: speed {d:.4} m/s from rest exceeds a_max·δt = {dv_max} m/s"),
            );
        }
    }
    for w in plan.slots.windows(2) {
        let d = norm2(sub(w[1].velocity, w[0].velocity));
        if !within(d, dv_max) {
            push(
                "C9",
                format!(
                    "slots {}→{}: |Δv| = {d:.4} m/s > a_max·δt = {dv_max} m/s",
                    w[0].n, w[1].n
                ),
            );
        }
    }
    if sc.mission.end_at_rest {
        let d = norm2(last.velocity);
        if !within(d, dv_max) {
            push("C9", format!("slot {}: speed {d:.4} m/s before rest at the end exceeds a_max·δt = {dv_max} m/s", last.n));
        }
    }

    // --- C1 power; figures
    let p_max = sc.p_max_w();
    let mut slot_tx = Vec::with_capacity(n_slots);
    let mut slot_prop = Vec::with_capacity(n_slots);
    for (s, (b, sb)) in plan.slots.iter().zip(&beams) {
        let p = transmit_power(b, sb.as_ref());
        if !within(p, p_max) {
            push(
                "C1",
                format!("slot {}: transmit power {p:.6} W > P_max {p_max} W", s.n),
            );
        }
        slot_tx.push(p);
        slot_prop.push(propulsion_power(&sc.uav.rotor, norm2(s.velocity)));
    }

    // --- C2 rates
    let noise = sc.user_noise_w();
    let mut rates = vec![0.0; k];
    for (s, (b, sb)) in plan.slots.iter().zip(&beams) {
        for (ki, u) in sc.users.iter().enumerate() {
            let hk = user_channel(
                s.position,
                u.position,
                h,
                m,
                sc.uav.antenna_spacing_wavelengths,
                sc.beta0(),
            );
            rates[ki] += rate(sinr(&hk, b, ki, sb.as_ref(), noise));
        }
    }
    for (ki, u) in sc.users.iter().enumerate() {
        rates[ki] /= n_slots as f64;
        if !within(u.min_rate_bps_hz, rates[ki]) {
            push(
                "C2",
                format!(
                    "user {}: average rate {:.6} bps/Hz < {} bps/Hz",
                    u.name, rates[ki], u.min_rate_bps_hz
                ),
            );
        }
    }

    // --- sensing: C11 (valid indicator), C3, C7, C4, C6
    let e_count = sc.e();
    let r_d = desired_covariance(m, sc.uav.antenna_spacing_wavelengths, sc.p_d_w());
    let c3_bound = sc.sensing.beampattern_tolerance * sc.p_d_w();
    let mut snr = vec![0.0; e_count];
    let mut sensing_slots = vec![Vec::new(); e_count];
    for (s, (b, sb)) in plan.slots.iter().zip(&beams) {
        let Some(name) = &s.sensing_target else {
            continue;
        };
        let Some(e) = sc.target_index(name) else {
            push(
                "C11",
                format!(
                    "slot {}: sensing_target \"{name}\" is not a target of the scenario",
                    s.n
                ),
            );
            continue;
        };
        let t = &sc.targets[e];
        sensing_slots[e].push(s.n);
        let r: CMat = covariance(b, sb.as_ref());
        let dev = frobenius(&(&r - &r_d));
        if !within(dev, c3_bound) {
            push(
                "C3",
                format!(
                    "slot {} target {name}: ‖ΣW − R_d‖_F = {dev:.6} W > {c3_bound:.6} W",
                    s.n
                ),
            );
        }
        let dist = horizontal_distance(s.position, t.position);
        if !within(dist, t.hover_radius_m) {
            push(
                "C7",
                format!(
                    "slot {} target {name}: {dist:.3} m from the target > hover radius {} m",
                    s.n, t.hover_radius_m
                ),
            );
        }
        snr[e] += sensing_snr(
            s.position,
            t.position,
            h,
            m,
            sc.uav.antenna_spacing_wavelengths,
            t.rcs_m2,
            sc.beta0(),
            sc.sensing_noise_w(),
            &r,
        );
    }
    for (e, t) in sc.targets.iter().enumerate() {
        let th = sc.snr_threshold(e);
        if !within(th, snr[e]) {
            let got = if snr[e] > 0.0 {
                format!("{:.4} dB", lin_to_db(snr[e]))
            } else {
                "none (never sensed)".into()
            };
            push(
                "C4",
                format!("target {}: SNR {got} < {} dB", t.name, t.snr_min_db),
            );
        }
        if sensing_slots[e].len() as i64 > t.max_sensing_slots {
            push(
                "C6",
                format!(
                    "target {}: {} sensing slots > max_sensing_slots {}",
                    t.name,
                    sensing_slots[e].len(),
                    t.max_sensing_slots
                ),
            );
        }
    }
    // C5 on the plan's stated schedule: a slot claimed by two targets.
    let mut claimed = std::collections::HashMap::new();
    for ts in &plan.targets {
        for &n in &ts.sensing_slots {
            if let Some(other) = claimed.insert(n, ts.name.clone()) {
                if other != ts.name {
                    push(
                        "C5",
                        format!("slot {n} is listed as sensing both {other} and {}", ts.name),
                    );
                }
            }
        }
    }

    let total_tx: f64 = slot_tx.iter().sum::<f64>() / n_slots as f64;
    let total_prop: f64 = slot_prop.iter().sum::<f64>() / n_slots as f64;
    let avg = total_tx + total_prop;
    let bound = lower_bound(sc).lower_bound_w;
    let figures = Figures {
        average_power_w: avg,
        propulsion_power_w: total_prop,
        transmit_power_w: total_tx,
        energy_j: avg * sc.mission.duration_s,
        slot_transmit_w: slot_tx,
        slot_propulsion_w: slot_prop,
        rates_bps_hz: rates,
        snr,
        sensing_slots,
        lower_bound_w: bound,
        gap_to_bound: gap_to_bound(avg, bound),
    };
    let mismatches = compare_figures(plan, sc, &figures, &v);
    Ok(Evaluation {
        figures,
        violations: v,
        mismatches,
    })
}

/// Compares the plan's stated figures with the recomputed ones (1e-6 relative).
pub(crate) fn compare_figures(
    plan: &Plan,
    sc: &Scenario,
    f: &Figures,
    violations: &[Violation],
) -> Vec<String> {
    let mut out = Vec::new();
    fn cmp_into(out: &mut Vec<String>, what: String, stated: f64, actual: f64) {
        if !(stated - actual)
            .abs()
            .le(&(REL_TOL * actual.abs().max(1e-12)))
        {
            out.push(format!("{what}: stated {stated}, recomputed {actual}"));
        }
    }
    cmp_into(
        &mut out,
        "average_power_w".into(),
        plan.average_power_w,
        f.average_power_w,
    );
    cmp_into(
        &mut out,
        "propulsion_power_w".into(),
        plan.propulsion_power_w,
        f.propulsion_power_w,
    );
    cmp_into(
        &mut out,
        "transmit_power_w".into(),
        plan.transmit_power_w,
        f.transmit_power_w,
    );
    cmp_into(&mut out, "energy_j".into(), plan.energy_j, f.energy_j);
    // Optional when read (not in plan-format.md), checked when stated.
    if let Some(b) = plan.lower_bound_w {
        cmp_into(&mut out, "lower_bound_w".into(), b, f.lower_bound_w);
    }
    if let Some(g) = plan.gap_to_bound {
        cmp_into(&mut out, "gap_to_bound".into(), g, f.gap_to_bound);
    }
    for (i, s) in plan.slots.iter().enumerate() {
        cmp_into(
            &mut out,
            format!("slot {} transmit_power_w", s.n),
            s.transmit_power_w,
            f.slot_transmit_w[i],
        );
        cmp_into(
            &mut out,
            format!("slot {} propulsion_power_w", s.n),
            s.propulsion_power_w,
            f.slot_propulsion_w[i],
        );
    }
    if plan.users.len() != sc.k() {
        out.push(format!(
            "users: {} listed, the scenario has {}",
            plan.users.len(),
            sc.k()
        ));
    } else {
        for (i, u) in plan.users.iter().enumerate() {
            if u.name != sc.users[i].name {
                out.push(format!(
                    "users[{i}] is \"{}\", expected \"{}\"",
                    u.name, sc.users[i].name
                ));
            }
            cmp_into(
                &mut out,
                format!("user {} rate_bps_hz", u.name),
                u.rate_bps_hz,
                f.rates_bps_hz[i],
            );
        }
    }
    if plan.targets.len() != sc.e() {
        out.push(format!(
            "targets: {} listed, the scenario has {}",
            plan.targets.len(),
            sc.e()
        ));
    } else {
        for (i, t) in plan.targets.iter().enumerate() {
            if t.name != sc.targets[i].name {
                out.push(format!(
                    "targets[{i}] is \"{}\", expected \"{}\"",
                    t.name, sc.targets[i].name
                ));
            }
            cmp_into(
                &mut out,
                format!("target {} snr_db", t.name),
                t.snr_db,
                f.snr_db(i),
            );
            if t.sensing_slots != f.sensing_slots[i] {
                out.push(format!(
                    "target {} sensing_slots: stated {:?}, slots say {:?}",
                    t.name, t.sensing_slots, f.sensing_slots[i]
                ));
            }
        }
    }
    let feasible = violations.is_empty();
    if plan.feasible != feasible {
        out.push(format!(
            "feasible: stated {}, recomputed {feasible}",
            plan.feasible
        ));
    }
    if plan.violations.len() != violations.len() {
        out.push(format!(
            "violations: {} stated, {} recomputed",
            plan.violations.len(),
            violations.len()
        ));
    }
    if plan.scenario != sc.mission.name {
        out.push(format!(
            "scenario: plan is for \"{}\", this is \"{}\"",
            plan.scenario, sc.mission.name
        ));
    }
    // The origin anchors every waypoint on Earth (mission export); 1e-9
    // relative is a few mm, and survives a JSON round trip.
    let (po, so) = (&plan.origin, &sc.origin);
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    if !(same(po.lat_deg, so.lat_deg)
        && same(po.lon_deg, so.lon_deg)
        && same(po.alt_amsl_m, so.alt_amsl_m))
    {
        out.push(format!(
            "origin: plan {:?}, scenario {:?}",
            plan.origin, sc.origin
        ));
    }
    out
}

