//! `isac-planner fly`: the paper-fig3 proposed plan flown end to end by the
//! fake autopilot (10× faster than real time), both flavours, and an
//! interrupted flight (SIGINT, as Ctrl-C).
//!
//! The fake's home is the plan's start q_I (the vehicle takes off where the
//! plan begins), its a_max the scenario's 5 m/s².

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{fig3_path, fig3_plan, fig3_plan_scheme, run_bin, temp_dir, Fake, BIN};
use isac_planner::mission::enu_to_wgs84;
use isac_planner::plan::Plan;
use serde_json::Value;

const HEADER: &str = "time_s,lat,lon,alt_m,x_m,y_m,speed_mps,item";

/// `--home` for the fake: the plan's start, in WGS84.
fn home_at_start(plan: &Path) -> String {
    let p = Plan::from_path(plan).unwrap();
    let (lat, lon) = enu_to_wgs84(&p.origin, p.start[0], p.start[1]);
    format!("{lat:.8},{lon:.8},{}", p.origin.alt_amsl_m)
}

fn start_fake(flavour: &str, plan: &Path) -> Fake {
    let home = home_at_start(plan);
    Fake::start(&["--flavor", flavour, "--speedup", "10", "--home", &home])
}

fn fly_args<'a>(plan: &'a str, url: &'a str, flavour: &'a str, track: &'a str) -> Vec<&'a str> {
    vec![
        "fly",
        plan,
        "--connect",
        url,
        "--autopilot",
        flavour,
        "--track",
        track,
    ]
}

/// Rows of a track CSV (header checked).
fn track_rows(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(v.len(), 8, "{l}");
            v
        })
        .collect()
}

#[test]
fn paper_fig3_flown_end_to_end_matches_the_plan() {
    let dir = temp_dir();
    let plan = fig3_plan_scheme(dir.path(), "proposed");
    let scenario = fig3_path();
    for flavour in ["ardupilot", "px4"] {
        let fake = start_fake(flavour, &plan);
        let track = dir.path().join(format!("{flavour}.csv"));
        let json = dir.path().join(format!("{flavour}.report.json"));
        let url = fake.url();
        let (p, t) = (plan.to_str().unwrap(), track.to_str().unwrap());
        let mut args = fly_args(p, &url, flavour, t);
        args.extend([
            "--scenario",
            scenario.to_str().unwrap(),
            "--report-json",
            json.to_str().unwrap(),
        ]);
        let o = run_bin(&args, Duration::from_secs(120));
        eprintln!("{}{}", o.stdout, o.stderr);
        assert_eq!(o.code, 0, "{flavour}: {}\n{}", o.stderr, fake.log_tail());
        assert!(o.stdout.contains("verified: the vehicle holds the same"));
        assert!(o.stdout.contains("flight completed"), "{}", o.stdout);
        let r: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k} in {r}"));

        // Every target sensed for at least its planned time within its radius.
        let targets = r["targets"].as_array().unwrap();
        assert_eq!(targets.len(), 2);
        for t in targets {
            let (sensed, planned) = (
                t["sensed_s"].as_f64().unwrap(),
                t["planned_s"].as_f64().unwrap(),
            );
            assert_eq!(planned, 1.0, "{t}");
            assert_eq!(t["radius_m"].as_f64(), Some(5.0));
            // The report's own tolerance (flight::TargetReport: short only
            // when 1e-9 s below): the sensed time is a sum of sample
            // intervals, 1.0 s can come out as 0.9999999999999964.
            assert!(sensed + 1e-9 >= planned, "{flavour} {t}");
            // Hovering over the target with the planned beams: the planned SNR
            // within 0.1 dB.
            let (fl, pl) = (
                t["flown_snr_db"].as_f64().unwrap(),
                t["planned_snr_db"].as_f64().unwrap(),
            );
            assert!((fl - pl).abs() < 0.1, "{t}");
        }
        // Flight time within 10 % of T.
        assert_eq!(f("planned_time_s"), 55.0);
        let ft = f("flight_time_s");
        assert!((ft - 55.0).abs() <= 5.5, "{flavour}: flight time {ft}");
        // Flown propulsion energy within 10 % of the plan's.
        let e = &r["energy"];
        let (flown, planned) = (
            e["flown_j"].as_f64().unwrap(),
            e["planned_j"].as_f64().unwrap(),
        );
        // (129.605 W of propulsion × 55 s: the bent legs at 10.21 m/s.)
        assert!((planned - 7128.3).abs() < 1.0, "{planned}");
        assert!(
            (flown - planned).abs() <= 0.1 * planned,
            "{flavour}: {flown} J vs {planned} J"
        );
        // Path deviation under 10 m.
        assert!(f("max_deviation_m") < 10.0, "{r}");
        // The takeoff (40 m at 2.5 m/s: about 16 s) is reported, not compared.
        let takeoff = f("takeoff_s");
        assert!((14.0..20.0).contains(&takeoff), "{takeoff}");
        // The report explains the extra time.
        let gaps: Vec<&str> = r["gaps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g.as_str().unwrap())
            .collect();
        assert!(
            gaps.iter()
                .any(|g| g.starts_with("takeoff and climb to 40 m")),
            "{gaps:?}"
        );
        assert!(
            gaps.iter().any(|g| g.contains("braking to rest")),
            "{gaps:?}"
        );
        assert!(
            gaps.iter().any(|g| g.contains("accelerating from rest")),
            "{gaps:?}"
        );

        // The track itself, independently of the report: 10 Hz of simulated
        // time, at 40 m after the takeoff, over t1 (150, 150) at rest for ≥ 1 s.
        let rows = track_rows(&track);
        assert_eq!(rows.len(), r["samples"].as_u64().unwrap() as usize);
        let duration = rows.last().unwrap()[0];
        assert!(
            rows.len() as f64 >= 9.0 * duration,
            "{} rows over {duration} s",
            rows.len()
        );
        assert!(rows.iter().all(|x| x[3] < 41.0));
        let over_t1 = rows
            .windows(2)
            .filter(|w| {
                let x = &w[0];
                (x[4] - 150.0).hypot(x[5] - 150.0) <= 5.0 && x[6] <= 0.5 && x[3] > 39.0
            })
            .map(|w| w[1][0] - w[0][0])
            .sum::<f64>();
        // (A sum of sample intervals: 1e-9 s of float rounding allowed, as
        // for the report's sensed time above; a run read 0.9999999999999929.)
        assert!(over_t1 >= 1.0 - 1e-9, "{over_t1}");
        let last = rows.last().unwrap();
        assert!(
            (last[4] - 450.0).hypot(last[5] - 250.0) < 1.0,
            "ends at q_F: {last:?}"
        );
    }
}

#[test]
fn interrupted_flight_reports_what_was_flown_and_exits_6() {
    let dir = temp_dir();
    let plan = fig3_plan(dir.path());
    let fake = start_fake("px4", &plan);
    let track = dir.path().join("track.csv");
    let url = fake.url();
    let (p, t) = (plan.to_str().unwrap(), track.to_str().unwrap());
    let scenario = fig3_path();
    let mut args = fly_args(p, &url, "px4", t);
    args.extend(["--scenario", scenario.to_str().unwrap()]);
    let mut child = Command::new(BIN)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the flight is being recorded and past the takeoff (about 16 s
    // of simulated time, 1.6 s of ours), then interrupt before t1 (about 31 s).
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_to_string(&track).map_or(0, |s| s.lines().count());
        if n > 200 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "no track");
        std::thread::sleep(Duration::from_millis(50));
    }
    let pid = child.id().to_string();
    let st = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    let mut out = String::new();
    let mut err = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    eprintln!("{out}{err}");
    assert_eq!(status.code(), Some(6), "{err}");
    assert!(err.contains("interrupted (Ctrl-C)"), "{err}");
    assert!(out.contains("flight INTERRUPTED"), "{out}");
    assert!(out.contains("SHORT"), "{out}");
    let rows = track_rows(&track);
    // The wait above saw more than 200 lines, the header included.
    assert!(rows.len() >= 200, "{} rows", rows.len());
    // The vehicle keeps flying its mission: it is past the takeoff item.
    assert!(fake.store()["count"].as_u64() == Some(65));
}

#[test]
fn fly_with_another_scenario_is_bad_input() {
    // Checked before any link traffic: the URL is never opened.
    let dir = temp_dir();
    let plan = fig3_plan(dir.path());
    let text = std::fs::read_to_string(fig3_path()).unwrap();
    let other = dir.path().join("other.toml");
    std::fs::write(
        &other,
        text.replace("name = \"paper-fig3\"", "name = \"other\""),
    )
    .unwrap();
    let track = dir.path().join("t.csv");
    let (p, t) = (plan.to_str().unwrap(), track.to_str().unwrap());
    let mut args = fly_args(p, "udpout:127.0.0.1:9", "px4", t);
    args.extend(["--scenario", other.to_str().unwrap()]);
    let o = run_bin(&args, Duration::from_secs(60));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr
            .contains("--scenario is \"other\", the plan was made for \"paper-fig3\""),
        "{}",
        o.stderr
    );
    assert!(!track.exists(), "nothing written");
}

#[test]
fn a_failed_upload_or_a_refused_arming_leaves_no_track_file() {
    // Issue 18: the track is created only with its first sample. An old
    // track of the same name is left as it was.
    let dir = temp_dir();
    let plan = fig3_plan(dir.path());
    let p = plan.to_str().unwrap();
    for (why, extra, code) in [
        ("upload rejected", &["--max-items", "5"][..], 5),
        ("arming refused", &["--refuse-arming"][..], 5),
    ] {
        let home = home_at_start(&plan);
        let mut args = vec!["--flavor", "ardupilot", "--speedup", "10", "--home", &home];
        args.extend_from_slice(extra);
        let fake = Fake::start(&args);
        let url = fake.url();
        let track = dir.path().join("new-track.csv");
        let o = run_bin(
            &fly_args(p, &url, "ardupilot", track.to_str().unwrap()),
            Duration::from_secs(120),
        );
        assert_eq!(o.code, code, "{why}: {}", o.stderr);
        assert!(!track.exists(), "{why}: a track file was left behind");
        let old = dir.path().join("old-track.csv");
        std::fs::write(&old, "yesterday's flight\n").unwrap();
        let o = run_bin(
            &fly_args(p, &url, "ardupilot", old.to_str().unwrap()),
            Duration::from_secs(120),
        );
        assert_eq!(o.code, code, "{why}: {}", o.stderr);
        assert_eq!(
            std::fs::read_to_string(&old).unwrap(),
            "yesterday's flight\n",
            "{why}"
        );
        let stray: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(".track-"))
            .collect();
        assert!(stray.is_empty(), "{why}: temporary track files left");
    }
}
