//! `isac-planner plan` end to end (shared/spec/cli.md): the heuristic plan
//! for paper-fig3 is written, accepted by `evaluate`, hovers where it senses,
//! and the command line behaves (summary, -q, --help, bad flags).

use std::path::Path;

use isac_planner::plan::Plan;
use isac_planner::scenario::Scenario;

use crate::common::{fig3_path, run, temp_dir, Output};

/// `plan paper-fig3 --out DIR --scheme heuristic [extra...]`.
fn plan_fig3(out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<std::ffi::OsString> = extra.iter().map(|s| s.into()).collect();
    args.extend([
        "plan".into(),
        fig3_path().into_os_string(),
        "--out".into(),
        out.as_os_str().to_owned(),
    ]);
    args.extend(["--scheme".into(), "heuristic".into()]);
    run(args)
}

#[test]
fn heuristic_plan_is_written_and_accepted_by_evaluate() {
    let dir = temp_dir();
    let out = dir.path().join("new/sub/dir");
    let r = plan_fig3(&out, &[]);
    assert_eq!(r.code, 0, "stdout:\n{}\nstderr:\n{}", r.stdout, r.stderr);
    let path = out.join("plan.json");
    assert!(path.is_file(), "--out DIR is created and holds plan.json");

    let plan = Plan::from_path(&path).expect("a valid isac-plan/1 file");
    assert_eq!(plan.format, "isac-plan/1");
    assert_eq!(plan.scenario, "paper-fig3");
    assert_eq!(plan.scheme, "heuristic");
    assert_eq!((plan.slot_s, plan.altitude_m), (1.0, 40.0));
    assert_eq!((plan.start, plan.end), ([50.0, 250.0], [450.0, 250.0]));
    assert_eq!(
        (
            plan.origin.lat_deg,
            plan.origin.lon_deg,
            plan.origin.alt_amsl_m
        ),
        (49.573, 11.027, 280.0)
    );
    assert!(
        plan.feasible && plan.violations.is_empty(),
        "{:?}",
        plan.violations
    );
    assert!(plan.solve_seconds >= 0.0);
    // The heuristic with maximum-ratio beams, then P2's beams on its path.
    assert_eq!(plan.iterations.len(), 2);
    assert!(plan.iterations[1].objective_w <= plan.iterations[0].objective_w);
    assert!(
        plan.iterations[0]
            .step
            .as_deref()
            .is_some_and(|s| s.starts_with("heuristic")),
        "{:?}",
        plan.iterations
    );
    assert_eq!(
        plan.iterations.last().map(|i| i.objective_w),
        Some(plan.average_power_w)
    );
    assert_eq!(plan.slots.len(), 55);
    for (i, s) in plan.slots.iter().enumerate() {
        assert_eq!(s.n, i + 1);
        assert_eq!(s.beamformers.len(), 2, "K = 2 beamformers in slot {}", s.n);
        assert!(
            s.beamformers.iter().all(|b| b.len() == 6),
            "M = 6 entries in slot {}",
            s.n
        );
    }
    // Stated figures are consistent with each other.
    assert!((plan.average_power_w - plan.propulsion_power_w - plan.transmit_power_w).abs() < 1e-9);
    assert!((plan.energy_j - 55.0 * plan.average_power_w).abs() < 1e-6);

    let r = run([
        std::ffi::OsStr::new("evaluate"),
        path.as_os_str(),
        fig3_path().as_os_str(),
    ]);
    assert_eq!(
        r.code, 0,
        "evaluate accepts the plan; stdout:\n{}\nstderr:\n{}",
        r.stdout, r.stderr
    );
    assert!(
        r.stdout.contains("feasible: every constraint holds"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout
            .contains("stated figures match the recomputed ones"),
        "{}",
        r.stdout
    );
}

#[test]
fn every_hover_slot_is_at_rest_within_5_m_of_its_target() {
    let sc = Scenario::from_path(&fig3_path()).unwrap();
    let dir = temp_dir();
    let r = plan_fig3(dir.path(), &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let plan = Plan::from_path(&dir.path().join("plan.json")).unwrap();

    let mut sensed = vec![Vec::new(); sc.e()];
    for s in &plan.slots {
        let Some(name) = &s.sensing_target else {
            continue;
        };
        let e = sc
            .target_index(name)
            .unwrap_or_else(|| panic!("slot {}: unknown target {name}", s.n));
        let t = sc.targets[e].position;
        let d = (s.position[0] - t[0]).hypot(s.position[1] - t[1]);
        assert!(d <= 5.0, "slot {} senses {name} from {d:.3} m", s.n);
        assert_eq!(
            s.velocity,
            [0.0, 0.0],
            "slot {} senses {name} while moving",
            s.n
        );
        sensed[e].push(s.n);
    }
    for (e, t) in sc.targets.iter().enumerate() {
        assert!(!sensed[e].is_empty(), "target {} is sensed", t.name);
        assert!(sensed[e].len() <= t.max_sensing_slots as usize);
        assert_eq!(
            plan.targets[e].sensing_slots, sensed[e],
            "target {} summary",
            t.name
        );
    }
    // Positions chain: q[n] = q[n−1] + v[n]·δt, ending at the end.
    for w in plan.slots.windows(2) {
        let q = [
            w[0].position[0] + w[0].velocity[0],
            w[0].position[1] + w[0].velocity[1],
        ];
        assert!(
            (q[0] - w[1].position[0]).hypot(q[1] - w[1].position[1]) < 1e-6,
            "slot {}",
            w[1].n
        );
    }
    // Within v_max and a_max.
    for w in plan.slots.windows(2) {
        let dv = (w[1].velocity[0] - w[0].velocity[0]).hypot(w[1].velocity[1] - w[0].velocity[1]);
        assert!(dv <= 5.0 + 1e-6, "slots {}→{}: Δv {dv}", w[0].n, w[1].n);
    }
    for s in &plan.slots {
        assert!(
            s.velocity[0].hypot(s.velocity[1]) <= 15.0 + 1e-6,
            "slot {}",
            s.n
        );
    }
}

#[test]
fn summary_on_stdout_names_power_snr_and_rates() {
    let dir = temp_dir();
    let r = plan_fig3(dir.path(), &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let plan = Plan::from_path(&dir.path().join("plan.json")).unwrap();
    let s = &r.stdout;
    assert!(
        s.contains(&format!(
            "heuristic plan for paper-fig3: average power {:.3} W",
            plan.average_power_w
        )),
        "{s}"
    );
    assert!(
        s.contains(&format!("propulsion {:.3} W", plan.propulsion_power_w)),
        "{s}"
    );
    assert!(s.contains(&format!("energy {:.1} J", plan.energy_j)), "{s}");
    for u in &plan.users {
        assert!(
            s.contains(&format!("user {}: {:.4} bps/Hz", u.name, u.rate_bps_hz)),
            "{s}"
        );
    }
    for t in &plan.targets {
        assert!(
            s.contains(&format!(
                "target {}: SNR {:.3} dB, hover slots {:?}",
                t.name, t.snr_db, t.sensing_slots
            )),
            "{s}"
        );
    }
    assert!(
        s.contains(&format!("wrote {}", dir.path().join("plan.json").display())),
        "{s}"
    );
    // The numbers themselves: 129.847 W with P2's beams (129.851 W with
    // maximum-ratio beams), every rate at least 1 bps/Hz, each target's SNR
    // above its 0 dB threshold; the summary prints what the plan says.
    assert!(
        (plan.average_power_w - 129.847).abs() < 0.005,
        "{}",
        plan.average_power_w
    );
    for u in &plan.users {
        assert!(u.rate_bps_hz >= 1.0, "{}: {}", u.name, u.rate_bps_hz);
        assert!(
            s.contains(&format!("user {}: {:.4} bps/Hz", u.name, u.rate_bps_hz)),
            "{s}"
        );
    }
    for t in &plan.targets {
        assert!(t.snr_db >= 0.0, "{}: {}", t.name, t.snr_db);
        assert!(
            s.contains(&format!("target {}: SNR {:.3} dB", t.name, t.snr_db)),
            "{s}"
        );
    }
}

#[test]
fn quiet_prints_no_progress() {
    for flag in ["-q", "--quiet"] {
        let dir = temp_dir();
        let r = plan_fig3(dir.path(), &[flag]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(
            r.stderr.is_empty(),
            "{flag}: nothing on stderr, got:\n{}",
            r.stderr
        );
        assert!(
            !r.stdout.contains("wrote"),
            "{flag}: no progress lines on stdout:\n{}",
            r.stdout
        );
        assert!(
            dir.path().join("plan.json").is_file(),
            "{flag}: the plan is still written"
        );
    }
    // -q is global: after the subcommand works too.
    let dir = temp_dir();
    let r = run([
        std::ffi::OsStr::new("plan"),
        fig3_path().as_os_str(),
        "--out".as_ref(),
        dir.path().as_os_str(),
        "--scheme".as_ref(),
        "heuristic".as_ref(),
        "-q".as_ref(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    // Errors are still printed under -q.
    let r = run(["-q", "check", "/nonexistent/scenario.toml"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.starts_with("error: "), "{}", r.stderr);
}

#[test]
fn plan_is_deterministic() {
    let (a, b) = (temp_dir(), temp_dir());
    assert_eq!(plan_fig3(a.path(), &["-q"]).code, 0);
    assert_eq!(plan_fig3(b.path(), &["-q"]).code, 0);
    let mut pa = Plan::from_path(&a.path().join("plan.json")).unwrap();
    let mut pb = Plan::from_path(&b.path().join("plan.json")).unwrap();
    // Only the timing may differ.
    pa.solve_seconds = 0.0;
    pb.solve_seconds = 0.0;
    for it in pa.iterations.iter_mut().chain(pb.iterations.iter_mut()) {
        it.seconds = 0.0;
    }
    for r in [&mut pa.report, &mut pb.report].into_iter().flatten() {
        r.solver_seconds = None;
        // The P2 note carries its wall time.
        r.notes.retain(|n| !n.starts_with("P2: "));
    }
    assert_eq!(pa, pb);
}

#[test]
fn help_of_every_subcommand() {
    let r = run(["--help"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for cmd in ["check", "plan", "evaluate", "--quiet", "--verbose"] {
        assert!(
            r.stdout.contains(cmd),
            "top-level help mentions {cmd}:\n{}",
            r.stdout
        );
    }
    let cases: [(&str, &[&str]); 3] = [
        ("check", &["<SCENARIO>", "--quiet"]),
        (
            "plan",
            &[
                "<SCENARIO>",
                "--out <OUT>",
                "--scheme <SCHEME>",
                "heuristic",
                "proposed",
                "--quiet",
            ],
        ),
        ("evaluate", &["<PLAN>", "<SCENARIO>", "--quiet"]),
    ];
    for (cmd, needles) in cases {
        let r = run([cmd, "--help"]);
        assert_eq!(r.code, 0, "{cmd} --help: {}", r.stderr);
        for n in needles {
            assert!(
                r.stdout.contains(n),
                "`{cmd} --help` documents {n}:\n{}",
                r.stdout
            );
        }
        let r = run(["help", cmd]);
        assert_eq!(r.code, 0, "help {cmd}: {}", r.stderr);
    }
    let r = run(["--version"]);
    assert_eq!(r.code, 0);
    assert!(r.stdout.starts_with("isac-planner "), "{}", r.stdout);
}

#[test]
fn bad_command_lines_exit_2() {
    let dir = temp_dir();
    let fig3 = fig3_path();
    let fig3 = fig3.to_str().unwrap();
    let out = dir.path().to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["check", fig3, "--bogus"], "--bogus"),
        (&["--bogus", "check", fig3], "--bogus"),
        (&["plan", fig3, "--scheme", "heuristic"], "--out"),
        (
            &["plan", fig3, "--out", out, "--scheme", "fastest"],
            "fastest",
        ),
        (&["frobnicate"], "frobnicate"),
        (&["evaluate", fig3], "<SCENARIO>"),
        (&[], "Usage"),
    ];
    for (args, needle) in cases {
        let r = run(args);
        assert_eq!(r.code, 2, "{args:?}: stderr:\n{}", r.stderr);
        assert!(
            r.stderr.contains(needle),
            "{args:?}: stderr names {needle:?}:\n{}",
            r.stderr
        );
        assert!(r.stdout.is_empty(), "{args:?}: {}", r.stdout);
    }
}

#[test]
fn plan_into_a_file_path_is_bad_input() {
    let dir = temp_dir();
    let file = dir.path().join("not-a-dir");
    std::fs::write(&file, "x").unwrap();
    let r = plan_fig3(&file, &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.starts_with("error: "), "{}", r.stderr);
    assert!(r.stderr.contains("not-a-dir"), "{}", r.stderr);
}

#[test]
fn plan_of_a_bad_scenario_is_bad_input() {
    let dir = temp_dir();
    let sc = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(fig3_path())
        .unwrap()
        .replace("antennas = 6", "antennas = 0");
    std::fs::write(&sc, text).unwrap();
    let r = run([
        std::ffi::OsStr::new("plan"),
        sc.as_os_str(),
        "--out".as_ref(),
        dir.path().join("out").as_os_str(),
        "--scheme".as_ref(),
        "heuristic".as_ref(),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("bad.toml: key `uav.antennas`"),
        "{}",
        r.stderr
    );
    assert!(
        !dir.path().join("out/plan.json").exists(),
        "no plan for a bad scenario"
    );
}

#[test]
fn scenario_without_targets_plans_a_straight_flight() {
    // E = 0: nothing to hover over; start → end within the time budget.
    let text = std::fs::read_to_string(fig3_path()).unwrap();
    let at = text.find("[[targets]]").unwrap();
    let solver = text.find("[solver]").unwrap();
    let text = format!("{}{}", &text[..at], &text[solver..]);
    let dir = temp_dir();
    let sc = dir.path().join("no-targets.toml");
    std::fs::write(&sc, text).unwrap();
    let r = run([
        std::ffi::OsStr::new("plan"),
        sc.as_os_str(),
        "--out".as_ref(),
        dir.path().as_os_str(),
        "--scheme".as_ref(),
        "heuristic".as_ref(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let plan = Plan::from_path(&dir.path().join("plan.json")).unwrap();
    assert!(plan.targets.is_empty());
    assert!(plan.slots.iter().all(|s| s.sensing_target.is_none()));
    let r = run([
        std::ffi::OsStr::new("evaluate"),
        dir.path().join("plan.json").as_os_str(),
        sc.as_os_str(),
    ]);
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
}

/// Distance from q to the segment a → b.
fn to_segment(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let t = (((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1]))
        .clamp(0.0, 1.0);
    (q[0] - a[0] - t * ab[0]).hypot(q[1] - a[1] - t * ab[1])
}

#[test]
fn baseline1_optimises_the_speed_along_its_fixed_path() {
    // paper-fig3's baseline-1 path, the shortest start → users and targets →
    // end: start (50,250) → u1 (150,220) → t1 (150,150) → t2 (350,150) →
    // u2 (350,220) → end (450,250), 104.40 + 70 + 200 + 70 + 104.40 = 548.8 m
    // (through t1 first: 141.42 + 70 + 200 + 70 + 141.42 = 622.8 m).
    let path = [
        [50.0, 250.0],
        [150.0, 220.0],
        [150.0, 150.0],
        [350.0, 150.0],
        [350.0, 220.0],
        [450.0, 250.0],
    ];
    let dir = temp_dir();
    let r = run([
        std::ffi::OsStr::new("-q"),
        "plan".as_ref(),
        fig3_path().as_os_str(),
        "--out".as_ref(),
        dir.path().as_os_str(),
        "--scheme".as_ref(),
        "baseline1".as_ref(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let plan_path = dir.path().join("plan.json");
    let plan = Plan::from_path(&plan_path).unwrap();
    assert_eq!(plan.scheme, "baseline1");
    assert!(plan.feasible, "{:?}", plan.violations);
    let r = run([
        std::ffi::OsStr::new("evaluate"),
        plan_path.as_os_str(),
        fig3_path().as_os_str(),
    ]);
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    // Every waypoint q[0..N] on the polyline, and so is every straight
    // flight between consecutive waypoints (checked at its quarter points):
    // the corners are not cut.
    let on_path = |q: [f64; 2]| {
        path.windows(2)
            .map(|w| to_segment(q, w[0], w[1]))
            .fold(f64::INFINITY, f64::min)
    };
    let waypoints: Vec<[f64; 2]> = plan
        .slots
        .iter()
        .map(|s| s.position)
        .chain([plan.end])
        .collect();
    for w in waypoints.windows(2) {
        for f in [0.0, 0.25, 0.5, 0.75] {
            let q = [
                w[0][0] + f * (w[1][0] - w[0][0]),
                w[0][1] + f * (w[1][1] - w[0][1]),
            ];
            let d = on_path(q);
            assert!(
                d <= 1e-6,
                "{q:?} (between waypoints {:?} and {:?}) is {d:.3e} m off the path",
                w[0],
                w[1]
            );
        }
    }
    // iterations: the heuristic's trapezoid profile with maximum-ratio
    // beams, then P2 on it (what baseline 1 was before its speed profile was
    // optimised), then P4 on the path and P2 rounds: non-increasing, ending
    // at the plan's objective.
    let objs: Vec<f64> = plan.iterations.iter().map(|i| i.objective_w).collect();
    assert!(objs.len() >= 3, "{objs:?}");
    assert!(objs.windows(2).all(|w| w[1] <= w[0]), "{objs:?}");
    assert_eq!(objs.last().copied(), Some(plan.average_power_w));
    // The speed profile moved and did not cost anything: measured 133.193 W
    // with the trapezoids, 133.16 W optimised along the fixed path.
    assert!(
        plan.average_power_w < objs[1] - 1e-3,
        "{} W vs the trapezoid profile's {} W",
        plan.average_power_w,
        objs[1]
    );
}
