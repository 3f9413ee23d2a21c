//! The planner on a small scenario built here: the dispatch, cancellation,
//! and the alternation's non-increasing objectives.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::Error;
use crate::observe::{CancelToken, Event, FnObserver, Phase, Silent};
use crate::optimize::heuristic::{heuristic_decision, Via};
use crate::optimize::p4::P4Options;
use crate::planner::alternation::alternating_optimisation;
use crate::planner::plan;
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// 16 slots of 1 s at 40 m: start (0, 0), end (80, 0), one target at
/// (40, 0) with hover radius 2 m, one user at (40, 30) asking 0.5 bps/Hz;
/// M = 4, v_max 15 m/s, a_max 5 m/s², the paper's rotor and channel.
fn small() -> Scenario {
    let text = r#"
[mission]
name = "small"
duration_s = 16.0
slot_s = 1.0
altitude_m = 40.0
start = [0.0, 0.0]
end = [80.0, 0.0]
start_at_rest = true
end_at_rest = true
[origin]
lat_deg = 49.573
lon_deg = 11.027
[uav]
v_max_mps = 15.0
a_max_mps2 = 5.0
antennas = 4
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
name = "u1"
position = [40.0, 30.0]
min_rate_bps_hz = 0.5
[[targets]]
name = "t1"
position = [40.0, 0.0]
rcs_m2 = 1.0
snr_min_db = 10.0
max_sensing_slots = 4
hover_radius_m = 2.0
"#;
    Scenario::from_toml_str(text, Path::new("small.toml")).expect("valid small scenario")
}

/// The cancelled solve's error.
fn is_cancelled(e: &Error) -> bool {
    matches!(e, Error::Cancelled)
}

#[test]
fn heuristic_scheme_plans_a_feasible_plan() {
    let sc = small();
    let p = plan(&sc, Scheme::Heuristic, &Silent).expect("heuristic plan");
    assert!(p.feasible, "{:?}", p.violations);
    assert_eq!(p.scheme, "heuristic");
    assert_eq!(p.slots.len(), 16);
    // Maximum-ratio beams, then P2: never worse.
    assert_eq!(p.iterations.len(), 2);
    assert!(p.iterations[1].objective_w <= p.iterations[0].objective_w);
}

#[test]
fn a_cancelled_observer_gets_no_plan() {
    let sc = small();
    let token = CancelToken::new();
    token.cancel();
    for scheme in [Scheme::Proposed, Scheme::Best, Scheme::Baseline1] {
        let e = plan(&sc, scheme, &token).expect_err("cancelled before the start");
        assert!(is_cancelled(&e), "{scheme}: {e}");
    }
}

#[test]
fn cancelling_during_the_alternation_stops_it() {
    // The token is cancelled when the first P2 of the alternation reports;
    // the next checkpoint (before round 1's P4) stops the solve.
    let sc = small();
    let token = CancelToken::new();
    let rounds = AtomicUsize::new(0);
    let obs = FnObserver::with_cancel(
        |e: &Event| {
            if matches!(e, Event::AlternationRound { .. }) {
                rounds.fetch_add(1, Ordering::SeqCst);
                token.cancel();
            }
        },
        token.clone(),
    );
    let e = plan(&sc, Scheme::Proposed, &obs).expect_err("cancelled mid-solve");
    assert!(is_cancelled(&e), "{e}");
    assert_eq!(rounds.load(Ordering::SeqCst), 1);
}

#[test]
fn alternation_objectives_do_not_increase_and_p4_reports_its_steps() {
    let sc = small();
    let init = heuristic_decision(&sc, Via::Targets).expect("heuristic");
    let p4_steps = AtomicUsize::new(0);
    let p4_rounds = AtomicUsize::new(0);
    let obs = FnObserver::new(|e: &Event| match e {
        Event::P4Step { .. } => {
            p4_steps.fetch_add(1, Ordering::SeqCst);
        }
        Event::AlternationRound {
            phase: Phase::P4, ..
        } => {
            p4_rounds.fetch_add(1, Ordering::SeqCst);
        }
        _ => {}
    });
    let run = alternating_optimisation(&sc, &init, Scheme::Proposed, &P4Options::default(), &obs)
        .expect("alternation");
    let objs: Vec<f64> = run.iterations.iter().map(|i| i.objective_w).collect();
    // The initial point, round 0's P2 and at least one P4.
    assert!(objs.len() >= 3, "{objs:?}");
    for w in objs.windows(2) {
        assert!(w[1] <= w[0], "objective went up: {objs:?}");
    }
    assert!(p4_rounds.load(Ordering::SeqCst) >= 1);
    assert!(p4_steps.load(Ordering::SeqCst) >= 1);
    // Every P4 step has a solver status in the report.
    assert!(run.report.solver_statuses.len() >= p4_steps.load(Ordering::SeqCst));
}

#[test]
fn a_plan_gives_back_its_decision() {
    // finish_plan writes the decision's slots; decision_of_plan reads them
    // back: the same positions, velocities, schedule and beams (to the
    // plan's f64 pairs, exactly).
    let sc = small();
    let d = heuristic_decision(&sc, Via::Targets).expect("heuristic");
    let (p, _) = crate::decision::finish_plan(&sc, "heuristic", &d).expect("plan");
    let back = crate::planner::common::decision_of_plan(&sc, &p).expect("decision");
    assert_eq!(back.positions, d.positions);
    assert_eq!(back.velocities, d.velocities);
    assert_eq!(back.sensing, d.sensing);
    assert_eq!(back.beams, d.beams);
    assert_eq!(back.sensing_beams, d.sensing_beams);
}

#[test]
fn a_path_too_long_through_the_centres_hovers_off_them() {
    // paper-fig3 with T = 41 s and hover discs of D = 10 m: through the
    // targets' centres the heuristic needs 42 slots (N = 41, and the bound
    // does not prove it infeasible). With each hover point moved toward its
    // neighbours by up to D − 1 m = 9 m, where one slot still meets C4 at
    // the largest scale (5.73 dB against 0 dB), the path fits: the
    // heuristic plans it, hovering off the centres and inside the discs,
    // and the plan is feasible; proposed plans from there.
    let mut sc = crate::scenario::bundled("paper-fig3");
    sc.mission.duration_s = 41.0;
    for t in &mut sc.targets {
        t.hover_radius_m = 10.0;
    }
    let h = plan(&sc, Scheme::Heuristic, &Silent).expect("heuristic plans it");
    assert!(h.feasible, "{:?}", h.violations);
    for (e, t) in h.targets.iter().enumerate() {
        for &n in &t.sensing_slots {
            let q = h.slots[n - 1].position;
            let r = crate::model::horizontal_distance(q, sc.targets[e].position);
            assert!(r > 1.0 && r <= 9.0 + 1e-9, "{}: {r} m off", t.name);
        }
    }
    let p = plan(&sc, Scheme::Proposed, &Silent).expect("proposed plans it");
    assert!(p.feasible && p.average_power_w <= h.average_power_w);
}
