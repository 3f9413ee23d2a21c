//! `isac-planner upload | download | clear` and `plan --upload`, the built
//! binary against the fake autopilot (`sitl/fake_autopilot.py`). Every test
//! asserts on the fake's stored mission (its `--store` JSON) as well as on the
//! exit code and the message.
//!
//! Needs `sitl/.venv` (run `sitl/setup.sh`); a missing venv fails the tests.

use crate::common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::{
    fig3_plan, free_udp_port, key_file, mission_items, run_bin, vendor_store, Fake, Output,
};
use isac_planner::mission::MissionItem;
use serde_json::Value;

const LIMIT: Duration = Duration::from_secs(120);

/// Tight transfer timings for lossy links (the defaults are the spec's 1.5 s).
const FAST: [&str; 8] = [
    "--timeout-ms",
    "300",
    "--item-timeout-ms",
    "60",
    "--count-retries",
    "10",
    "--item-retries",
    "30",
];

/// The fake's own re-request timer, tightened to match.
const FAKE_FAST: [&str; 4] = ["--request-timeout", "0.1", "--request-retries", "60"];

const FLAVOURS: [&str; 2] = ["ardupilot", "px4"];

/// The paper-fig3 heuristic plan and its missions for both flavours.
struct Fig3 {
    _dir: tempfile::TempDir,
    plan: PathBuf,
    ardupilot: PathBuf,
    px4: PathBuf,
}

fn fig3() -> Fig3 {
    let dir = tempfile::tempdir().unwrap();
    let plan = fig3_plan(dir.path());
    let px4 = dir.path().join("px4.mission.json");
    let o = run_bin(
        &[
            "export",
            plan.to_str().unwrap(),
            "--format",
            "json",
            "--autopilot",
            "px4",
            "-o",
            px4.to_str().unwrap(),
        ],
        LIMIT,
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    Fig3 {
        ardupilot: dir.path().join("plan.mission.json"),
        plan,
        px4,
        _dir: dir,
    }
}

impl Fig3 {
    fn mission(&self, flavour: &str) -> &Path {
        if flavour == "ardupilot" {
            &self.ardupilot
        } else {
            &self.px4
        }
    }
}

fn upload(file: &Path, url: &str, flavour: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "upload",
        file.to_str().unwrap(),
        "--connect",
        url,
        "--autopilot",
        flavour,
    ];
    args.extend_from_slice(extra);
    let o = run_bin(&args, LIMIT);
    eprintln!(
        "upload {flavour} {extra:?}: exit {}\n{}{}",
        o.code, o.stdout, o.stderr
    );
    o
}

/// The fake holds exactly `want` (ArduPilot: its own home as item 0) and
/// completed `uploads` uploads.
fn assert_stored(fake: &Fake, want: &[MissionItem], flavour: &str, uploads: u64) {
    let doc = fake.store();
    let stored = fake.stored_items();
    assert_eq!(
        stored.len(),
        want.len(),
        "stored count\n{}",
        fake.log_tail()
    );
    assert_eq!(doc["count"].as_u64(), Some(want.len() as u64));
    for (i, (s, w)) in stored.iter().zip(want).enumerate() {
        if i == 0 && flavour == "ardupilot" {
            assert_eq!((s.frame, s.command), (0, 16), "ArduPilot's home as item 0");
            continue;
        }
        assert!(s.same_as(w), "item {i}: stored {s:?}\n sent {w:?}");
    }
    assert_eq!(doc["uploads_completed"].as_u64(), Some(uploads), "{doc}");
}

/// Nothing was ever accepted: PX4 empty, ArduPilot just its home.
fn assert_nothing_stored(fake: &Fake, flavour: &str) {
    let doc: Value = fake.store();
    assert_eq!(doc["uploads_completed"].as_u64(), Some(0), "{doc}");
    assert_eq!(
        doc["count"].as_u64(),
        Some(u64::from(flavour == "ardupilot")),
        "{doc}"
    );
}

fn assert_verified(o: &Output, n: usize) {
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains(&format!("uploaded {n} items")),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("verified: the vehicle holds the same"));
}

/// Uploads paper-fig3 to a fake started with `fake_args` and checks the store.
fn fig3_case(f: &Fig3, flavour: &str, fake_args: &[&str], cli_args: &[&str]) {
    let mut args = vec!["--flavor", flavour];
    args.extend_from_slice(fake_args);
    let fake = Fake::start(&args);
    let want = mission_items(f.mission(flavour));
    let o = upload(&f.plan, &fake.url(), flavour, cli_args);
    assert_verified(&o, want.len());
    assert_stored(&fake, &want, flavour, 1);
}

#[test]
fn paper_fig3_uploaded_and_verified_both_flavours() {
    let f = fig3();
    for flavour in FLAVOURS {
        fig3_case(&f, flavour, &[], &[]);
    }
    // The heuristic fig3 mission: home + takeoff + 55 slots' items + speed changes.
    assert_eq!(mission_items(&f.ardupilot).len(), 66);
    assert_eq!(mission_items(&f.px4).len(), 65);
}

#[test]
fn paper_fig3_under_30_percent_loss_both_flavours() {
    let f = fig3();
    for (flavour, seed) in [("ardupilot", "21"), ("px4", "22")] {
        let mut args = vec!["--drop", "0.3", "--seed", seed];
        args.extend_from_slice(&FAKE_FAST);
        fig3_case(&f, flavour, &args, &FAST);
    }
}

#[test]
fn paper_fig3_with_duplicates_and_reordering_both_flavours() {
    let f = fig3();
    for (flavour, seed) in [("ardupilot", "23"), ("px4", "24")] {
        let mut args = vec![
            "--duplicate",
            "0.3",
            "--reorder",
            "0.3",
            "--reorder-hold-ms",
            "100",
            "--seed",
            seed,
        ];
        args.extend_from_slice(&FAKE_FAST);
        fig3_case(&f, flavour, &args, &FAST);
    }
}

#[test]
fn paper_fig3_with_legacy_requests_both_flavours() {
    let f = fig3();
    for flavour in FLAVOURS {
        fig3_case(&f, flavour, &["--legacy"], &[]);
    }
}

#[test]
fn mission_json_file_uploads_with_its_own_flavour() {
    // No --autopilot: an isac-mission/1 file says what it is for.
    let f = fig3();
    let fake = Fake::start(&["--flavor", "px4"]);
    let o = run_bin(
        &["upload", f.px4.to_str().unwrap(), "--connect", &fake.url()],
        LIMIT,
    );
    assert_verified(&o, 65);
    assert!(o.stdout.contains("(px4 flavour)"), "{}", o.stdout);
    assert_stored(&fake, &mission_items(&f.px4), "px4", 1);
}

#[test]
fn plan_without_autopilot_takes_the_vehicles_flavour() {
    let f = fig3();
    for flavour in FLAVOURS {
        let fake = Fake::start(&["--flavor", flavour]);
        let o = run_bin(
            &["upload", f.plan.to_str().unwrap(), "--connect", &fake.url()],
            LIMIT,
        );
        let want = mission_items(f.mission(flavour));
        assert_verified(&o, want.len());
        assert!(
            o.stdout.contains(&format!("({flavour} flavour)")),
            "{}",
            o.stdout
        );
        assert_stored(&fake, &want, flavour, 1);
    }
}

/// A valid `isac-mission/1` PX4 file of `n` items: takeoff, then waypoints with
/// a speed change every 7th item, made from the fig3 mission's items.
fn big_mission(f: &Fig3, n: usize, dir: &Path) -> PathBuf {
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(&f.px4).unwrap()).unwrap();
    let src = doc["items"].as_array().unwrap().clone();
    let takeoff = src[0].clone();
    let speed = src
        .iter()
        .find(|i| i["command"] == 178)
        .expect("a DO_CHANGE_SPEED")
        .clone();
    let waypoints: Vec<Value> = src.iter().filter(|i| i["command"] == 16).cloned().collect();
    let mut items = vec![takeoff];
    while items.len() < n {
        let k = items.len();
        let mut it = if k % 7 == 3 {
            speed.clone()
        } else {
            waypoints[k % waypoints.len()].clone()
        };
        it["seq"] = k.into();
        it["current"] = 0.into();
        it["slots"] = Value::Null;
        items.push(it);
    }
    doc["items"] = items.into();
    doc["item_count"] = n.into();
    let p = dir.join("big.mission.json");
    std::fs::write(&p, serde_json::to_string(&doc).unwrap()).unwrap();
    p
}

#[test]
fn mission_of_2000_items_under_20_percent_loss() {
    // 20 % of the datagrams lost each way: about one round trip in three fails,
    // so both sides' re-request timers are tightened to 30 ms.
    let f = fig3();
    let dir = tempfile::tempdir().unwrap();
    let file = big_mission(&f, 2000, dir.path());
    let fake = Fake::start(&[
        "--flavor",
        "px4",
        "--drop",
        "0.2",
        "--seed",
        "25",
        "--request-timeout",
        "0.03",
        "--request-retries",
        "100",
    ]);
    let mut cli = FAST.to_vec();
    cli[3] = "30"; // --item-timeout-ms
    let o = upload(&file, &fake.url(), "px4", &cli);
    assert_verified(&o, 2000);
    assert_stored(&fake, &mission_items(&file), "px4", 1);
}

// --- failures ---------------------------------------------------------------------

#[test]
fn silent_vehicle_exits_4_naming_the_heartbeat_timeout() {
    let f = fig3();
    let url = format!("udpout:127.0.0.1:{}", free_udp_port());
    let o = upload(&f.plan, &url, "px4", &["--heartbeat-timeout", "1.5"]);
    assert_eq!(o.code, 4, "{}", o.stderr);
    assert!(
        o.stderr.contains(&format!(
            "no heartbeat from a vehicle at {url} within 1.5 s"
        )),
        "{}",
        o.stderr
    );
}

#[test]
fn unsupported_command_is_nacked_with_exit_5() {
    // MAV_CMD_DO_SET_SERVO (183) is in the dialect but not in the fake: it NACKs
    // with MAV_MISSION_UNSUPPORTED, and the old mission stays.
    let f = fig3();
    let dir = tempfile::tempdir().unwrap();
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(&f.px4).unwrap()).unwrap();
    doc["items"][5]["command"] = 183.into();
    doc["items"][5]["frame"] = 2.into();
    let bad = dir.path().join("bad.mission.json");
    std::fs::write(&bad, doc.to_string()).unwrap();
    for flavour in FLAVOURS {
        let fake = Fake::start(&["--flavor", flavour]);
        let file = if flavour == "px4" {
            bad.clone()
        } else {
            let mut d: Value =
                serde_json::from_str(&std::fs::read_to_string(&f.ardupilot).unwrap()).unwrap();
            d["items"][5]["command"] = 183.into();
            d["items"][5]["frame"] = 2.into();
            let p = dir.path().join("bad-ap.mission.json");
            std::fs::write(&p, d.to_string()).unwrap();
            p
        };
        let o = upload(&file, &fake.url(), flavour, &[]);
        assert_eq!(o.code, 5, "{flavour}: {}", o.stderr);
        assert!(o.stderr.contains("MAV_MISSION_UNSUPPORTED"), "{}", o.stderr);
        if flavour == "px4" {
            // Atomic: nothing of the refused upload is kept.
            assert_nothing_stored(&fake, flavour);
        } else {
            // Non-atomic: items 0-4 were written before item 5 was refused,
            // and the binary warns about the partial mission.
            let doc = fake.store();
            assert_eq!(doc["uploads_completed"].as_u64(), Some(0));
            let sent = mission_items(&file);
            let stored = fake.stored_items();
            assert_eq!(stored.len(), 5, "{doc}");
            for (s, w) in stored.iter().zip(&sent).skip(1) {
                assert!(s.same_as(w));
            }
            assert!(o.stderr.contains("may hold a mix"), "{}", o.stderr);
        }
    }
}

#[test]
fn too_little_room_exits_5_with_no_space() {
    let f = fig3();
    for flavour in FLAVOURS {
        let fake = Fake::start(&["--flavor", flavour, "--max-items", "40"]);
        let o = upload(&f.plan, &fake.url(), flavour, &[]);
        assert_eq!(o.code, 5, "{flavour}: {}", o.stderr);
        assert!(o.stderr.contains("MAV_MISSION_NO_SPACE"), "{}", o.stderr);
        assert_nothing_stored(&fake, flavour);
    }
}

const KEY: [u8; 32] = *b"isac-planner test key, 32 bytes!";

#[test]
fn signing_required_and_no_key_exits_4_naming_signing() {
    let f = fig3();
    let dir = tempfile::tempdir().unwrap();
    let kf = key_file(dir.path(), &KEY);
    // The fake sends to us: its signed heartbeats arrive, it ignores our
    // unsigned mission messages.
    let port = free_udp_port();
    let fake = Fake::start_sending_to(port, &["--flavor", "px4", "--require-signing", &kf]);
    let url = format!("udpin:127.0.0.1:{port}");
    let o = upload(
        &f.plan,
        &url,
        "px4",
        &["--count-retries", "2", "--timeout-ms", "500"],
    );
    assert_eq!(o.code, 4, "{}", o.stderr);
    assert!(o.stderr.contains("signing key"), "{}", o.stderr);
    assert_nothing_stored(&fake, "px4");
}

#[test]
fn signing_required_and_wrong_key_exits_4_naming_the_key() {
    let f = fig3();
    let dir = tempfile::tempdir().unwrap();
    let kf = key_file(dir.path(), &KEY);
    let mut wrong = KEY;
    wrong[0] ^= 0x55;
    let wrong_file = dir.path().join("wrong.key");
    std::fs::write(&wrong_file, wrong).unwrap();
    let port = free_udp_port();
    let fake = Fake::start_sending_to(port, &["--flavor", "ardupilot", "--require-signing", &kf]);
    let url = format!("udpin:127.0.0.1:{port}");
    let o = upload(
        &f.plan,
        &url,
        "ardupilot",
        &[
            "--signing-key",
            wrong_file.to_str().unwrap(),
            "--heartbeat-timeout",
            "2.5",
        ],
    );
    assert_eq!(o.code, 4, "{}", o.stderr);
    assert!(
        o.stderr.contains("is the signing key right?"),
        "{}",
        o.stderr
    );
    assert_nothing_stored(&fake, "ardupilot");
}

#[test]
fn signing_with_the_right_key_succeeds() {
    let f = fig3();
    let dir = tempfile::tempdir().unwrap();
    let kf = key_file(dir.path(), &KEY);
    for flavour in FLAVOURS {
        let fake = Fake::start(&["--flavor", flavour, "--require-signing", &kf]);
        let o = upload(&f.plan, &fake.url(), flavour, &["--signing-key", &kf]);
        let want = mission_items(f.mission(flavour));
        assert_verified(&o, want.len());
        assert_stored(&fake, &want, flavour, 1);
    }
}

#[test]
fn bad_signing_key_file_is_bad_input() {
    let f = fig3();
    let dir = tempfile::tempdir().unwrap();
    let short = dir.path().join("short.key");
    std::fs::write(&short, b"too short").unwrap();
    let o = upload(
        &f.plan,
        "udpout:127.0.0.1:9",
        "px4",
        &["--signing-key", short.to_str().unwrap()],
    );
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("exactly 32 bytes"), "{}", o.stderr);
    let o = upload(&f.plan, "udp:127.0.0.1:9", "px4", &[]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("bad link URL"), "{}", o.stderr);
}

// --- download, clear, plan --upload --------------------------------------------

#[test]
fn download_writes_the_vehicles_mission_and_clear_empties_it() {
    let f = fig3();
    for flavour in FLAVOURS {
        let fake = Fake::start(&["--flavor", flavour]);
        let o = upload(&f.plan, &fake.url(), flavour, &["--no-verify"]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(o.stdout.contains("not verified (--no-verify)"));
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("down.json");
        let o = run_bin(
            &[
                "download",
                "--connect",
                &fake.url(),
                "-o",
                out.to_str().unwrap(),
            ],
            LIMIT,
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        let got = mission_items(&out);
        let stored = fake.stored_items();
        assert_eq!(got.len(), stored.len());
        for (g, s) in got.iter().zip(&stored) {
            assert!(g.same_as(s), "downloaded {g:?}\n stored {s:?}");
        }
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(doc["format"], "isac-mission/1");
        assert_eq!(doc["autopilot"], flavour);

        // The downloaded file uploads again (to a fresh vehicle).
        let fresh = Fake::start(&["--flavor", flavour]);
        let o = upload(&out, &fresh.url(), flavour, &[]);
        assert_verified(&o, stored.len());
        assert_stored(&fresh, &got, flavour, 1);

        let o = run_bin(&["clear", "--connect", &fake.url()], LIMIT);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let doc = fake.store();
        assert_eq!(doc["clears"].as_u64(), Some(1));
        assert_eq!(
            doc["count"].as_u64(),
            Some(u64::from(flavour == "ardupilot"))
        );
    }
}

#[test]
fn plan_with_a_bad_upload_url_exits_2_before_planning() {
    // The URL is checked when the command line is parsed: no solve (minutes
    // for the proposed scheme), no --out directory content, exit 2 at once.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let scenario = common::root().join("missions/paper-fig3.toml");
    let t0 = std::time::Instant::now();
    let o = run_bin(
        &[
            "plan",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--upload",
            "bogus://x",
        ],
        LIMIT,
    );
    let elapsed = t0.elapsed();
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        elapsed < Duration::from_secs(3),
        "took {elapsed:?}: the URL must be rejected before planning"
    );
    assert!(
        o.stderr
            .contains("bad link URL \"bogus://x\": unsupported scheme \"bogus\""),
        "{}",
        o.stderr
    );
    assert!(!out.join("plan.json").exists());
    assert!(!out.exists(), "nothing was written");
}

#[test]
fn plan_with_upload_plans_and_uploads_in_one_go() {
    let fake = Fake::start(&["--flavor", "px4"]);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().display().to_string();
    let scenario = common::root().join("missions/paper-fig3.toml");
    let o = run_bin(
        &[
            "plan",
            scenario.to_str().unwrap(),
            "--out",
            &d,
            "--scheme",
            "heuristic",
            "--autopilot",
            "px4",
            "--upload",
            &fake.url(),
        ],
        LIMIT,
    );
    assert_verified(&o, 65);
    let f = fig3();
    assert_stored(&fake, &mission_items(&f.px4), "px4", 1);
}

// --- issue 18: undecodable items, restarts, --deadline, a fast lossy upload ---------

#[test]
fn download_keeps_an_item_outside_the_dialect() {
    // Before: "no MISSION_ITEM_INT 0 from the vehicle" after 57 re-requests.
    let dir = tempfile::tempdir().unwrap();
    let store = vendor_store(dir.path());
    let fake = Fake::start(&[
        "--flavor",
        "px4",
        "--store",
        store.to_str().unwrap(),
        "--load-store",
    ]);
    let out = dir.path().join("down.json");
    let o = run_bin(
        &[
            "download",
            "--connect",
            &fake.url(),
            "-o",
            out.to_str().unwrap(),
        ],
        LIMIT,
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("downloaded 3 items"), "{}", o.stdout);
    let got = mission_items(&out);
    assert_eq!(got.len(), 3);
    assert_eq!((got[1].command, got[1].frame, got[1].z), (50_000, 99, 7.25));
}

#[test]
fn a_vehicle_cancel_is_reported_and_the_upload_restarts() {
    let f = fig3();
    let fake = Fake::start(&["--flavor", "px4", "--cancel-at", "5"]);
    let o = upload(f.mission("px4"), &fake.url(), "px4", &[]);
    let n = mission_items(f.mission("px4")).len();
    assert_verified(&o, n);
    assert!(
        o.stderr.contains(
            "mission upload: the vehicle ended the transfer after 5 item(s) with MISSION_ACK \
             MAV_MISSION_OPERATION_CANCELLED: restart 1 of 3"
        ),
        "{}",
        o.stderr
    );
    assert_stored(&fake, &mission_items(f.mission("px4")), "px4", 1);
}

#[test]
fn paper_fig3_through_30_percent_loss_in_seconds_with_the_default_timings() {
    // The fake with its default 1.5 s re-request timer and the CLI's defaults:
    // issue 18 measured 78 s and 83 s; the adaptive timeouts take seconds.
    let f = fig3();
    let fake = Fake::start(&["--flavor", "ardupilot", "--drop", "0.3", "--seed", "7"]);
    let t = std::time::Instant::now();
    let o = upload(&f.plan, &fake.url(), "ardupilot", &[]);
    let n = mission_items(f.mission("ardupilot")).len();
    assert_verified(&o, n);
    assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
}

#[test]
fn deadline_ends_every_link_command_with_exit_4() {
    // Every answer of the fake is 300 ms late: no link command finishes within
    // a 0.2 s deadline, however patient its transfer timings. A fresh fake per
    // command (a late answer must not reach the next command's socket).
    let f = fig3();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.json");
    let track = dir.path().join("t.csv");
    let plan = f.plan.to_str().unwrap();
    let (out, track) = (out.to_str().unwrap(), track.to_str().unwrap());
    let cases: [(&str, Vec<&str>); 4] = [
        ("upload", vec!["upload", plan]),
        ("download", vec!["download", "-o", out]),
        ("clear", vec!["clear"]),
        ("fly", vec!["fly", plan, "--track", track]),
    ];
    for (name, mut args) in cases {
        let fake = Fake::start(&["--flavor", "px4", "--delay-ms", "300"]);
        let url = fake.url();
        args.extend(["--connect", &url, "--deadline", "0.2"]);
        let t = std::time::Instant::now();
        let o = run_bin(&args, LIMIT);
        assert_eq!(o.code, 4, "{name}: {}", o.stderr);
        assert!(
            o.stderr.contains(&format!(
                "{name}: not finished within the deadline of 0.2 s (--deadline"
            )),
            "{name}: {}",
            o.stderr
        );
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "{name}: {:?}",
            t.elapsed()
        );
        assert_eq!(fake.store()["uploads_completed"].as_u64(), Some(0));
    }
    // A deadline that is not a positive number of seconds is bad input.
    let o = run_bin(
        &[
            "clear",
            "--connect",
            "udpout:127.0.0.1:9",
            "--deadline",
            "0",
        ],
        LIMIT,
    );
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("--deadline 0: must be"), "{}", o.stderr);
}
