//! Checks of the certified lower bound (`crate::bound`) against real plans:
//! brute force on tiny scenarios and the heuristic planner. Every plan here is
//! built with `finish_plan`, so the exact evaluator certifies that it is
//! feasible before its average power is compared with the bound.

use std::path::Path;

use proptest::prelude::*;

use crate::bound::lower_bound;
use crate::decision::{finish_plan, Decision};
use crate::model::power::propulsion_power;
use crate::optimize::heuristic::{heuristic_beams, heuristic_decision, Trajectory, Via};
use crate::scenario::Scenario;

/// A scenario on the x axis (y = 0): start, one target with hover radius 2 m,
/// end; one user beside the target asking 0.1 bps/Hz; v_max 15 m/s,
/// a_max 5 m/s², δt = 1 s, the paper's rotor, channel and sensing values.
#[allow(clippy::too_many_arguments)]
fn line_scenario(
    n: usize,
    start: f64,
    target: f64,
    end: f64,
    snr_db: f64,
    start_at_rest: bool,
    end_at_rest: bool,
) -> Scenario {
    let text = format!(
        r#"
[mission]
name = "line"
duration_s = {n}.0
slot_s = 1.0
altitude_m = 40.0
start = [{start}, 0.0]
end = [{end}, 0.0]
start_at_rest = {start_at_rest}
end_at_rest = {end_at_rest}
[origin]
lat_deg = 49.573
lon_deg = 11.027
[uav]
v_max_mps = 15.0
a_max_mps2 = 5.0
antennas = 6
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
position = [{target}, 30.0]
min_rate_bps_hz = 0.1
[[targets]]
name = "t1"
position = [{target}, 0.0]
rcs_m2 = 1.0
snr_min_db = {snr_db}
max_sensing_slots = 5
hover_radius_m = 2.0
"#
    );
    Scenario::from_toml_str(&text, Path::new("line.toml")).expect("valid line scenario")
}

/// The cheapest plan on the x axis with speeds on a 1 m/s grid (positions on
/// a 1 m grid), by dynamic programming over (position, velocity, sensing
/// slots done): propulsion P(|v|) plus P_d in each sensing slot. Returns the
/// trajectory; its beams come from `heuristic_beams`.
fn brute_force(sc: &Scenario, hovers: usize) -> Trajectory {
    let n = sc.n_slots();
    let v_max = sc.uav.v_max_mps.round() as i64;
    let dv = (sc.uav.a_max_mps2 * sc.dt()).round() as i64;
    let x0 = sc.mission.start[0].round() as i64;
    let x1 = sc.mission.end[0].round() as i64;
    let xt = sc.targets[0].position[0];
    let radius = sc.targets[0].hover_radius_m;
    let lo = x0.min(x1).min(xt as i64) - 60;
    let hi = x0.max(x1).max(xt as i64) + 60;
    let nx = (hi - lo + 1) as usize;
    let nv = (2 * v_max + 1) as usize;
    let nh = hovers + 1;
    let idx = |x: i64, v: i64, h: usize| ((x - lo) as usize * nv + (v + v_max) as usize) * nh + h;
    let states = nx * nv * nh;
    let p: Vec<f64> = (0..=v_max)
        .map(|v| propulsion_power(&sc.uav.rotor, v as f64))
        .collect();
    let p_d = sc.p_d_w();
    let mut cost = vec![f64::INFINITY; states];
    // Before slot 1: at the start with v[0] = 0 (at rest) or any speed.
    for v in -v_max..=v_max {
        if v == 0 || !sc.mission.start_at_rest {
            cost[idx(x0, v, 0)] = 0.0;
        }
    }
    let mut back: Vec<Vec<(usize, i64, bool)>> = Vec::with_capacity(n);
    for _ in 0..n {
        let mut next = vec![f64::INFINITY; states];
        let mut from = vec![(usize::MAX, 0i64, false); states];
        for x in lo..=hi {
            for v in -v_max..=v_max {
                for h in 0..nh {
                    let c = cost[idx(x, v, h)];
                    if !c.is_finite() {
                        continue;
                    }
                    for w in (v - dv).max(-v_max)..=(v + dv).min(v_max) {
                        let x2 = x + w;
                        if x2 < lo || x2 > hi {
                            continue;
                        }
                        let mut relax = |h2: usize, extra: f64, sense: bool| {
                            let j = idx(x2, w, h2);
                            let c2 = c + p[w.unsigned_abs() as usize] + extra;
                            if c2 < next[j] {
                                next[j] = c2;
                                from[j] = (idx(x, v, h), w, sense);
                            }
                        };
                        relax(h, 0.0, false);
                        if w == 0 && h < hovers && (x as f64 - xt).abs() <= radius {
                            relax(h + 1, p_d, true);
                        }
                    }
                }
            }
        }
        cost = next;
        back.push(from);
    }
    let end_ok = |v: i64| !sc.mission.end_at_rest || v.abs() <= dv;
    let (mut j, _) = (-v_max..=v_max)
        .filter(|&v| end_ok(v))
        .map(|v| (idx(x1, v, hovers), cost[idx(x1, v, hovers)]))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a velocity");
    assert!(cost[j].is_finite(), "no grid plan reaches the end");
    let mut steps = Vec::with_capacity(n);
    for slot in (0..n).rev() {
        let (prev, w, sense) = back[slot][j];
        steps.push((w, sense));
        j = prev;
    }
    steps.reverse();
    let mut x = x0 as f64;
    let mut traj = Trajectory {
        positions: vec![],
        velocities: vec![],
        sensing: vec![],
    };
    for (w, sense) in steps {
        traj.positions.push([x, 0.0]);
        traj.velocities.push([w as f64, 0.0]);
        traj.sensing.push(sense.then_some(0));
        x += w as f64;
    }
    traj
}

/// Builds the brute-force plan, checks it is feasible, and returns
/// (bound, its average power).
fn bound_vs_brute_force(sc: &Scenario) -> (f64, f64) {
    let b = lower_bound(sc);
    assert!(b.infeasible.is_none(), "{b}");
    let traj = brute_force(sc, b.hover_slots[0]);
    let beams = heuristic_beams(sc, &traj).expect("beams for the brute-force path");
    let d = Decision {
        positions: traj.positions,
        velocities: traj.velocities,
        sensing: traj.sensing,
        beams,
        sensing_beams: vec![None; sc.n_slots()],
    };
    let (plan, ev) = finish_plan(sc, "brute-force", &d).expect("plan");
    assert!(
        ev.feasible(),
        "brute-force plan infeasible: {:?}",
        plan.violations
    );
    assert_eq!(plan.lower_bound_w, Some(b.lower_bound_w));
    (b.lower_bound_w, plan.average_power_w)
}

fn check(sc: &Scenario, within: f64) {
    let (bound, best) = bound_vs_brute_force(sc);
    // Valid: no feasible plan is below the bound.
    assert!(bound <= best, "bound {bound} W > brute-force plan {best} W");
    // Tight: the bound may sit below the brute-force plan only by what the
    // 1 m/s grid, the users' beams and the straight line cost (a plan in the
    // plane may fly a longer, curved leg at a better speed; the bound allows
    // that, the brute force on the line cannot).
    assert!(
        best - bound <= within * bound,
        "bound {bound} W more than {within} below the brute-force plan {best} W"
    );
}

#[test]
fn brute_force_target_between_start_and_end() {
    // 0 → hover near 30 (1 slot, 0 dB needs one) → 60 in 10 slots, rest at both ends.
    // Measured: bound 137.522 W, brute force 139.295 W (1.3 %): on the line
    // each 28 m leg must be flown slowly, the bound lets the slots fly v*.
    check(&line_scenario(10, 0.0, 30.0, 60.0, 0.0, true, true), 0.02);
}

#[test]
fn brute_force_backtrack_two_hover_slots() {
    // Target beyond the end: 0 → 50 → back to 20; 8.45 dB needs 2 hover slots
    // (1.5 × the 6.69 dB of R_d, above the 1.1 × that C3 allows in one slot).
    let sc = line_scenario(12, 0.0, 50.0, 20.0, 8.447, true, true);
    assert_eq!(lower_bound(&sc).hover_slots, vec![2]);
    // Measured: bound 139.238 W, brute force 139.260 W (0.02 %).
    check(&sc, 0.005);
}

#[test]
fn brute_force_tight_time() {
    // 100 m with a hover in 12 slots: the ramps force speeds well above v*.
    // Measured: bound 136.975 W, brute force 137.102 W (0.09 %).
    check(&line_scenario(12, 0.0, 40.0, 100.0, 0.0, true, true), 0.005);
}

#[test]
fn brute_force_long_time_free_end() {
    // Out to 10 and back in 14 slots (time to spare), end not at rest.
    // Measured: bound 133.007 W, brute force 138.620 W (4.2 %): on the line
    // the spare time is flown slowly; in the plane a loop at v* is cheaper.
    check(&line_scenario(14, 0.0, 10.0, 0.0, 0.0, true, false), 0.05);
}

#[test]
fn brute_force_start_inside_hover_disc_not_at_rest() {
    // The start is inside the target's hover disc and not at rest.
    // Measured: bound 135.963 W, brute force 137.843 W (1.4 %).
    check(&line_scenario(8, 0.0, 1.0, 50.0, 0.0, false, true), 0.02);
}

fn fig3() -> Scenario {
    crate::scenario::bundled("paper-fig3")
}

#[test]
fn bound_below_the_heuristic_on_paper_fig3() {
    let sc = fig3();
    let d = heuristic_decision(&sc, Via::Targets).expect("heuristic");
    let (plan, ev) = finish_plan(&sc, "heuristic", &d).expect("plan");
    assert!(ev.feasible());
    let b = plan.lower_bound_w.expect("bound");
    // 129.636 W against the heuristic's 129.851 W (README): 0.17 % apart.
    assert!(b <= plan.average_power_w);
    assert!((b - 129.636).abs() < 0.002, "{b}");
    let g = plan.gap_to_bound.expect("gap");
    assert!((g - (plan.average_power_w - b) / b).abs() < 1e-15);
    assert!((0.0..0.003).contains(&g), "{g}");
}

/// paper-fig3 with the targets, users, T and the rest flags replaced.
fn generated(
    targets: &[([f64; 2], f64)],
    users: &[[f64; 2]],
    duration: f64,
    rest: (bool, bool),
) -> Scenario {
    let mut sc = fig3();
    sc.mission.duration_s = duration;
    sc.mission.start_at_rest = rest.0;
    sc.mission.end_at_rest = rest.1;
    let t0 = sc.targets[0].clone();
    sc.targets = targets
        .iter()
        .enumerate()
        .map(|(i, (p, db))| crate::scenario::Target {
            name: format!("t{}", i + 1),
            position: *p,
            snr_min_db: *db,
            ..t0.clone()
        })
        .collect();
    let u0 = sc.users[0].clone();
    sc.users = users
        .iter()
        .enumerate()
        .map(|(i, p)| crate::scenario::User {
            name: format!("u{}", i + 1),
            position: *p,
            ..u0.clone()
        })
        .collect();
    sc
}

#[test]
fn bound_below_the_heuristic_on_small_generated_scenarios() {
    let cases = [
        // Three targets, one needing 2 slots, a long T.
        generated(
            &[
                ([100.0, 300.0], 0.0),
                ([250.0, 150.0], 8.5),
                ([400.0, 320.0], 0.0),
            ],
            &[[200.0, 250.0]],
            80.0,
            (true, true),
        ),
        // No target: start → end only, not at rest.
        generated(&[], &[[250.0, 250.0], [300.0, 200.0]], 45.0, (false, false)),
        // Two targets close together (overlapping hover discs), tight T.
        generated(
            &[([250.0, 250.0], 0.0), ([256.0, 250.0], 0.0)],
            &[[250.0, 300.0]],
            40.0,
            (true, true),
        ),
    ];
    for sc in &cases {
        let d = heuristic_decision(sc, Via::Targets).expect("heuristic");
        let (plan, ev) = finish_plan(sc, "heuristic", &d).expect("plan");
        assert!(ev.feasible(), "{:?}", plan.violations);
        let b = lower_bound(sc);
        assert!(b.infeasible.is_none(), "{b}");
        assert!(
            b.lower_bound_w <= plan.average_power_w,
            "{b} above the heuristic's {} W",
            plan.average_power_w
        );
        // The bound is not vacuous: within 5 % of a feasible plan.
        assert!(
            plan.gap_to_bound.expect("gap") < 0.05,
            "{b} vs {}",
            plan.average_power_w
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// On random scenarios (1–4 targets, 1–2 users, random T and rest flags)
    /// every feasible heuristic plan is at or above the bound.
    #[test]
    fn bound_below_every_heuristic_plan(
        targets in prop::collection::vec(((50.0..450.0f64, 50.0..450.0f64), -5.0..9.0f64), 1..=4),
        users in prop::collection::vec((0.0..500.0f64, 0.0..500.0f64), 1..=2),
        duration in 40.0..120.0f64,
        rest in (any::<bool>(), any::<bool>()),
    ) {
        let t: Vec<([f64; 2], f64)> = targets.iter().map(|((x, y), db)| ([*x, *y], *db)).collect();
        let u: Vec<[f64; 2]> = users.iter().map(|(x, y)| [*x, *y]).collect();
        let sc = generated(&t, &u, duration.round(), rest);
        let bound = lower_bound(&sc);
        let r = heuristic_decision(&sc, Via::Targets);
        // A scenario the bound proves infeasible has no plan at all.
        prop_assert!(bound.infeasible.is_none() || r.is_err(), "{}", bound);
        prop_assume!(r.is_ok());
        let d = r.expect("checked");
        let (plan, ev) = finish_plan(&sc, "heuristic", &d).expect("plan");
        prop_assert!(ev.feasible(), "{:?}", plan.violations);
        prop_assert_eq!(plan.lower_bound_w, Some(bound.lower_bound_w));
        prop_assert!(bound.lower_bound_w <= plan.average_power_w, "{} vs plan {}", bound, plan.average_power_w);
    }
}
