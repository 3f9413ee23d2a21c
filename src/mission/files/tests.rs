//! The three files on disk: shapes, round trips, errors, number formats.

use serde_json::json;

use super::qgc::{f32_json, SimpleItem};
use super::wpl::{e7_wpl, f32_wpl};
use super::*;
use crate::mission::item::MAV_CMD_NAV_TAKEOFF;
use crate::mission::options::{Autopilot, Finish};
use crate::mission::test_plans::{huge_plan, small_plan};

fn missions() -> Vec<Mission> {
    let mut v = vec![];
    for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
        for finish in [Finish::Hold, Finish::Land, Finish::Rtl] {
            let o = MissionOptions {
                autopilot: ap,
                finish,
                ..Default::default()
            };
            v.push(build_mission(&small_plan(), &o).unwrap());
        }
    }
    v
}

#[test]
fn json_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    for m in missions() {
        let p = dir.path().join("m.mission.json");
        write_mission_json(&m, &p).unwrap();
        let back = read_mission_json(&p).unwrap();
        assert_eq!(back, m);
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(doc["format"], MISSION_FORMAT);
        assert_eq!(doc["item_count"], m.items.len());
        assert_eq!(doc["items"][2]["slots"], json!([1, 1]));
        assert!(doc["items"][0]["slots"].is_null());
    }
}

#[test]
fn qgc_plan_round_trip_and_shape() {
    let dir = tempfile::tempdir().unwrap();
    for m in missions() {
        let p = dir.path().join("m.plan");
        write_qgc_plan(&m, &p).unwrap();
        let back = read_qgc_plan(&p).unwrap();
        assert_eq!(back.autopilot, m.autopilot);
        assert_eq!(back.home, m.home);
        assert_eq!(back.mission_items(), m.items);
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(doc["fileType"], "Plan");
        assert_eq!(doc["version"], 1);
        assert_eq!(doc["groundStation"], "isac-planner");
        assert_eq!(doc["mission"]["version"], 2);
        assert_eq!(doc["mission"]["vehicleType"], 2);
        assert_eq!(
            doc["mission"]["firmwareType"],
            if m.autopilot == Autopilot::Ardupilot {
                3
            } else {
                12
            }
        );
        assert_eq!(
            doc["geoFence"],
            json!({"version": 2, "circles": [], "polygons": []})
        );
        assert_eq!(doc["rallyPoints"], json!({"version": 2, "points": []}));
        let items = doc["mission"]["items"].as_array().unwrap();
        // home is never an item: the file starts at the takeoff
        assert_eq!(items[0]["command"], MAV_CMD_NAV_TAKEOFF);
        for (k, it) in items.iter().enumerate() {
            assert_eq!(it["type"], "SimpleItem");
            assert_eq!(it["doJumpId"], k + 1);
            assert_eq!(it["autoContinue"], true);
            assert_eq!(it["params"].as_array().unwrap().len(), 7);
            if it["frame"] == 3 {
                assert_eq!(it["AltitudeMode"], 1);
                assert_eq!(it["Altitude"], it["params"][6]);
                assert!(it["AMSLAltAboveTerrain"].is_null());
            } else {
                assert!(it.get("Altitude").is_none());
            }
        }
        // speeds print cleanly
        let speed = items.iter().find(|i| i["command"] == 178).unwrap();
        assert_eq!(speed["params"], json!([1.0, 5.0, -1.0, 0.0, 0.0, 0.0, 0.0]));
    }
}

#[test]
fn wpl_shape_and_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    for m in missions() {
        let p = dir.path().join("m.waypoints");
        write_wpl(&m, &p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("QGC WPL 110"));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
        assert_eq!(
            rows.len(),
            m.items.len() + usize::from(m.autopilot == Autopilot::Px4)
        );
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.len(), 12);
            assert_eq!(r[0], i.to_string());
            assert_eq!(r[1], if i == 0 { "1" } else { "0" });
            assert_eq!(r[8].split('.').nth(1).unwrap().len(), 8, "{r:?}");
        }
        // line 0: home, frame 0, command 16, AMSL altitude
        assert_eq!(&rows[0][2..4], &["0", "16"]);
        assert_eq!(rows[0][8], "49.57300000");
        assert_eq!(rows[0][9], "11.02700000");
        assert_eq!(rows[0][10], "280.000000");
        let back = read_wpl(&p).unwrap();
        assert_eq!(back.mission_items(m.autopilot), m.items);
        assert_eq!(back.home().unwrap(), m.home);
    }
}

#[test]
fn export_all_writes_three_files() {
    let dir = tempfile::tempdir().unwrap();
    let m = build_mission(&small_plan(), &MissionOptions::default()).unwrap();
    let paths = export_all(&m, dir.path(), "plan").unwrap();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["plan.plan", "plan.waypoints", "plan.mission.json"]);
    for p in &paths {
        assert!(p.exists());
    }
    // nothing else left behind (no temporary files)
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
}

#[test]
fn load_mission_from_plan_or_mission() {
    let dir = tempfile::tempdir().unwrap();
    let plan = small_plan();
    let pp = dir.path().join("plan.json");
    plan.write(&pp).unwrap();
    let o = MissionOptions::for_autopilot(Autopilot::Px4);
    let from_plan = load_mission(&pp, &o).unwrap();
    assert_eq!(from_plan, build_mission(&plan, &o).unwrap());
    let mp = dir.path().join("MISSION.json");
    write_mission_json(&from_plan, &mp).unwrap();
    assert_eq!(load_mission(&mp, &o).unwrap(), from_plan);
    // wrong flavour
    let e = load_mission(&mp, &MissionOptions::default()).unwrap_err();
    assert!(e.to_string().contains("made for px4"), "{e}");
    // not ours
    let xp = dir.path().join("x.json");
    std::fs::write(&xp, "{\"format\": \"other/1\"}").unwrap();
    assert!(matches!(
        load_mission(&xp, &o),
        Err(MissionError::BadFile { .. })
    ));
}

#[test]
fn corrupt_mission_json_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let m = build_mission(&small_plan(), &MissionOptions::default()).unwrap();
    let p = dir.path().join("m.json");
    let mut f = MissionFile::from_mission(&m);
    f.items[3].item.current = 1;
    std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
    assert!(matches!(
        read_mission_json(&p),
        Err(MissionError::BadFile { .. })
    ));
    let mut f = MissionFile::from_mission(&m);
    f.items[3].item.seq = 9;
    std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
    assert!(matches!(
        read_mission_json(&p),
        Err(MissionError::BadFile { .. })
    ));
    let mut f = MissionFile::from_mission(&m);
    f.item_count += 1;
    std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
    assert!(matches!(
        read_mission_json(&p),
        Err(MissionError::BadFile { .. })
    ));
    let mut f = MissionFile::from_mission(&m);
    f.items.remove(0); // ArduPilot without its home item
    f.item_count -= 1;
    for (i, j) in f.items.iter_mut().enumerate() {
        j.item.seq = i as u16;
        j.item.current = u8::from(i == 0);
    }
    std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
    assert!(matches!(
        read_mission_json(&p),
        Err(MissionError::BadFile { .. })
    ));
}

/// Every error case writes no file: the conversion fails before export.
#[test]
fn errors_write_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut infeasible = small_plan();
    infeasible.feasible = false;
    let mut broken = small_plan();
    broken.slots[2].position[0] += 3.0;
    let mut bad_origin = small_plan();
    bad_origin.origin.lat_deg = 123.0;
    for plan in [infeasible, broken, bad_origin, huge_plan()] {
        let pp = dir.path().join("plan.json");
        plan.write(&pp).unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir_all(&out).unwrap();
        let r = load_mission(&pp, &MissionOptions::default())
            .and_then(|m| export_all(&m, &out, "plan"));
        assert!(r.is_err());
        assert_eq!(r.unwrap_err().exit_code(), 2);
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
    }
}

#[test]
fn write_failure_is_io_error() {
    let m = build_mission(&small_plan(), &MissionOptions::default()).unwrap();
    let e = export(
        &m,
        ExportFormat::Json,
        Path::new("/nonexistent-dir/x/m.json"),
    )
    .unwrap_err();
    assert!(matches!(e, MissionError::Io { .. }), "{e:?}");
}

#[test]
fn number_formats() {
    assert_eq!(f32_wpl(5.0), "5.000000");
    assert_eq!(f32_wpl(-1.0), "-1.000000");
    let v = 4.831_265_5_f32;
    assert_eq!(f32_wpl(v).parse::<f32>().unwrap(), v);
    assert_eq!(f32_wpl(v), v.to_string());
    assert_eq!(e7_wpl(-1), "-0.00000010");
    assert_eq!(e7_wpl(495_730_123), "49.57301230");
    assert_eq!(f32_json(4.8), Some(4.8));
    assert_eq!(f32_json(f32::NAN), None);
    // A null param reads back as NaN.
    let s: SimpleItem = serde_json::from_str(
        r#"{"autoContinue": true, "command": 16, "frame": 3, "params": [null, 0, 0, 0, 0, 0, 0]}"#,
    )
    .unwrap();
    assert!(s.to_item(0).unwrap().param1.is_nan());
    assert_eq!("wpl".parse::<ExportFormat>().unwrap(), ExportFormat::Wpl);
}

#[test]
fn qgc_plan_bytes_of_a_one_leg_mission() {
    // The exact file as earlier versions wrote it (from untyped JSON maps):
    // keys sorted, 4-space indent, f32 params as their shortest decimals,
    // takeoff, speed 5 m/s, one waypoint at (3, 4) m from the origin.
    let plan = crate::mission::test_plans::plan_from([0.0, 0.0], 1.0, &[([3.0, 4.0], None)]);
    let m = build_mission(&plan, &MissionOptions::for_autopilot(Autopilot::Px4)).unwrap();
    assert_eq!(
        qgc_plan_string(&m),
        include_str!("testdata/one_leg_px4.plan")
    );
}
