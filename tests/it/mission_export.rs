//! Mission export, end to end through the library: plan.json on disk →
//! `load_mission` → the three files → read back (our readers, and pymavlink's
//! own `mavwp.MAVWPLoader` for the WPL file).
//!
//! The CLI's `export` command is wired by the lead; these tests drive the
//! library API that command calls.

use std::path::{Path, PathBuf};
use std::process::Command;

use isac_planner::mission::item::*;
use isac_planner::mission::{
    build_mission, export, export_all, load_mission, read_mission_json, read_qgc_plan, read_wpl,
    Autopilot, ExportFormat, Finish, Mission, MissionError, MissionOptions,
};
use isac_planner::plan::{Plan, Slot, PLAN_FORMAT};
use isac_planner::scenario::Origin;
use serde_json::Value;

use crate::common::venv_python;

/// A plan from velocities: (velocity, sensing target) per slot.
fn plan_from(start: [f64; 2], slot_s: f64, steps: &[([f64; 2], Option<&str>)]) -> Plan {
    let mut q = start;
    let mut slots = Vec::new();
    for (i, (v, t)) in steps.iter().enumerate() {
        slots.push(Slot {
            n: i + 1,
            position: q,
            velocity: *v,
            sensing_target: t.map(str::to_string),
            transmit_power_w: 0.01,
            propulsion_power_w: 150.0,
            beamformers: vec![vec![[0.01, 0.0]; 4]],
            sensing_beamformer: None,
        });
        q = [q[0] + v[0] * slot_s, q[1] + v[1] * slot_s];
    }
    Plan {
        format: PLAN_FORMAT.to_string(),
        scenario: "export-test".to_string(),
        scheme: "heuristic".to_string(),
        slot_s,
        altitude_m: 40.0,
        origin: Origin {
            lat_deg: 49.5730,
            lon_deg: 11.0270,
            alt_amsl_m: 280.0,
        },
        start,
        end: q,
        average_power_w: 150.0,
        propulsion_power_w: 150.0,
        transmit_power_w: 0.01,
        energy_j: 150.0 * steps.len() as f64 * slot_s,
        lower_bound_w: None,
        gap_to_bound: None,
        feasible: true,
        violations: vec![],
        solve_seconds: 0.0,
        iterations: vec![],
        users: vec![],
        targets: vec![],
        slots,
        report: None,
    }
}

/// Like the paper's Figure 3 trip: from (50, 250) east and south to a target,
/// a 3-slot sensing hover, on to a second target, 2 slots, then to the end,
/// with a speed change and a curved stretch.
fn fig3_like() -> Plan {
    let mut steps: Vec<([f64; 2], Option<&str>)> = Vec::new();
    steps.extend(vec![([6.0, -8.0], None); 10]); // 10 m/s
    steps.extend(vec![([0.0, 0.0], Some("t1")); 3]);
    for k in 0..12 {
        let a = (k as f64 * 5.0).to_radians();
        steps.push(([7.0 * a.cos(), 7.0 * a.sin()], None));
    }
    steps.extend(vec![([0.0, 0.0], Some("t2")); 2]);
    steps.extend(vec![([12.0, 0.0], None); 8]);
    steps.push(([0.0, 0.0], None)); // an idle hover slot
    steps.extend(vec![([3.0, 4.0], None); 4]);
    plan_from([50.0, 250.0], 1.0, &steps)
}

fn opts(autopilot: Autopilot) -> MissionOptions {
    MissionOptions::for_autopilot(autopilot)
}

fn write_plan(dir: &Path, plan: &Plan) -> PathBuf {
    let p = dir.join("plan.json");
    plan.write(&p).unwrap();
    p
}

#[test]
fn plan_json_to_three_files_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let plan = fig3_like();
    let pp = write_plan(dir.path(), &plan);
    for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
        for finish in [Finish::Hold, Finish::Land, Finish::Rtl] {
            let o = MissionOptions { finish, ..opts(ap) };
            let m = load_mission(&pp, &o).unwrap();
            m.check().unwrap();
            let out = dir.path().join(format!("{ap}-{finish}"));
            std::fs::create_dir_all(&out).unwrap();
            let paths = export_all(&m, &out, "plan").unwrap();
            assert_eq!(paths.len(), 3);

            let j = read_mission_json(&paths[2]).unwrap();
            assert_eq!(j, m);
            let q = read_qgc_plan(&paths[0]).unwrap();
            assert_eq!(q.autopilot, ap);
            assert_eq!(q.home, plan.origin);
            assert_eq!(q.mission_items(), m.items);
            let w = read_wpl(&paths[1]).unwrap();
            assert_eq!(w.mission_items(ap), m.items);
            assert_eq!(w.home().unwrap(), plan.origin);

            // The mission JSON accepted in place of a plan.json.
            assert_eq!(load_mission(&paths[2], &o).unwrap(), m);
        }
    }
}

#[test]
fn mission_follows_the_plan() {
    let plan = fig3_like();
    let m = build_mission(&plan, &opts(Autopilot::Ardupilot)).unwrap();
    // home, takeoff
    assert_eq!(m.items[0].frame, MAV_FRAME_GLOBAL);
    assert_eq!(m.items[1].command, MAV_CMD_NAV_TAKEOFF);
    let loiters: Vec<usize> = (0..m.items.len())
        .filter(|&k| m.items[k].command == MAV_CMD_NAV_LOITER_TIME)
        .collect();
    // t1, t2 and the idle slot
    assert_eq!(loiters.len(), 3);
    let r: Vec<(usize, usize)> = loiters
        .iter()
        .map(|&k| {
            let s = m.item_slots[k].unwrap();
            (s.first, s.last)
        })
        .collect();
    assert_eq!(r, vec![(11, 13), (26, 27), (36, 36)]);
    // Every planned slot is covered, in order, by exactly one nav item.
    for n in 1..=plan.slots.len() {
        let k = m.item_for_slot(n).unwrap_or_else(|| panic!("slot {n}"));
        let it = &m.items[k];
        let s = &plan.slots[n - 1];
        let q = [s.position[0] + s.velocity[0], s.position[1] + s.velocity[1]];
        let (e, nn) = m.local_of(it).unwrap();
        if it.command == MAV_CMD_NAV_WAYPOINT {
            // no merging: the waypoint is q[n]
            assert!((e - q[0]).hypot(nn - q[1]) < 0.012, "slot {n}");
        } else {
            assert!(
                (e - s.position[0]).hypot(nn - s.position[1]) < 0.012,
                "slot {n}"
            );
        }
    }
    // last waypoint = end
    let last = m.items.last().unwrap();
    assert_eq!(last.command, MAV_CMD_NAV_WAYPOINT);
    let (e, n) = m.local_of(last).unwrap();
    assert!((e - plan.end[0]).hypot(n - plan.end[1]) < 0.012);
    assert_eq!(m.max_merge_deviation_m, 0.0);

    // merging shrinks the curved stretch and reports its deviation
    let merged = build_mission(
        &plan,
        &MissionOptions {
            merge_tolerance: Some(1.5),
            ..opts(Autopilot::Ardupilot)
        },
    )
    .unwrap();
    assert!(merged.items.len() < m.items.len());
    assert!(merged.max_merge_deviation_m > 0.0 && merged.max_merge_deviation_m < 3.0);
}

#[test]
fn bad_plans_are_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut infeasible = fig3_like();
    infeasible.feasible = false;
    infeasible.violations = vec!["C2 user u1: rate 0.8 < 1.0 bps/Hz".into()];
    let mut broken = fig3_like();
    broken.slots[19].position[1] -= 2.0;
    let mut bad_lat = fig3_like();
    bad_lat.origin.lat_deg = -95.0;
    let cases: Vec<(Plan, &str)> = vec![
        (infeasible, "not feasible"),
        (broken, "slot 20"),
        (bad_lat, "latitude"),
    ];
    for (plan, needle) in cases {
        let pp = write_plan(dir.path(), &plan);
        let out = dir.path().join("out");
        std::fs::create_dir_all(&out).unwrap();
        for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
            let e = load_mission(&pp, &opts(ap))
                .and_then(|m| export(&m, ExportFormat::Plan, &out.join("x.plan")).map(|_| m))
                .unwrap_err();
            assert!(e.to_string().contains(needle), "{e}");
            assert_eq!(e.exit_code(), 2);
        }
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
    }
}

#[test]
fn too_many_items_suggests_merging() {
    // 40 000 slots, speeds alternating 1.0 / 1.2 m/s → 80 002 items
    let steps: Vec<([f64; 2], Option<&str>)> = (0..40_000)
        .map(|k| (if k % 2 == 0 { [1.0, 0.0] } else { [1.2, 0.0] }, None))
        .collect();
    let plan = plan_from([-20_000.0, 0.0], 0.5, &steps);
    let e = build_mission(&plan, &opts(Autopilot::Px4)).unwrap_err();
    assert!(
        matches!(e, MissionError::TooManyItems { count: 80_001, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("80001") && e.to_string().contains("--merge-tolerance"));
    let m = build_mission(
        &plan,
        &MissionOptions {
            merge_tolerance: Some(0.5),
            ..opts(Autopilot::Px4)
        },
    )
    .unwrap();
    assert!(m.items.len() <= 3, "{}", m.items.len());
}

const LOAD_WITH_PYMAVLINK: &str = r#"
import json, sys
from pymavlink import mavwp
loader = mavwp.MAVWPLoader()
n = loader.load(sys.argv[1])
out = []
for i in range(loader.count()):
    w = loader.wp(i)
    out.append({k: getattr(w, k) for k in
        ("seq", "current", "frame", "command", "param1", "param2", "param3", "param4",
         "x", "y", "z", "autocontinue")})
print(json.dumps({"count": n, "items": out}))
"#;

fn approx(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// pymavlink's own WPL loader reads our `.waypoints` file, and every item
/// matches the JSON export: command, frame, params, lat/lon to 1e-7 deg, alt.
/// (PyMAVLink 2.4.50 from sitl/.venv; this test must not be skipped.)
#[test]
fn pymavlink_loads_the_wpl_file_like_the_json_export() {
    let python = venv_python();
    let dir = tempfile::tempdir().unwrap();
    let plan = fig3_like();
    for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
        for (finish, merge) in [(Finish::Land, None), (Finish::Rtl, Some(1.0))] {
            let o = MissionOptions {
                finish,
                merge_tolerance: merge,
                ..opts(ap)
            };
            let m: Mission = build_mission(&plan, &o).unwrap();
            let wpl = dir.path().join(format!("{ap}.waypoints"));
            let js = dir.path().join(format!("{ap}.mission.json"));
            export(&m, ExportFormat::Wpl, &wpl).unwrap();
            export(&m, ExportFormat::Json, &js).unwrap();

            let run = Command::new(&python)
                .arg("-c")
                .arg(LOAD_WITH_PYMAVLINK)
                .arg(&wpl)
                .output()
                .expect("run sitl/.venv/bin/python");
            assert!(
                run.status.success(),
                "pymavlink failed to load {}: {}",
                wpl.display(),
                String::from_utf8_lossy(&run.stderr)
            );
            let py: Value = serde_json::from_slice(&run.stdout).unwrap();
            let loaded = py["items"].as_array().unwrap();
            let doc: Value = serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
            let items = doc["items"].as_array().unwrap();
            let home = &doc["home"];

            // ArduPilot: line k is item k. PX4: line 0 is home, line k is item k-1.
            let offset = usize::from(ap == Autopilot::Px4);
            assert_eq!(loaded.len(), items.len() + offset);
            assert_eq!(py["count"].as_u64().unwrap() as usize, loaded.len());
            if ap == Autopilot::Px4 {
                let h = &loaded[0];
                assert_eq!(h["command"], MAV_CMD_NAV_WAYPOINT);
                assert_eq!(h["frame"], MAV_FRAME_GLOBAL);
                assert!(approx(
                    h["x"].as_f64().unwrap(),
                    home["lat_deg"].as_f64().unwrap(),
                    1e-7
                ));
                assert!(approx(
                    h["y"].as_f64().unwrap(),
                    home["lon_deg"].as_f64().unwrap(),
                    1e-7
                ));
                assert!(approx(
                    h["z"].as_f64().unwrap(),
                    home["alt_amsl_m"].as_f64().unwrap(),
                    1e-3
                ));
            }
            for (k, it) in items.iter().enumerate() {
                let w = &loaded[k + offset];
                let ctx = format!("{ap} item {k}: json {it} vs pymavlink {w}");
                assert_eq!(w["seq"].as_u64().unwrap() as usize, k + offset, "{ctx}");
                assert_eq!(w["command"], it["command"], "{ctx}");
                assert_eq!(w["frame"], it["frame"], "{ctx}");
                assert_eq!(w["autocontinue"], it["autocontinue"], "{ctx}");
                for p in ["param1", "param2", "param3", "param4", "z"] {
                    let (a, b) = (w[p].as_f64().unwrap(), it[p].as_f64().unwrap());
                    assert!(approx(a, b, 1e-6 * b.abs().max(1.0)), "{ctx}: {p}");
                }
                let lat = it["x"].as_i64().unwrap() as f64 * 1e-7;
                let lon = it["y"].as_i64().unwrap() as f64 * 1e-7;
                assert!(approx(w["x"].as_f64().unwrap(), lat, 1e-7), "{ctx}: lat");
                assert!(approx(w["y"].as_f64().unwrap(), lon, 1e-7), "{ctx}: lon");
            }
            // Exactly one current item, the first line.
            let currents: Vec<usize> = loaded
                .iter()
                .enumerate()
                .filter(|(_, w)| w["current"] == 1)
                .map(|(i, _)| i)
                .collect();
            assert_eq!(currents, vec![0]);
        }
    }
}
