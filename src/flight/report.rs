//! [`report`]: the flown track held against its plan, step by step — the
//! mission window, the targets' sensing time and SNR, the energy, the path
//! deviation and the schedule (see the module documentation of
//! [`crate::flight`] for what is compared and why).

use super::cause::{cause, Cause};
use super::track::{planned_path, segment_distance, speed, weights};
use super::{EnergyReport, FlightEnd, FlightReport, ReportConfig, TargetReport, TrackSample};
use crate::error::{Error, Result};
use crate::evaluate::beams::beams_of;
use crate::mission::built::Mission;
use crate::mission::segments::STATIONARY_M;
use crate::model::power::{hover_power, propulsion_power};
use crate::model::sensing::sensing_snr;
use crate::model::{covariance, horizontal_distance};
use crate::plan::{Plan, Slot, TargetSummary};
use crate::scenario::{lin_to_db, Scenario, Target};

/// The part of the track the slot model describes: past the TAKEOFF item
/// until the end of the recording.
struct Window<'t> {
    /// The samples of the window.
    samples: &'t [TrackSample],
    /// The time each sample stands for.
    weights: Vec<f64>,
    /// Track time of the window's start.
    start_s: f64,
    /// Track time of the window's end.
    end_s: f64,
    /// From the first sample to the window (takeoff and climb).
    takeoff_s: f64,
    /// Length of the window (0 when empty).
    flight_time_s: f64,
}

fn window<'t>(
    track: &'t [TrackSample],
    mission: &Mission,
    end: FlightEnd,
    cfg: &ReportConfig,
) -> Window<'t> {
    let takeoff = mission.takeoff_seq();
    let first_t = track.first().map_or(0.0, |s| s.time_s);
    let start_idx = track
        .iter()
        .position(|s| takeoff.is_none_or(|k| usize::from(s.item) > k));
    let last_t = track.last().map_or(0.0, |s| s.time_s);
    let end_s = end.time_s.unwrap_or(last_t).min(last_t.max(first_t));
    let (start_s, samples): (f64, &[TrackSample]) = match start_idx {
        Some(i) => {
            let stop = track[i..]
                .iter()
                .position(|s| s.time_s > end_s + 1e-9)
                .map_or(track.len(), |k| i + k);
            (track[i].time_s, &track[i..stop])
        }
        None => (last_t, &[]),
    };
    let flight_time_s = if samples.is_empty() {
        0.0
    } else {
        end_s - start_s
    };
    Window {
        weights: weights(samples, cfg.max_sample_s),
        samples,
        start_s,
        end_s,
        takeoff_s: start_s - first_t,
        flight_time_s,
    }
}

/// Gaps before the first leg: a takeoff away from q_I, and the climb.
fn start_gaps(plan: &Plan, track: &[TrackSample], takeoff_s: f64, gaps: &mut Vec<String>) {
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
}

/// One target: time at rest within its radius, and Γ_e (C4) with the flown
/// positions and the planned beams of its i-th sensing slot for the i-th δt.
fn target_report(
    plan: &Plan,
    mission: &Mission,
    scenario: Option<&Scenario>,
    win: &Window,
    cfg: &ReportConfig,
    t: &TargetSummary,
) -> Result<TargetReport> {
    let dt = plan.slot_s;
    let slots: Vec<&Slot> = t
        .sensing_slots
        .iter()
        .filter_map(|&n| plan.slots.get(n.wrapping_sub(1)))
        .collect();
    let hover = slots.first().map_or(plan.start, |s| s.position);
    let sc_target: Option<&Target> =
        scenario.and_then(|sc| sc.targets.iter().find(|x| x.name == t.name));
    let (centre, radius) = match sc_target {
        Some(x) => (x.position, x.hover_radius_m),
        None => (hover, mission.acceptance_radius_m.max(0.5)),
    };
    let mut sensed = 0.0;
    let mut gamma = 0.0;
    let planned_s = slots.len() as f64 * dt;
    for (s, &wi) in win.samples.iter().zip(&win.weights) {
        let q = [s.x_m, s.y_m];
        if !(s.speed_mps <= cfg.rest_speed_mps && horizontal_distance(q, centre) <= radius) {
            continue;
        }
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
    Ok(TargetReport {
        name: t.name.clone(),
        planned_s,
        sensed_s: sensed,
        centre,
        radius_m: radius,
        planned_snr_db: t.snr_db,
        flown_snr_db: sc_target.map(|_| lin_to_db(gamma)),
    })
}

/// The propulsion energy of the window against the plan's (needs the
/// scenario's rotor), and the gap if the time at rest differs from the
/// planned hovers.
fn energy_report(
    plan: &Plan,
    scenario: Option<&Scenario>,
    win: &Window,
    cfg: &ReportConfig,
    gaps: &mut Vec<String>,
) -> Option<EnergyReport> {
    let dt = plan.slot_s;
    let at_rest_s: f64 = win
        .samples
        .iter()
        .zip(&win.weights)
        .filter(|(s, _)| s.speed_mps <= cfg.rest_speed_mps)
        .map(|(_, &wi)| wi)
        .sum();
    let sc = scenario?;
    let rotor = &sc.uav.rotor;
    let flown_j: f64 = win
        .samples
        .iter()
        .zip(&win.weights)
        .map(|(s, &wi)| propulsion_power(rotor, s.speed_mps) * wi)
        .sum();
    let planned_j: f64 = plan
        .slots
        .iter()
        .map(|s| propulsion_power(rotor, speed(s.velocity)) * dt)
        .sum();
    let e = EnergyReport {
        flown_j,
        planned_j,
        takeoff_j: hover_power(rotor) * win.takeoff_s,
        at_rest_s,
    };
    let planned_rest: f64 = plan
        .slots
        .iter()
        .filter(|s| speed(s.velocity) * dt <= STATIONARY_M)
        .count() as f64
        * dt;
    let extra = at_rest_s - planned_rest;
    if extra.abs() > dt / 2.0 {
        gaps.push(format!(
            "{at_rest_s:.1} s at rest against {planned_rest:.1} s of planned hover: {:+.1} s at P(0) = {:.1} W is {:+.0} J of the {:+.0} J energy difference",
            extra,
            hover_power(rotor),
            extra * hover_power(rotor),
            e.flown_j - e.planned_j
        ));
    }
    Some(e)
}

/// The largest distance of a window sample from the planned path, and when.
fn path_deviation(plan: &Plan, win: &Window) -> (f64, f64) {
    let path = planned_path(plan);
    let (mut max_dev, mut max_dev_t) = (0.0f64, win.start_s);
    for s in win.samples {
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
    (max_dev, max_dev_t)
}

/// Per slot n whose item completed: the lag of that completion (the first
/// sample past the item) behind n·δt.
fn lags(plan: &Plan, mission: &Mission, win: &Window, end: FlightEnd) -> Vec<(usize, f64)> {
    let dt = plan.slot_s;
    let mut lags: Vec<(usize, f64)> = Vec::new();
    for n in 1..=plan.n_slots() {
        let Some(item) = mission.item_for_slot(n) else {
            continue;
        };
        // The last slot of the item completes when the item does.
        if mission.item_for_slot(n + 1) == Some(item) {
            continue;
        }
        if let Some(s) = win.samples.iter().find(|s| usize::from(s.item) > item) {
            lags.push((n, s.time_s - win.start_s - n as f64 * dt));
        } else if end.completed && n == plan.n_slots() {
            lags.push((n, win.end_s - win.start_s - n as f64 * dt));
        }
    }
    lags
}

/// Where the lag grew (by at least 5 % of δt), summed per cause, largest first.
fn lag_causes(plan: &Plan, lags: &[(usize, f64)]) -> Vec<(Cause, f64, Vec<String>)> {
    let dt = plan.slot_s;
    let mut by_cause: Vec<(Cause, f64, Vec<String>)> = Vec::new();
    let mut prev = (0usize, 0.0f64);
    for &(n, l) in lags {
        let (first, last, g) = (prev.0 + 1, n, l - prev.1);
        prev = (n, l);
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
    by_cause
}

/// The schedule: the largest lag (and after which slot), and the gaps that
/// say where the vehicle fell behind and why.
fn schedule(
    plan: &Plan,
    mission: &Mission,
    win: &Window,
    end: FlightEnd,
    gaps: &mut Vec<String>,
) -> (Option<usize>, f64) {
    let lags = lags(plan, mission, win, end);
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
    let by_cause = lag_causes(plan, &lags);
    if !by_cause.is_empty() && win.flight_time_s > 0.0 {
        let t_plan = plan.duration_s();
        let parts: Vec<String> = by_cause
            .iter()
            .map(|(c, g, slots)| format!("{} {g:+.1} s (slots {})", c.label(), slots.join(", ")))
            .collect();
        gaps.push(format!(
            "the window took {:+.1} s against T = {t_plan:.1} s; where the vehicle fell behind the slot schedule: {}",
            win.flight_time_s - t_plan,
            parts.join("; ")
        ));
        for (c, _, _) in &by_cause {
            gaps.push(format!("{}: {}", c.label(), c.explain()));
        }
    }
    (max_lag_slot, max_lag_s)
}

/// The gap that explains an energy difference of more than 1 %.
fn energy_gap(
    scenario: Option<&Scenario>,
    energy: Option<&EnergyReport>,
    flight_time_s: f64,
    t_plan: f64,
    gaps: &mut Vec<String>,
) {
    let big = energy.filter(|e| (e.flown_j - e.planned_j).abs() > 0.01 * e.planned_j);
    let (Some(e), Some(sc)) = (big, scenario) else {
        return;
    };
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
    let mut notes = Vec::new();
    let mut gaps = Vec::new();
    let win = window(track, mission, end, cfg);
    if win.samples.is_empty() {
        notes.push("the vehicle never got past the takeoff item: nothing to compare".into());
    }
    start_gaps(plan, track, win.takeoff_s, &mut gaps);

    let targets = plan
        .targets
        .iter()
        .map(|t| target_report(plan, mission, scenario, &win, cfg, t))
        .collect::<Result<Vec<_>>>()?;
    if scenario.is_none() {
        notes.push("without --scenario: sensing time is measured around the planned hover points within the acceptance radius; SNR and energy need the scenario".into());
    }
    for t in targets.iter().filter(|t| t.short()) {
        gaps.push(format!(
            "target {} was sensed {:.2} s of the planned {:.2} s: the vehicle was not at rest (≤ {} m/s) within {:.1} m of ({:.1}, {:.1}) long enough",
            t.name, t.sensed_s, t.planned_s, cfg.rest_speed_mps, t.radius_m, t.centre[0], t.centre[1]
        ));
    }

    let energy = energy_report(plan, scenario, &win, cfg, &mut gaps);
    let (max_dev, max_dev_t) = path_deviation(plan, &win);
    let (max_lag_slot, max_lag_s) = schedule(plan, mission, &win, end, &mut gaps);
    let t_plan = plan.duration_s();
    energy_gap(
        scenario,
        energy.as_ref(),
        win.flight_time_s,
        t_plan,
        &mut gaps,
    );

    Ok(FlightReport {
        completed: end.completed,
        samples: track.len(),
        takeoff_s: win.takeoff_s,
        flight_time_s: win.flight_time_s,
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
