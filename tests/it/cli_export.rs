//! `isac-planner plan ... --export` and `isac-planner export` on paper-fig3,
//! driving the built binary: one LOITER_TIME per sensing run at the target
//! for the sensing time, speed commands that reproduce the plan's speeds, WPL
//! files that pymavlink's own loader reads like the JSON export, and bad input
//! that leaves no file behind.

use std::path::{Path, PathBuf};
use std::process::Command;

use isac_planner::mission::item::*;
use isac_planner::mission::{read_mission_json, read_qgc_plan, wgs84_to_enu};
use isac_planner::plan::Plan;

use crate::common::{fig3_path, run, temp_dir, venv_python};

fn planned(dir: &Path) -> Plan {
    let out = run([
        "-q".as_ref(),
        "plan".as_ref(),
        fig3_path().as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--scheme".as_ref(),
        "heuristic".as_ref(),
        "--export".as_ref(),
        dir.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    for f in [
        "plan.json",
        "plan.plan",
        "plan.waypoints",
        "plan.mission.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    Plan::from_path(&dir.join("plan.json")).unwrap()
}

fn export(dir: &Path, format: &str, autopilot: &str, file: &str) -> PathBuf {
    let path = dir.join(file);
    let plan = dir.join("plan.json");
    let out = run([
        "export".as_ref(),
        plan.as_os_str(),
        "--format".as_ref(),
        format.as_ref(),
        "--autopilot".as_ref(),
        autopilot.as_ref(),
        "-o".as_ref(),
        path.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    path
}

#[test]
fn paper_fig3_loiters_once_per_sensing_run_and_keeps_speeds() {
    let dir = temp_dir();
    let plan = planned(dir.path());
    let sc = isac_planner::scenario::Scenario::from_path(&fig3_path()).unwrap();
    for autopilot in ["ardupilot", "px4"] {
        let m = read_mission_json(&export(
            dir.path(),
            "json",
            autopilot,
            &format!("{autopilot}.json"),
        ))
        .unwrap();
        // One LOITER_TIME per run of consecutive sensing slots of one target.
        let mut runs: Vec<(String, usize)> = Vec::new();
        for s in &plan.slots {
            if let Some(t) = &s.sensing_target {
                match runs.last_mut() {
                    Some((name, len))
                        if name == t
                            && plan.slots[s.n - 2].sensing_target.as_deref() == Some(t) =>
                    {
                        *len += 1
                    }
                    _ => runs.push((t.clone(), 1)),
                }
            }
        }
        let loiters: Vec<&MissionItem> = m
            .items
            .iter()
            .filter(|i| i.command == MAV_CMD_NAV_LOITER_TIME)
            .collect();
        assert_eq!(
            loiters.len(),
            runs.len(),
            "{autopilot}: one LOITER_TIME per sensing run"
        );
        for (item, (target, len)) in loiters.iter().zip(&runs) {
            let t = &sc.targets[sc.target_index(target).unwrap()];
            let (e, n) = wgs84_to_enu(&plan.origin, item.x as f64 * 1e-7, item.y as f64 * 1e-7);
            let dist = ((e - t.position[0]).powi(2) + (n - t.position[1]).powi(2)).sqrt();
            assert!(
                dist <= t.hover_radius_m,
                "{autopilot}: loiter {dist} m from {target}"
            );
            assert!(
                (item.param1 as f64 - *len as f64 * plan.slot_s).abs() < 1e-6,
                "loiter lasts the sensing time"
            );
        }
        // Every flying slot's speed is the last commanded DO_CHANGE_SPEED before its waypoint.
        let mut commanded = None;
        let mut speeds = Vec::new();
        for item in &m.items {
            if item.command == MAV_CMD_DO_CHANGE_SPEED {
                commanded = Some(item.param2 as f64);
            }
            if item.command == MAV_CMD_NAV_WAYPOINT && item.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT {
                if let Some(s) = commanded {
                    speeds.push(s);
                }
            }
        }
        let flying: Vec<f64> = plan
            .slots
            .iter()
            .filter(|s| s.sensing_target.is_none())
            .map(|s| (s.velocity[0].powi(2) + s.velocity[1].powi(2)).sqrt())
            .collect();
        assert_eq!(
            speeds.len(),
            flying.len(),
            "{autopilot}: a waypoint per flying slot"
        );
        for (a, b) in speeds.iter().zip(&flying) {
            assert!(
                (a - b).abs() <= 0.01,
                "{autopilot}: commanded {a} vs planned {b}"
            );
        }
        assert_eq!(m.items.iter().filter(|i| i.current == 1).count(), 1);
    }
}

#[test]
fn exported_wpl_loads_in_pymavlink_like_the_json() {
    let py = venv_python();
    let dir = temp_dir();
    planned(dir.path());
    for autopilot in ["ardupilot", "px4"] {
        let wpl = export(
            dir.path(),
            "wpl",
            autopilot,
            &format!("{autopilot}.waypoints"),
        );
        let m = read_mission_json(&export(
            dir.path(),
            "json",
            autopilot,
            &format!("{autopilot}.json"),
        ))
        .unwrap();
        let out = Command::new(&py)
            .args([
                "-c",
                "import json,sys\nfrom pymavlink import mavwp\nw=mavwp.MAVWPLoader()\nw.load(sys.argv[1])\n\
                 print(json.dumps([[p.seq,p.frame,p.command,p.param1,p.param2,p.param3,p.param4,p.x,p.y,p.z] for p in (w.wp(i) for i in range(w.count()))]))",
            ])
            .arg(&wpl)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rows: Vec<Vec<f64>> = serde_json::from_slice(&out.stdout).unwrap();
        // Line 0 of a WPL file is home; PX4's items follow from seq 1.
        let items: Vec<&MissionItem> = m.items.iter().collect();
        let offset = if autopilot == "px4" { 1 } else { 0 };
        assert_eq!(rows.len(), items.len() + offset, "{autopilot}: item count");
        for (row, item) in rows[offset..].iter().zip(&items) {
            if autopilot == "ardupilot" && item.seq == 0 {
                continue; // home
            }
            assert_eq!(row[1] as u8, item.frame);
            assert_eq!(row[2] as u16, item.command);
            for (p, q) in row[3..7]
                .iter()
                .zip([item.param1, item.param2, item.param3, item.param4])
            {
                assert!(
                    (p - q as f64).abs() <= 1e-5,
                    "{autopilot} seq {}: param {p} vs {q}",
                    item.seq
                );
            }
            assert!(
                (row[7] - item.x as f64 * 1e-7).abs() <= 1e-7,
                "lat of seq {}",
                item.seq
            );
            assert!(
                (row[8] - item.y as f64 * 1e-7).abs() <= 1e-7,
                "lon of seq {}",
                item.seq
            );
            assert!((row[9] - item.z as f64).abs() <= 1e-4);
        }
    }
}

#[test]
fn qgc_plan_file_reads_back_with_our_reader() {
    let dir = temp_dir();
    planned(dir.path());
    let path = export(dir.path(), "plan", "px4", "px4.plan");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["fileType"], "Plan");
    assert_eq!(v["version"], 1);
    assert_eq!(v["mission"]["version"], 2);
    assert_eq!(v["mission"]["firmwareType"], 12);
    assert!(v["geoFence"]["polygons"].as_array().unwrap().is_empty());
    assert!(v["rallyPoints"]["points"].as_array().unwrap().is_empty());
    let back = read_qgc_plan(&path).unwrap();
    let m = read_mission_json(&export(dir.path(), "json", "px4", "px4.json")).unwrap();
    let items = back.mission_items();
    assert_eq!(items.len(), m.items.len());
    for (a, b) in items.iter().zip(&m.items) {
        assert_eq!((a.command, a.frame), (b.command, b.frame), "seq {}", b.seq);
        assert!(
            (a.x - b.x).abs() <= 1 && (a.y - b.y).abs() <= 1,
            "seq {}",
            b.seq
        );
    }
}

#[test]
fn bad_plans_are_refused_and_leave_no_file() {
    let dir = temp_dir();
    let plan = planned(dir.path());
    // Out-of-range latitude of the origin.
    let mut bad = plan.clone();
    bad.origin.lat_deg = 123.0;
    let p = dir.path().join("bad-origin.json");
    std::fs::write(&p, serde_json::to_string(&bad).unwrap()).unwrap();
    // A plan the evaluator rejects (stated infeasible).
    let mut infeasible = plan.clone();
    infeasible.feasible = false;
    infeasible.violations = vec!["C4 target t1: SNR -3 dB < 0 dB".into()];
    let q = dir.path().join("infeasible.json");
    std::fs::write(&q, serde_json::to_string(&infeasible).unwrap()).unwrap();
    for (input, want) in [(&p, "latitude"), (&q, "C4")] {
        let target = dir.path().join("never.waypoints");
        let out = run([
            "export".as_ref(),
            input.as_os_str(),
            "--format".as_ref(),
            "wpl".as_ref(),
            "--autopilot".as_ref(),
            "ardupilot".as_ref(),
            "-o".as_ref(),
            target.as_os_str(),
        ]);
        assert_eq!(out.code, 2, "{}", out.stderr);
        let err = &out.stderr;
        assert!(err.to_lowercase().contains(&want.to_lowercase()), "{err}");
        assert!(!target.exists(), "no partial file");
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "temporary files left behind");
    }
}
