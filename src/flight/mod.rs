//! A flown track held against its plan: the report of `isac-planner fly`.
//! No I/O: [`report`] takes the track (telemetry samples), the plan, the
//! mission that was flown and, optionally, the scenario.
//!
//! # What is compared, and the choices made
//!
//! - **The mission window.** The slot model starts at q_I already at the
//!   altitude H (q\[0\] = start, slot 1 flies from there). A real vehicle first
//!   takes off and climbs: that part is reported on its own (time, and energy
//!   at hover power as a lower bound) and left out of every comparison. The
//!   window starts at the first sample whose current item is past the TAKEOFF
//!   item and ends when the last item is reached (or at the last sample of an
//!   interrupted flight).
//! - **Sensing time** of target e: the time the vehicle spends *at rest*
//!   (horizontal speed ≤ [`ReportConfig::rest_speed_mps`], 0.5 m/s) within the
//!   hover radius D of the target (C7: |q − d_e| ≤ D in a sensing slot, whose
//!   v\[n\] = 0), within the window. Each sample counts for half the time to its
//!   neighbours (midpoint rule; a gap longer than 1 s counts 1 s at most).
//!   Planned: the target's sensing slots × δt. Without the scenario the target
//!   positions and radii are unknown: the centre is then the planned hover point
//!   (the sensing slots' q\[n−1\]) and the radius the mission's acceptance radius.
//! - **Sensing SNR** with the flown positions (C4, Γ_e = Σ_n c_e(q) aᴴ R\[n\] a
//!   with R\[n\] = Σ_k w_k w_kᴴ of the planned beams, [`sensing_snr`]): the
//!   at-rest-in-radius samples, in time order, are cut into pieces of δt; the
//!   i-th piece gets the beams of the target's i-th planned sensing slot, and
//!   each sample adds its SNR at the flown position and altitude times the
//!   fraction of δt it stands for (the echo accumulates over the dwell, so a
//!   slot's full contribution needs the full δt at rest). A planned slot
//!   without samples contributes nothing (the vehicle was not there to sense);
//!   time beyond the planned slots adds nothing (no beams were planned for
//!   it). Needs the scenario (RCS, β₀, σ_e², M, antenna spacing).
//! - **Flight time** of the window versus T = N·δt.
//! - **Energy**: Σ P(|v|)·Δt over the window with Zeng's P(V)
//!   ([`propulsion_power`], horizontal speed of the telemetry) versus the plan's
//!   propulsion energy Σ_n P(|v\[n\]|)·δt. Needs the scenario's rotor.
//! - **Path deviation**: the largest horizontal distance between a sample of
//!   the window and the planned path, the polyline q\[0\], q\[1\], …, q\[N\].
//! - **Gaps**: the report explains where the flight departs from the plan —
//!   time spent in takeoff, a start away from q_I, and where the vehicle fell
//!   behind the planned schedule (per slot: the time the slot's mission item
//!   completed versus n·δt), with the reason the slot model does not see
//!   (acceleration from rest, braking for a hover, the hover's arrival
//!   condition, slower cruise).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::evaluate::beams_of;
use crate::mission::Mission;
use crate::model::power::{hover_power, propulsion_power};
use crate::model::sensing::sensing_snr;
use crate::model::{covariance, horizontal_distance};
use crate::plan::Plan;
use crate::scenario::{lin_to_db, Scenario};

/// One row of the track CSV (`shared/spec/cli.md`): header
/// `time_s,lat,lon,alt_m,x_m,y_m,speed_mps,item`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackSample {
    /// Seconds since the mission start command, in the vehicle's clock
    /// (`time_boot_ms`), so a simulator running faster than real time is
    /// measured in its own time.
    pub time_s: f64,
    pub lat: f64,
    pub lon: f64,
    /// Altitude above home (GLOBAL_POSITION_INT.relative_alt), the frame of H.
    pub alt_m: f64,
    /// East of the plan's origin, m.
    pub x_m: f64,
    /// North of the plan's origin, m.
    pub y_m: f64,
    /// Horizontal ground speed, m/s.
    pub speed_mps: f64,
    /// The mission's current sequence number (MISSION_CURRENT).
    pub item: u16,
}

/// Thresholds of the comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReportConfig {
    /// At rest: horizontal speed at most this (m/s).
    pub rest_speed_mps: f64,
    /// Longest time one sample may stand for (s): telemetry gaps count no more.
    pub max_sample_s: f64,
}

impl Default for ReportConfig {
    fn default() -> Self {
        Self {
            rest_speed_mps: 0.5,
            max_sample_s: 1.0,
        }
    }
}

/// What happened at the end of the recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightEnd {
    /// The last item was reached.
    pub completed: bool,
    /// When (track time); None: use the last sample.
    pub time_s: Option<f64>,
}

/// One target's part of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetReport {
    pub name: String,
    /// Planned sensing slots × δt.
    pub planned_s: f64,
    /// Time at rest within the radius.
    pub sensed_s: f64,
    /// The centre used (target position, or planned hover point).
    pub centre: [f64; 2],
    pub radius_m: f64,
    /// Planned Γ_e in dB (plan.json).
    pub planned_snr_db: f64,
    /// Γ_e with the flown positions and the planned beams, dB (needs the scenario).
    pub flown_snr_db: Option<f64>,
}

impl TargetReport {
    /// Less sensing time than planned.
    pub fn short(&self) -> bool {
        self.sensed_s + 1e-9 < self.planned_s
    }
}

/// Energy of the window versus the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyReport {
    pub flown_j: f64,
    pub planned_j: f64,
    /// Takeoff and climb at hover power (a lower bound: climbing costs more).
    pub takeoff_j: f64,
    /// Time at rest in the window and its energy at P(0).
    pub at_rest_s: f64,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightReport {
    pub completed: bool,
    /// Samples in the track.
    pub samples: usize,
    /// From the first sample to the start of the window (takeoff and climb).
    pub takeoff_s: f64,
    /// Length of the window.
    pub flight_time_s: f64,
    /// T = N·δt.
    pub planned_time_s: f64,
    pub targets: Vec<TargetReport>,
    pub energy: Option<EnergyReport>,
    /// Largest distance from the planned path, m, and when.
    pub max_deviation_m: f64,
    pub max_deviation_at_s: f64,
    /// Largest lag behind the planned schedule, s, and after which slot.
    pub max_lag_s: f64,
    pub max_lag_slot: Option<usize>,
    /// Explanations of the differences.
    pub gaps: Vec<String>,
    /// What could not be compared and why.
    pub notes: Vec<String>,
}

impl FlightReport {
    /// The targets that got less sensing time than planned.
    pub fn short_targets(&self) -> Vec<&TargetReport> {
        self.targets.iter().filter(|t| t.short()).collect()
    }

    /// Relative difference of the flight time from T.
    pub fn time_error(&self) -> f64 {
        (self.flight_time_s - self.planned_time_s) / self.planned_time_s
    }
}

impl std::fmt::Display for FlightReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "flight {} ({} samples); takeoff and climb {:.1} s (not in the plan)",
            if self.completed {
                "completed"
            } else {
                "INTERRUPTED"
            },
            self.samples,
            self.takeoff_s
        )?;
        writeln!(
            f,
            "  flight time {:.1} s vs T = {:.1} s ({:+.1} %)",
            self.flight_time_s,
            self.planned_time_s,
            100.0 * self.time_error()
        )?;
        for t in &self.targets {
            write!(
                f,
                "  target {}: at rest within {:.1} m for {:.2} s vs {:.2} s planned{}",
                t.name,
                t.radius_m,
                t.sensed_s,
                t.planned_s,
                if t.short() { " — SHORT" } else { "" }
            )?;
            match t.flown_snr_db {
                Some(db) => writeln!(
                    f,
                    "; SNR {:.3} dB flown vs {:.3} dB planned",
                    db, t.planned_snr_db
                )?,
                None => writeln!(f)?,
            }
        }
        if let Some(e) = &self.energy {
            writeln!(
                f,
                "  propulsion energy {:.1} J flown vs {:.1} J planned ({:+.1} %); takeoff ≥ {:.1} J not in the plan; {:.1} s at rest",
                e.flown_j,
                e.planned_j,
                100.0 * (e.flown_j - e.planned_j) / e.planned_j,
                e.takeoff_j,
                e.at_rest_s
            )?;
        }
        writeln!(
            f,
            "  largest distance from the planned path {:.2} m (at {:.1} s); largest lag behind the schedule {:.2} s{}",
            self.max_deviation_m,
            self.max_deviation_at_s,
            self.max_lag_s,
            self.max_lag_slot
                .map_or(String::new(), |n| format!(" (after slot {n})"))
        )?;
        for g in &self.gaps {
            writeln!(f, "  gap: {g}")?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}

/// The duration each sample stands for (midpoint rule, capped).
fn weights(track: &[TrackSample], cap: f64) -> Vec<f64> {
    let n = track.len();
    (0..n)
        .map(|i| {
            let prev = if i > 0 {
                (track[i].time_s - track[i - 1].time_s).clamp(0.0, cap)
            } else {
                0.0
            };
            let next = if i + 1 < n {
                (track[i + 1].time_s - track[i].time_s).clamp(0.0, cap)
            } else {
                0.0
            };
            0.5 * (prev + next)
        })
        .collect()
}

/// Distance from p to the segment a–b.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    horizontal_distance(p, [a[0] + t * d[0], a[1] + t * d[1]])
}

/// The planned path q\[0\], …, q\[N\].
fn planned_path(plan: &Plan) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = plan.slots.iter().map(|s| s.position).collect();
    p.push(plan.end);
    p
}

fn speed(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// Holds `track` against `plan` (flown as `mission`); `scenario` adds the
/// targets' positions and radii, the SNR and the energy.
pub fn report(
    plan: &Plan,
    mission: &Mission,
    scenario: Option<&Scenario>,
    track: &[TrackSample],
    end: FlightEnd,
    cfg: &ReportConfig,
) -> Result<FlightReport> {
    if plan.slots.is_empty() {
        return Err(Error::BadInput("the plan has no slots".into()));
    }
    let dt = plan.slot_s;
    let t_plan = plan.duration_s();
    let mut notes = Vec::new();
    let mut gaps = Vec::new();
    let takeoff = mission.takeoff_seq();
    let first_t = track.first().map_or(0.0, |s| s.time_s);
    let start_idx = track
        .iter()
        .position(|s| takeoff.is_none_or(|k| usize::from(s.item) > k));
    let last_t = track.last().map_or(0.0, |s| s.time_s);
    let end_t = end.time_s.unwrap_or(last_t).min(last_t.max(first_t));
    let (win_start, window): (f64, &[TrackSample]) = match start_idx {
        Some(i) => {
            let stop = track[i..]
                .iter()
                .position(|s| s.time_s > end_t + 1e-9)
                .map_or(track.len(), |k| i + k);
            (track[i].time_s, &track[i..stop])
        }
        None => (last_t, &[]),
    };
    if window.is_empty() {
        notes.push("the vehicle never got past the takeoff item: nothing to compare".into());
    }
    let takeoff_s = win_start - first_t;
    let flight_time_s = if window.is_empty() {
        0.0
    } else {
        end_t - win_start
    };
    let w = weights(window, cfg.max_sample_s);

    // Start offset.
    if let Some(s0) = track.first() {
        let off = horizontal_distance([s0.x_m, s0.y_m], plan.start);
        if off > 5.0 {
            gaps.push(format!(
                "the vehicle took off {off:.1} m from the plan's start q_I = ({:.1}, {:.1}); the first leg was flown from there",
                plan.start[0], plan.start[1]
            ));
        }
    }
    if takeoff_s > 0.0 {
        gaps.push(format!(
            "takeoff and climb to {:.0} m took {takeoff_s:.1} s before the first leg: the slot model starts at q_I already at altitude, so this time (and its energy) is outside the comparison",
            plan.altitude_m
        ));
    }

    // Targets.
    let mut targets = Vec::new();
    for t in &plan.targets {
        let slots: Vec<&crate::plan::Slot> = t
            .sensing_slots
            .iter()
            .filter_map(|&n| plan.slots.get(n.wrapping_sub(1)))
            .collect();
        let hover = slots.first().map_or(plan.start, |s| s.position);
        let sc_target = scenario.and_then(|sc| sc.targets.iter().find(|x| x.name == t.name));
        let (centre, radius) = match sc_target {
            Some(x) => (x.position, x.hover_radius_m),
            None => (hover, mission.acceptance_radius_m.max(0.5)),
        };
        let mut sensed = 0.0;
        let mut gamma = 0.0;
        let planned_s = slots.len() as f64 * dt;
        for (s, &wi) in window.iter().zip(&w) {
            let q = [s.x_m, s.y_m];
            if s.speed_mps <= cfg.rest_speed_mps && horizontal_distance(q, centre) <= radius {
                // The part of this sample's time that still has planned beams.
                let take = wi.min(planned_s - sensed).max(0.0);
                let k = ((sensed + 1e-9) / dt).floor() as usize;
                sensed += wi;
                if take <= 0.0 {
                    continue;
                }
                if let (Some(sc), Some(x), Some(slot)) = (scenario, sc_target, slots.get(k)) {
                    let (b, sb) = beams_of(slot, sc.k(), sc.m())?;
                    let r = covariance(&b, sb.as_ref());
                    let snr = sensing_snr(
                        q,
                        x.position,
                        s.alt_m.max(0.1),
                        sc.m(),
                        sc.uav.antenna_spacing_wavelengths,
                        x.rcs_m2,
                        sc.beta0(),
                        sc.sensing_noise_w(),
                        &r,
                    );
                    gamma += snr * take / dt;
                }
            }
        }
        let flown_snr_db = sc_target.map(|_| lin_to_db(gamma));
        targets.push(TargetReport {
            name: t.name.clone(),
            planned_s,
            sensed_s: sensed,
            centre,
            radius_m: radius,
            planned_snr_db: t.snr_db,
            flown_snr_db,
        });
    }
    if scenario.is_none() {
        notes.push("without --scenario: sensing time is measured around the planned hover points within the acceptance radius; SNR and energy need the scenario".into());
    }
    for t in targets.iter().filter(|t| t.short()) {
        gaps.push(format!(
            "target {} was sensed {:.2} s of the planned {:.2} s: the vehicle was not at rest (≤ {} m/s) within {:.1} m of ({:.1}, {:.1}) long enough",
            t.name, t.sensed_s, t.planned_s, cfg.rest_speed_mps, t.radius_m, t.centre[0], t.centre[1]
        ));
    }

    // Energy.
    let at_rest_s: f64 = window
        .iter()
        .zip(&w)
        .filter(|(s, _)| s.speed_mps <= cfg.rest_speed_mps)
        .map(|(_, &wi)| wi)
        .sum();
    let energy = scenario.map(|sc| {
        let rotor = &sc.uav.rotor;
        let flown_j: f64 = window
            .iter()
            .zip(&w)
            .map(|(s, &wi)| propulsion_power(rotor, s.speed_mps) * wi)
            .sum();
        let planned_j: f64 = plan
            .slots
            .iter()
            .map(|s| propulsion_power(rotor, speed(s.velocity)) * dt)
            .sum();
        EnergyReport {
            flown_j,
            planned_j,
            takeoff_j: hover_power(rotor) * takeoff_s,
            at_rest_s,
        }
    });
    let planned_rest: f64 = plan
        .slots
        .iter()
        .filter(|s| speed(s.velocity) * dt <= crate::mission::STATIONARY_M)
        .count() as f64
        * dt;
    if let (Some(e), Some(sc)) = (&energy, scenario) {
        let extra = at_rest_s - planned_rest;
        if extra.abs() > dt / 2.0 {
            gaps.push(format!(
                "{at_rest_s:.1} s at rest against {planned_rest:.1} s of planned hover: {:+.1} s at P(0) = {:.1} W is {:+.0} J of the {:+.0} J energy difference",
                extra,
                hover_power(&sc.uav.rotor),
                extra * hover_power(&sc.uav.rotor),
                e.flown_j - e.planned_j
            ));
        }
    }

    // Path deviation.
    let path = planned_path(plan);
    let (mut max_dev, mut max_dev_t) = (0.0f64, win_start);
    for s in window {
        let q = [s.x_m, s.y_m];
        let d = path
            .windows(2)
            .map(|ab| segment_distance(q, ab[0], ab[1]))
            .fold(f64::INFINITY, f64::min);
        if d > max_dev {
            max_dev = d;
            max_dev_t = s.time_s;
        }
    }

    // Schedule: when each slot's item completed (the first sample past it).
    let mut lags: Vec<(usize, f64)> = Vec::new();
    for n in 1..=plan.n_slots() {
        let Some(item) = mission.item_for_slot(n) else {
            continue;
        };
        // The last slot of the item completes when the item does.
        if mission.item_for_slot(n + 1) == Some(item) {
            continue;
        }
        if let Some(s) = window.iter().find(|s| usize::from(s.item) > item) {
            lags.push((n, s.time_s - win_start - n as f64 * dt));
        } else if end.completed && n == plan.n_slots() {
            lags.push((n, end_t - win_start - n as f64 * dt));
        }
    }
    let (max_lag_slot, max_lag_s) =
        lags.iter()
            .copied()
            .fold((None, 0.0f64), |(ns, best), (n, l)| {
                if l > best {
                    (Some(n), l)
                } else {
                    (ns, best)
                }
            });
    // Where the lag grew, and why.
    let mut growth: Vec<(usize, usize, f64)> = Vec::new();
    let mut prev = (0usize, 0.0f64);
    for &(n, l) in &lags {
        growth.push((prev.0 + 1, n, l - prev.1));
        prev = (n, l);
    }
    let mut by_cause: Vec<(Cause, f64, Vec<String>)> = Vec::new();
    for &(first, last, g) in &growth {
        if g < 0.05 * dt {
            continue;
        }
        let c = cause(plan, first, last);
        let name = if first == last {
            format!("{first}")
        } else {
            format!("{first}–{last}")
        };
        match by_cause.iter_mut().find(|x| x.0 == c) {
            Some(x) => {
                x.1 += g;
                x.2.push(name);
            }
            None => by_cause.push((c, g, vec![name])),
        }
    }
    by_cause.sort_by(|a, b| b.1.total_cmp(&a.1));
    if !by_cause.is_empty() && flight_time_s > 0.0 {
        let parts: Vec<String> = by_cause
            .iter()
            .map(|(c, g, slots)| format!("{} {g:+.1} s (slots {})", c.label(), slots.join(", ")))
            .collect();
        gaps.push(format!(
            "the window took {:+.1} s against T = {t_plan:.1} s; where the vehicle fell behind the slot schedule: {}",
            flight_time_s - t_plan,
            parts.join("; ")
        ));
        for (c, _, _) in &by_cause {
            gaps.push(format!("{}: {}", c.label(), c.explain()));
        }
    }
    if let Some(e) = energy.filter(|e| (e.flown_j - e.planned_j).abs() > 0.01 * e.planned_j) {
        if let Some(sc) = scenario {
            let rotor = &sc.uav.rotor;
            let extra_t = flight_time_s - t_plan;
            gaps.push(format!(
                "energy {:+.0} J ({:+.1} %): mostly the {extra_t:+.1} s of extra flight, flown at low speed while accelerating and braking, where P(V) is highest (P(0) = {:.1} W, P(5 m/s) = {:.1} W, P(10 m/s) = {:.1} W)",
                e.flown_j - e.planned_j,
                100.0 * (e.flown_j - e.planned_j) / e.planned_j,
                hover_power(rotor),
                propulsion_power(rotor, 5.0),
                propulsion_power(rotor, 10.0)
            ));
        }
    }

    Ok(FlightReport {
        completed: end.completed,
        samples: track.len(),
        takeoff_s,
        flight_time_s,
        planned_time_s: t_plan,
        targets,
        energy,
        max_deviation_m: max_dev,
        max_deviation_at_s: max_dev_t,
        max_lag_s,
        max_lag_slot,
        gaps,
        notes,
    })
}

/// Why a slot takes longer in flight than in the slot model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cause {
    Accelerating,
    Braking,
    Hover,
    SpeedChange,
    Cruise,
}

impl Cause {
    fn label(self) -> &'static str {
        match self {
            Cause::Accelerating => "accelerating from rest",
            Cause::Braking => "braking to rest",
            Cause::Hover => "hovers",
            Cause::SpeedChange => "speed changes",
            Cause::Cruise => "cruise",
        }
    }

    fn explain(self) -> &'static str {
        match self {
            Cause::Accelerating => "the slot model flies |v[n]| from the first instant of the slot (C9 bounds |v[n+1] − v[n]| ≤ a_max·δt between slots, not the change within one), a vehicle limited to a_max needs |v|/a_max to get there and covers half the distance meanwhile",
            Cause::Braking => "the slot model stops at a slot boundary; the vehicle brakes at most at a_max before it and must be at rest within the acceptance radius before the next item starts",
            Cause::Hover => "a hover (LOITER_TIME) starts only once the vehicle is at rest within the acceptance radius, then lasts its full time",
            Cause::SpeedChange => "the slot model changes speed at the slot boundary, the vehicle at a_max",
            Cause::Cruise => "legs flown slower than planned (corners between legs, tracking)",
        }
    }
}

/// The cause for slots first..=last (1-based).
fn cause(plan: &Plan, first: usize, last: usize) -> Cause {
    let v = |n: usize| {
        n.checked_sub(1)
            .and_then(|i| plan.slots.get(i))
            .map_or(0.0, |s| speed(s.velocity))
    };
    if (first..=last).any(|n| v(n) == 0.0) {
        return Cause::Hover;
    }
    let (before, now, after) = (v(first - 1), v(last), v(last + 1));
    if before == 0.0 || (first..=last).any(|n| v(n - 1) == 0.0) {
        Cause::Accelerating
    } else if after == 0.0 || last == plan.n_slots() {
        Cause::Braking
    } else if (now - before).abs() > 0.5 {
        Cause::SpeedChange
    } else {
        // The slot right after a start from rest still accelerates.
        if first >= 2 && v(first - 2) == 0.0 {
            Cause::Accelerating
        } else if v(last + 2) == 0.0 && last + 2 <= plan.n_slots() {
            Cause::Braking
        } else {
            Cause::Cruise
        }
    }
}

#[cfg(test)]
mod tests;
