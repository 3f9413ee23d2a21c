//! The link layer against the fake autopilot (`sitl/fake_autopilot.py`, pymavlink):
//! uploads with verification on both flavours, lossy / duplicating / reordering
//! links, legacy requests, a 2,000-item mission, a silent vehicle, NACKs and
//! MAVLink 2 signing. Every test asserts on the fake's stored mission (its
//! `--store` JSON), not only on what our side reports.
//!
//! Needs `sitl/.venv` (run `sitl/setup.sh`); a missing venv fails the tests.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use isac_planner::link::{
    clear_mission, download_mission, upload_and_verify, upload_and_verify_with_progress,
    upload_mission, Flavor, Link, LinkConfig, LinkError, MissionResult, Operation, TransferConfig,
    TransferError,
};
use isac_planner::mission::MissionItem;
use serde_json::Value;

const HOME_LAT: f64 = 49.573;
const HOME_LON: f64 = 11.027;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn python() -> PathBuf {
    let py = root().join("sitl/.venv/bin/python");
    let script = root().join("sitl/fake_autopilot.py");
    assert!(
        script.exists(),
        "{} is missing: the fake autopilot is part of the repository",
        script.display()
    );
    assert!(
        py.exists(),
        "{} is missing: run sitl/setup.sh to create the fake autopilot's virtualenv",
        py.display()
    );
    py
}

/// One fake autopilot process, killed on drop.
struct Fake {
    child: Child,
    port: u16,
    dir: tempfile::TempDir,
}

impl Fake {
    /// `--listen udpin:127.0.0.1:0` (we connect with `udpout`).
    fn start(args: &[&str]) -> Fake {
        Self::spawn("udpin:127.0.0.1:0", args)
    }

    /// `--listen udpout:127.0.0.1:PORT`: the fake sends to us, we bind `udpin`.
    fn start_sending_to(gcs_port: u16, args: &[&str]) -> Fake {
        Self::spawn(&format!("udpout:127.0.0.1:{gcs_port}"), args)
    }

    fn spawn(listen: &str, args: &[&str]) -> Fake {
        let py = python();
        let dir = tempfile::tempdir().unwrap();
        let store = dir.path().join("store.json");
        let log = dir.path().join("fake.log");
        let mut child = Command::new(py)
            .arg(root().join("sitl/fake_autopilot.py"))
            .args(["--listen", listen])
            .arg("--store")
            .arg(&store)
            .arg("--log")
            .arg(&log)
            .args(["--exit-after", "300"])
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start the fake autopilot");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let line = match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(l) => l,
            Err(_) => {
                let _ = child.kill();
                panic!("the fake autopilot did not print READY within 30 s");
            }
        };
        let port = line
            .strip_prefix("READY ")
            .and_then(|p| p.trim().parse().ok())
            .unwrap_or_else(|| {
                let _ = child.kill();
                panic!("unexpected first line from the fake autopilot: {line:?}")
            });
        Fake { child, port, dir }
    }

    fn url(&self) -> String {
        format!("udpout:127.0.0.1:{}", self.port)
    }

    fn store(&self) -> Value {
        let text = std::fs::read_to_string(self.dir.path().join("store.json")).expect("store file");
        serde_json::from_str(&text).expect("store JSON")
    }

    fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(self.dir.path().join("fake.log")).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(40)..].join("\n")
    }
}

impl Drop for Fake {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A key file outside any fake's directory (needed before the fake starts).
fn key_file(dir: &Path, key: &[u8; 32]) -> String {
    let p = dir.join("key.bin");
    std::fs::write(&p, key).unwrap();
    p.display().to_string()
}

/// Tight timings so the suite stays fast: 300 ms per message, more retries.
fn fast() -> TransferConfig {
    TransferConfig {
        timeout: Duration::from_millis(300),
        item_timeout: Duration::from_millis(60),
        count_retries: 10,
        item_retries: 30,
        ..TransferConfig::default()
    }
}

/// The fake's own re-request timer, tightened to match.
const FAKE_FAST: [&str; 4] = ["--request-timeout", "0.1", "--request-retries", "60"];

fn link_cfg(url: &str) -> LinkConfig {
    LinkConfig {
        heartbeat_timeout: Duration::from_secs(5),
        ..LinkConfig::new(url)
    }
}

async fn connect(url: &str) -> Link {
    Link::connect(link_cfg(url))
        .await
        .unwrap_or_else(|e| panic!("connect {url}: {e}"))
}

fn mk(seq: u16, frame: u8, command: u16, p: [f32; 4], x: i32, y: i32, z: f32) -> MissionItem {
    MissionItem {
        seq,
        frame,
        command,
        current: u8::from(seq == 0),
        autocontinue: 1,
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x,
        y,
        z,
        mission_type: 0,
    }
}

/// A mission of `n` items the fake accepts on both flavours: (ArduPilot: a home
/// placeholder,) takeoff, waypoints with a speed change in between, RTL.
fn mission(n: usize, flavor: Flavor) -> Vec<MissionItem> {
    assert!(n >= 4);
    let lat0 = (HOME_LAT * 1e7) as i32;
    let lon0 = (HOME_LON * 1e7) as i32;
    let mut v = Vec::with_capacity(n);
    if flavor == Flavor::ArduPilot {
        v.push(mk(0, 0, 16, [0.0; 4], lat0, lon0, 280.0));
    }
    let s = v.len() as u16;
    v.push(mk(s, 3, 22, [0.0, 0.0, 0.0, f32::NAN], lat0, lon0, 20.0));
    while v.len() < n - 1 {
        let seq = v.len() as u16;
        if seq % 7 == 3 {
            v.push(mk(
                seq,
                2,
                178,
                [1.0, 4.5 + f32::from(seq % 3), -1.0, 0.0],
                0,
                0,
                0.0,
            ));
        } else {
            let k = i32::from(seq);
            v.push(mk(
                seq,
                3,
                16,
                [0.0, 2.0, 0.0, f32::NAN],
                lat0 + 37 * k,
                lon0 - 53 * k,
                20.0 + f32::from(seq % 11),
            ));
        }
    }
    let seq = v.len() as u16;
    v.push(mk(seq, 3, 20, [0.0; 4], 0, 0, 0.0));
    v
}

fn json_f32(v: &Value) -> f32 {
    if v.is_null() {
        f32::NAN
    } else {
        v.as_f64().expect("number") as f32
    }
}

fn stored_item(v: &Value) -> MissionItem {
    let u = |k: &str| v[k].as_u64().unwrap_or_else(|| panic!("{k} in {v}"));
    let i = |k: &str| v[k].as_i64().unwrap_or_else(|| panic!("{k} in {v}"));
    MissionItem {
        seq: u("seq") as u16,
        frame: u("frame") as u8,
        command: u("command") as u16,
        current: u("current") as u8,
        autocontinue: u("autocontinue") as u8,
        param1: json_f32(&v["param1"]),
        param2: json_f32(&v["param2"]),
        param3: json_f32(&v["param3"]),
        param4: json_f32(&v["param4"]),
        x: i("x") as i32,
        y: i("y") as i32,
        z: json_f32(&v["z"]),
        mission_type: u("mission_type") as u8,
    }
}

/// The fake stored exactly `items` (ArduPilot: its own home as item 0).
fn assert_stored(fake: &Fake, items: &[MissionItem], flavor: Flavor) {
    let doc = fake.store();
    let stored: Vec<MissionItem> = doc["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(stored_item)
        .collect();
    assert_eq!(
        doc["count"].as_u64(),
        Some(items.len() as u64),
        "stored count\n{}",
        fake.log_tail()
    );
    assert_eq!(stored.len(), items.len());
    for (i, (s, w)) in stored.iter().zip(items).enumerate() {
        if i == 0 && flavor == Flavor::ArduPilot {
            assert_eq!(
                (s.frame, s.command),
                (0, 16),
                "ArduPilot keeps its home as item 0"
            );
            assert_eq!(s.x, (HOME_LAT * 1e7).round() as i32);
            continue;
        }
        assert!(
            s.same_as(w),
            "stored item {i} differs:\n stored {s:?}\n    sent {w:?}"
        );
    }
}

/// The fake's stored mission is empty (PX4) or just home (ArduPilot).
fn assert_stored_empty(fake: &Fake, flavor: Flavor) {
    let doc = fake.store();
    let want = u64::from(flavor == Flavor::ArduPilot);
    assert_eq!(
        doc["count"].as_u64(),
        Some(want),
        "{doc}\n{}",
        fake.log_tail()
    );
    assert_eq!(doc["uploads_completed"].as_u64(), Some(0));
}

fn flavor_arg(f: Flavor) -> &'static str {
    match f {
        Flavor::ArduPilot => "ardupilot",
        _ => "px4",
    }
}

const BOTH: [Flavor; 2] = [Flavor::ArduPilot, Flavor::Px4];

/// Upload + verify `n` items through a fake started with `extra` args; asserts
/// on our report and on the store. Returns the elapsed time.
async fn upload_verify_case(
    flavor: Flavor,
    n: usize,
    extra: &[&str],
    cfg: &TransferConfig,
) -> Duration {
    let mut args = vec!["--flavor", flavor_arg(flavor)];
    args.extend_from_slice(extra);
    let fake = Fake::start(&args);
    let link = connect(&fake.url()).await;
    assert_eq!(link.vehicle().flavor, flavor);
    assert_eq!(
        (link.vehicle().system_id, link.vehicle().component_id),
        (1, 1)
    );
    let items = mission(n, flavor);
    let t0 = Instant::now();
    let mut seen = Vec::new();
    let report = upload_and_verify_with_progress(&link, &items, cfg, &mut |p| seen.push(p))
        .await
        .unwrap_or_else(|e| panic!("{flavor:?} {extra:?}: {e}\n{}", fake.log_tail()));
    let elapsed = t0.elapsed();
    assert_eq!(report.upload.items, n);
    assert_eq!(report.download.items.len(), n);
    assert_eq!(report.home_skipped, flavor == Flavor::ArduPilot);
    assert_eq!(
        report.compared,
        n - usize::from(flavor == Flavor::ArduPilot)
    );
    // Progress went up to n for both phases.
    for op in [Operation::Upload, Operation::VerifyDownload] {
        let last = seen
            .iter()
            .rev()
            .find(|p| p.op == op)
            .expect("progress reported");
        assert_eq!((last.done, last.total), (n, n), "{op:?}");
    }
    assert_stored(&fake, &items, flavor);
    assert_eq!(fake.store()["uploads_completed"].as_u64(), Some(1));
    elapsed
}

// --- clean link, both flavours ----------------------------------------------------

#[tokio::test]
async fn upload_verify_download_clear_both_flavours() {
    for flavor in BOTH {
        let fake = Fake::start(&["--flavor", flavor_arg(flavor)]);
        let link = connect(&fake.url()).await;
        let items = mission(12, flavor);
        let report = upload_and_verify(&link, &items, &TransferConfig::default())
            .await
            .unwrap();
        assert_eq!(
            report.compared,
            if flavor == Flavor::ArduPilot { 11 } else { 12 }
        );
        assert_eq!(report.upload.stats.resends, 0, "clean link: nothing resent");
        assert_stored(&fake, &items, flavor);

        let dl = download_mission(&link, &TransferConfig::default())
            .await
            .unwrap();
        assert_eq!(dl.items.len(), 12);
        assert!(dl.items[5].same_as(&items[5]));

        clear_mission(&link, &TransferConfig::default())
            .await
            .unwrap();
        let doc = fake.store();
        assert_eq!(doc["clears"].as_u64(), Some(1));
        assert_eq!(
            doc["count"].as_u64(),
            Some(u64::from(flavor == Flavor::ArduPilot))
        );
        let dl = download_mission(&link, &TransferConfig::default())
            .await
            .unwrap();
        assert_eq!(dl.items.len(), usize::from(flavor == Flavor::ArduPilot));
    }
}

#[tokio::test]
async fn upload_twice_replaces_the_mission() {
    for flavor in BOTH {
        let fake = Fake::start(&["--flavor", flavor_arg(flavor)]);
        let link = connect(&fake.url()).await;
        upload_mission(&link, &mission(20, flavor), &fast())
            .await
            .unwrap();
        let second = mission(6, flavor);
        upload_and_verify(&link, &second, &fast()).await.unwrap();
        assert_stored(&fake, &second, flavor);
        assert_eq!(fake.store()["uploads_completed"].as_u64(), Some(2));
    }
}

// --- faulty links -----------------------------------------------------------------

#[tokio::test]
async fn loss_30_percent_both_flavours() {
    for (flavor, seed) in [(Flavor::ArduPilot, "1"), (Flavor::Px4, "2")] {
        let mut args = vec!["--drop", "0.3", "--seed", seed];
        args.extend_from_slice(&FAKE_FAST);
        upload_verify_case(flavor, 40, &args, &fast()).await;
    }
}

#[tokio::test]
async fn duplicates_and_reorder_both_flavours() {
    for (flavor, seed) in [(Flavor::ArduPilot, "3"), (Flavor::Px4, "4")] {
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
        upload_verify_case(flavor, 40, &args, &fast()).await;
    }
}

#[tokio::test]
async fn corruption_and_delay_both_flavours() {
    for (flavor, seed) in [(Flavor::ArduPilot, "5"), (Flavor::Px4, "6")] {
        let mut args = vec!["--corrupt", "0.2", "--delay-ms", "40", "--seed", seed];
        args.extend_from_slice(&FAKE_FAST);
        upload_verify_case(flavor, 25, &args, &fast()).await;
    }
}

#[tokio::test]
async fn legacy_requests_both_flavours() {
    for flavor in BOTH {
        upload_verify_case(flavor, 15, &["--legacy"], &fast()).await;
        upload_verify_case(
            flavor,
            15,
            &[
                "--legacy",
                "--drop",
                "0.2",
                "--seed",
                "7",
                "--request-timeout",
                "0.1",
            ],
            &fast(),
        )
        .await;
    }
}

/// 2,000 items with 20 % of the datagrams lost each way: about one round trip in
/// three fails, so the re-request timers of both sides are tightened to 30 ms.
async fn big_mission_case(flavor: Flavor, seed: &str) {
    let cfg = TransferConfig {
        item_timeout: Duration::from_millis(30),
        ..fast()
    };
    let args = [
        "--drop",
        "0.2",
        "--seed",
        seed,
        "--request-timeout",
        "0.03",
        "--request-retries",
        "100",
    ];
    let took = upload_verify_case(flavor, 2000, &args, &cfg).await;
    assert!(took < Duration::from_secs(150), "{flavor:?}: {took:?}");
}

#[tokio::test]
async fn mission_of_2000_items_under_20_percent_loss_px4() {
    big_mission_case(Flavor::Px4, "8").await;
}

#[tokio::test]
async fn mission_of_2000_items_under_20_percent_loss_ardupilot() {
    big_mission_case(Flavor::ArduPilot, "9").await;
}

// --- failures ---------------------------------------------------------------------

#[tokio::test]
async fn silent_vehicle_is_a_link_error() {
    // A port nobody listens on.
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("udpout:127.0.0.1:{port}");
    let cfg = LinkConfig {
        heartbeat_timeout: Duration::from_millis(1500),
        ..LinkConfig::new(&url)
    };
    let t0 = Instant::now();
    let e = Link::connect(cfg).await.unwrap_err();
    eprintln!("{e}");
    assert!(t0.elapsed() < Duration::from_secs(4));
    assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
    assert_eq!(e.exit_code(), 4);
    let text = e.to_string();
    assert!(
        text.starts_with(&format!(
            "no heartbeat from a vehicle at {url} within 1.5 s"
        )),
        "{text}"
    );
}

#[tokio::test]
async fn vehicle_that_stops_answering_times_out() {
    let fake = Fake::start(&["--flavor", "px4"]);
    let link = connect(&fake.url()).await;
    drop(fake); // killed: the link stays open, nothing answers any more
    let cfg = TransferConfig {
        timeout: Duration::from_secs(1),
        count_retries: 3,
        ..fast()
    };
    let t0 = Instant::now();
    let e = upload_mission(&link, &mission(5, Flavor::Px4), &cfg)
        .await
        .unwrap_err();
    eprintln!("{e}");
    assert!(t0.elapsed() < Duration::from_secs(6), "{:?}", t0.elapsed());
    assert!(e.to_string().contains("link lost?"), "{e}");
    assert!(
        matches!(
            e,
            LinkError::Timeout {
                op: Operation::Upload,
                source: TransferError::Timeout { resends: 3, .. },
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.exit_code(), 4);
}

#[tokio::test]
async fn bad_url_is_bad_input() {
    for url in ["udp:127.0.0.1:14550", "udpout:127.0.0.1", "nonsense"] {
        let e = Link::connect(LinkConfig::new(url)).await.unwrap_err();
        eprintln!("{e}");
        assert!(matches!(e, LinkError::BadUrl { .. }), "{url}: {e}");
        assert_eq!(e.exit_code(), 2);
    }
}

#[tokio::test]
async fn nack_no_space_both_flavours() {
    for flavor in BOTH {
        let fake = Fake::start(&["--flavor", flavor_arg(flavor), "--max-items", "5"]);
        let link = connect(&fake.url()).await;
        let e = upload_and_verify(&link, &mission(10, flavor), &fast())
            .await
            .unwrap_err();
        eprintln!("{e}");
        match &e {
            LinkError::Rejected {
                op: Operation::Upload,
                source:
                    TransferError::Rejected {
                        result: MissionResult::NoSpace,
                    },
            } => {}
            other => panic!("{flavor:?}: {other}"),
        }
        assert_eq!(e.exit_code(), 5);
        assert!(e.to_string().contains("MAV_MISSION_NO_SPACE"), "{e}");
        assert_stored_empty(&fake, flavor);
        // Within the limit it works.
        let small = mission(5, flavor);
        upload_and_verify(&link, &small, &fast()).await.unwrap();
        assert_stored(&fake, &small, flavor);
    }
}

#[tokio::test]
async fn nack_unsupported_command() {
    for flavor in BOTH {
        let fake = Fake::start(&["--flavor", flavor_arg(flavor)]);
        let link = connect(&fake.url()).await;
        let mut items = mission(6, flavor);
        items[3].command = 183; // MAV_CMD_DO_SET_SERVO: in the dialect, not in the fake
        items[3].frame = 2;
        let e = upload_mission(&link, &items, &fast()).await.unwrap_err();
        eprintln!("{e}");
        assert!(
            matches!(
                &e,
                LinkError::Rejected {
                    source: TransferError::Rejected {
                        result: MissionResult::Unsupported
                    },
                    ..
                }
            ),
            "{flavor:?}: {e}"
        );
        assert_eq!(e.exit_code(), 5);
        assert_eq!(fake.store()["uploads_completed"].as_u64(), Some(0));
    }
}

// --- signing ------------------------------------------------------------------------

const KEY: [u8; 32] = *b"isac-planner test key, 32 bytes!";

#[tokio::test]
async fn signing_required_without_key_fails() {
    for flavor in BOTH {
        // The fake sends to us (udpin on our side), so its signed heartbeats arrive
        // and the failure comes from the mission protocol, with a signing hint.
        let dir = tempfile::tempdir().unwrap();
        let kf = key_file(dir.path(), &KEY);
        let port = free_udp_port();
        let fake = Fake::start_sending_to(
            port,
            &["--flavor", flavor_arg(flavor), "--require-signing", &kf],
        );
        let link = connect(&format!("udpin:127.0.0.1:{port}")).await;
        assert!(link.vehicle().signed, "the fake signs its heartbeats");
        let cfg = TransferConfig {
            count_retries: 3,
            ..fast()
        };
        let e = upload_and_verify(&link, &mission(5, flavor), &cfg)
            .await
            .unwrap_err();
        eprintln!("{e}");
        assert!(matches!(e, LinkError::Timeout { .. }), "{e}");
        assert_eq!(e.exit_code(), 4);
        assert!(e.to_string().contains("signing key"), "{e}");
        assert_stored_empty(&fake, flavor);
    }
    // We send first (udpout): the fake never learns our address and stays silent.
    let dir = tempfile::tempdir().unwrap();
    let kf = key_file(dir.path(), &KEY);
    let fake = Fake::start(&["--require-signing", &kf]);
    let cfg = LinkConfig {
        heartbeat_timeout: Duration::from_millis(1500),
        ..LinkConfig::new(fake.url())
    };
    let e = Link::connect(cfg).await.unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
    assert!(e.to_string().contains("signing"), "{e}");
    assert_eq!(e.exit_code(), 4);
    assert_stored_empty(&fake, Flavor::ArduPilot);
}

#[tokio::test]
async fn signing_with_wrong_key_fails() {
    let mut wrong = KEY;
    wrong[0] ^= 0x55;
    // The fake sends to us: its heartbeats fail our signature check.
    let dir = tempfile::tempdir().unwrap();
    let kf = key_file(dir.path(), &KEY);
    let port = free_udp_port();
    let fake = Fake::start_sending_to(port, &["--flavor", "px4", "--require-signing", &kf]);
    let cfg = LinkConfig {
        signing_key: Some(wrong),
        heartbeat_timeout: Duration::from_millis(2500),
        ..LinkConfig::new(format!("udpin:127.0.0.1:{port}"))
    };
    let e = Link::connect(cfg).await.unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
    assert!(e.to_string().contains("is the signing key right?"), "{e}");
    assert_eq!(e.exit_code(), 4);
    assert_stored_empty(&fake, Flavor::Px4);

    // We send first with the wrong key: the fake rejects everything.
    let fake = Fake::start(&["--require-signing", &kf]);
    let cfg = LinkConfig {
        signing_key: Some(wrong),
        heartbeat_timeout: Duration::from_millis(1500),
        ..LinkConfig::new(fake.url())
    };
    let e = Link::connect(cfg).await.unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
    assert!(e.to_string().contains("signing"), "{e}");
    assert_stored_empty(&fake, Flavor::ArduPilot);
}

#[tokio::test]
async fn signing_with_correct_key_succeeds() {
    for flavor in BOTH {
        let dir = tempfile::tempdir().unwrap();
        let kf = key_file(dir.path(), &KEY);
        let mut args = vec![
            "--flavor",
            flavor_arg(flavor),
            "--require-signing",
            &kf,
            "--drop",
            "0.1",
            "--duplicate",
            "0.1",
            "--seed",
            "11",
        ];
        args.extend_from_slice(&FAKE_FAST);
        let fake = Fake::start(&args);
        let cfg = LinkConfig {
            signing_key: Some(KEY),
            ..link_cfg(&fake.url())
        };
        let link = Link::connect(cfg)
            .await
            .unwrap_or_else(|e| panic!("{e}\n{}", fake.log_tail()));
        assert!(link.vehicle().signed);
        let items = mission(30, flavor);
        upload_and_verify(&link, &items, &fast())
            .await
            .unwrap_or_else(|e| panic!("{flavor:?}: {e}\n{}", fake.log_tail()));
        assert_stored(&fake, &items, flavor);
        let s = link.stats();
        assert_eq!(s.dropped_bad_signature, 0, "{s:?}");
    }
}

fn free_udp_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}
