//! Synthetic tracks of the paper-fig3 heuristic plan (T = 55 s, δt = 1 s,
//! t1 hovered in slot 16 at (150, 150), t2 in slot 39 at (350, 150), H = 40 m).

use super::track::speed;
use super::*;
use crate::decision::finish_plan;
use crate::mission::Mission;
use crate::mission::{build_mission, Autopilot, MissionOptions};
use crate::optimize::heuristic::{heuristic_decision, Via};
use crate::plan::Plan;
use crate::scenario::{lin_to_db, Scenario};

fn fig3() -> (Scenario, Plan, Mission) {
    let text = include_str!("../../missions/paper-fig3.toml");
    let sc = Scenario::from_toml_str(text, std::path::Path::new("paper-fig3.toml")).unwrap();
    let d = heuristic_decision(&sc, Via::Targets).unwrap();
    let (plan, _) = finish_plan(&sc, "heuristic", &d).unwrap();
    let m = build_mission(&plan, &MissionOptions::for_autopilot(Autopilot::Ardupilot)).unwrap();
    (sc, plan, m)
}

/// A vehicle that flies the slot model exactly, sampled at 10 Hz, after a
/// vertical takeoff of `takeoff_s` at q_I; `offset` is added to every position
/// of the mission window.
fn perfect_track(plan: &Plan, m: &Mission, takeoff_s: f64, offset: [f64; 2]) -> Vec<TrackSample> {
    let k = m.takeoff_seq().unwrap() as u16;
    let mut v = Vec::new();
    let steps = (takeoff_s * 10.0).round() as usize;
    for i in 0..steps {
        let t = i as f64 * 0.1;
        v.push(sample(t, plan.start, 40.0 * t / takeoff_s, 0.0, k));
    }
    let n_slots = plan.n_slots();
    for i in 0..=(n_slots * 10) {
        let tau = i as f64 * 0.1;
        let n = ((tau / plan.slot_s).floor() as usize + 1).min(n_slots);
        let s = &plan.slots[n - 1];
        let dt_in = tau - (n - 1) as f64 * plan.slot_s;
        let q = [
            s.position[0] + s.velocity[0] * dt_in + offset[0],
            s.position[1] + s.velocity[1] * dt_in + offset[1],
        ];
        let item = m.item_for_slot(n).unwrap() as u16;
        v.push(sample(takeoff_s + tau, q, 40.0, speed(s.velocity), item));
    }
    v
}

fn sample(t: f64, q: [f64; 2], alt: f64, spd: f64, item: u16) -> TrackSample {
    TrackSample {
        time_s: t,
        lat: 0.0,
        lon: 0.0,
        alt_m: alt,
        x_m: q[0],
        y_m: q[1],
        speed_mps: spd,
        item,
    }
}

fn done(t: f64) -> FlightEnd {
    FlightEnd {
        completed: true,
        time_s: Some(t),
    }
}

#[test]
fn perfect_flight_matches_the_plan() {
    let (sc, plan, m) = fig3();
    let track = perfect_track(&plan, &m, 0.0, [0.0, 0.0]);
    let r = report(
        &plan,
        &m,
        Some(&sc),
        &track,
        done(55.0),
        &ReportConfig::default(),
    )
    .unwrap();
    // Window = the whole track: 0 .. 55 s.
    assert!((r.flight_time_s - 55.0).abs() < 1e-9);
    assert_eq!(r.takeoff_s, 0.0);
    // Each target: 10 samples at rest (t = 15.0 .. 15.9) of 0.1 s = 1.0 s planned.
    for t in &r.targets {
        assert!((t.sensed_s - 1.0).abs() < 1e-9, "{t:?}");
        assert!(!t.short());
        // Hovering exactly over the target at H = 40 with the planned beams:
        // the planned Γ (6.686 dB, model::sensing's hand value for R_d).
        let db = t.flown_snr_db.unwrap();
        assert!(
            (db - t.planned_snr_db).abs() < 1e-6,
            "{db} vs {}",
            t.planned_snr_db
        );
        assert!((db - 6.686).abs() < 1e-3);
    }
    // On the path everywhere; never late.
    assert!(r.max_deviation_m < 1e-9, "{}", r.max_deviation_m);
    assert!(r.max_lag_s < 1e-6, "{}", r.max_lag_s);
    // Energy: Σ P(|v|)·Δt with the midpoint weights: the first and last samples
    // count 0.05 s each instead of the slot model's piecewise-constant speeds at
    // the 550 sample points, so within 0.1 % of the plan's 7139.8 J.
    let e = r.energy.unwrap();
    let planned = plan.propulsion_power_w * 55.0;
    assert!((e.planned_j - planned).abs() < 1e-6 * planned);
    assert!(
        ((e.flown_j - e.planned_j) / e.planned_j).abs() < 1e-3,
        "{e:?}"
    );
    assert!(r.short_targets().is_empty());
    assert!(r.gaps.is_empty(), "{:?}", r.gaps);
}

#[test]
fn takeoff_is_reported_and_left_out() {
    let (sc, plan, m) = fig3();
    let track = perfect_track(&plan, &m, 16.0, [0.0, 0.0]);
    let r = report(
        &plan,
        &m,
        Some(&sc),
        &track,
        done(71.0),
        &ReportConfig::default(),
    )
    .unwrap();
    assert!((r.takeoff_s - 16.0).abs() < 1e-9);
    assert!((r.flight_time_s - 55.0).abs() < 1e-9);
    // Takeoff energy at hover power: 16 s × 168.6 W = 2697.6 J.
    assert!((r.energy.unwrap().takeoff_j - 2697.6).abs() < 1e-6);
    assert!(r
        .gaps
        .iter()
        .any(|g| g.contains("takeoff and climb to 40 m took 16.0 s")));
}

#[test]
fn offset_track_deviation_and_lower_snr() {
    let (sc, plan, m) = fig3();
    // 3 m east everywhere: the path is 3 m away at most (3 m along the east-west
    // legs, 3/√2 = 2.12 m on the diagonals), and the hover is still within the
    // 5 m radius, but off the nadir: SNR lower than planned.
    let track = perfect_track(&plan, &m, 0.0, [3.0, 0.0]);
    let r = report(
        &plan,
        &m,
        Some(&sc),
        &track,
        done(55.0),
        &ReportConfig::default(),
    )
    .unwrap();
    assert!(
        (r.max_deviation_m - 3.0).abs() < 1e-6,
        "{}",
        r.max_deviation_m
    );
    for t in &r.targets {
        assert!((t.sensed_s - 1.0).abs() < 1e-9);
        assert!(t.flown_snr_db.unwrap() < t.planned_snr_db);
    }
    // 6 m east: outside the 5 m radius, never sensed.
    let track = perfect_track(&plan, &m, 0.0, [6.0, 0.0]);
    let r = report(
        &plan,
        &m,
        Some(&sc),
        &track,
        done(55.0),
        &ReportConfig::default(),
    )
    .unwrap();
    assert_eq!(r.short_targets().len(), 2);
    for t in &r.targets {
        assert_eq!(t.sensed_s, 0.0);
        assert_eq!(t.flown_snr_db, Some(lin_to_db(0.0)));
    }
    assert!(r
        .gaps
        .iter()
        .any(|g| g.contains("target t1 was sensed 0.00 s of the planned 1.00 s")));
}

#[test]
fn short_hover_is_short_and_late_slots_are_explained() {
    let (sc, plan, m) = fig3();
    let mut track = perfect_track(&plan, &m, 0.0, [0.0, 0.0]);
    // t1's hover (t = 15.0 .. 15.9) interrupted: moving at 1 m/s from 15.5 s.
    for s in track
        .iter_mut()
        .filter(|s| s.time_s > 15.45 && s.time_s < 16.0)
    {
        s.speed_mps = 1.0;
    }
    // And the vehicle late: every sample from 40 s on is 2 s later.
    for s in track.iter_mut().filter(|s| s.time_s >= 40.0) {
        s.time_s += 2.0;
    }
    let r = report(
        &plan,
        &m,
        Some(&sc),
        &track,
        done(57.0),
        &ReportConfig::default(),
    )
    .unwrap();
    let t1 = &r.targets[0];
    // Samples 15.0 .. 15.4 at rest: 5 × 0.1 = 0.5 s.
    assert!((t1.sensed_s - 0.5).abs() < 1e-9, "{t1:?}");
    assert!(t1.short());
    assert!(!r.targets[1].short());
    // Half the hover's beams: Γ = half the planned, −3.01 dB.
    assert!((t1.flown_snr_db.unwrap() - (t1.planned_snr_db - 3.0103)).abs() < 1e-3);
    assert!((r.flight_time_s - 57.0).abs() < 1e-9);
    // The lag appeared at slot 40 (first slot after the hover over t2, which
    // accelerates from rest).
    assert!((r.max_lag_s - 2.0).abs() < 1e-6, "{}", r.max_lag_s);
    assert!(
        r.gaps
            .iter()
            .any(|g| g.contains("accelerating from rest +2.0 s (slots 40)")),
        "{:?}",
        r.gaps
    );
    assert!(r
        .gaps
        .iter()
        .any(|g| g.starts_with("accelerating from rest: the slot model flies")));
}

#[test]
fn without_scenario_uses_the_hover_points() {
    let (_, plan, m) = fig3();
    let track = perfect_track(&plan, &m, 0.0, [0.0, 0.0]);
    let r = report(
        &plan,
        &m,
        None,
        &track,
        done(55.0),
        &ReportConfig::default(),
    )
    .unwrap();
    assert!(r.energy.is_none());
    for t in &r.targets {
        assert!((t.sensed_s - 1.0).abs() < 1e-9);
        assert_eq!(t.radius_m, 1.0); // the mission's acceptance radius
        assert_eq!(t.flown_snr_db, None);
    }
    assert!(r.notes.iter().any(|n| n.contains("without --scenario")));
}

#[test]
fn interrupted_and_empty_tracks_do_not_panic() {
    let (sc, plan, m) = fig3();
    let cfg = ReportConfig::default();
    let end = FlightEnd {
        completed: false,
        time_s: None,
    };
    let r = report(&plan, &m, Some(&sc), &[], end, &cfg).unwrap();
    assert_eq!(r.flight_time_s, 0.0);
    assert_eq!(r.short_targets().len(), 2);
    let track = perfect_track(&plan, &m, 5.0, [0.0, 0.0]);
    let r = report(&plan, &m, Some(&sc), &track[..40], end, &cfg).unwrap();
    // Still climbing at the last sample (3.9 s): no window.
    assert!(!r.completed);
    assert_eq!(r.flight_time_s, 0.0);
    let r = report(&plan, &m, Some(&sc), &track[..300], end, &cfg).unwrap();
    // 5 s takeoff, window 5.0 .. 29.9 s: t1 sensed, t2 not yet.
    assert!((r.flight_time_s - 24.9).abs() < 1e-9);
    assert!(!r.targets[0].short() && r.targets[1].short());
    assert!(format!("{r}").contains("INTERRUPTED"));
}

#[test]
fn start_away_from_q_i_is_a_gap() {
    let (sc, plan, m) = fig3();
    // The whole flight 20 m north of the plan: took off 20 m from q_I, the
    // path 20 m away, neither target within 5 m.
    let track = perfect_track(&plan, &m, 0.0, [0.0, 20.0]);
    let r = report(
        &plan,
        &m,
        Some(&sc),
        &track,
        done(55.0),
        &ReportConfig::default(),
    )
    .unwrap();
    assert!(
        r.gaps
            .iter()
            .any(|g| g.starts_with("the vehicle took off 20.0 m from the plan's start")),
        "{:?}",
        r.gaps
    );
    assert!((r.max_deviation_m - 20.0).abs() < 1e-6);
    assert_eq!(r.short_targets().len(), 2);
}
