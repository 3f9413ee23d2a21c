//! The link layer against the fake autopilot (`sitl/fake_autopilot.py`, pymavlink):
//! uploads with verification on both flavours, lossy / duplicating / reordering
//! links, legacy requests, a silent vehicle, NACKs and
//! MAVLink 2 signing. Every test asserts on the fake's stored mission (its
//! `--store` JSON), not only on what our side reports. The 2,000-item mission
//! is flown through the binary in tests/cli_upload.rs.
//!
//! Needs `sitl/.venv` (run `sitl/setup.sh`); a missing venv fails the tests.

use crate::common;

use std::time::{Duration, Instant};

use common::{free_udp_port, key_file, vendor_store, Fake, HOME_LAT, HOME_LON};
use isac_planner::link::{
    clear_mission, download_mission, upload_and_verify, upload_and_verify_with_progress,
    upload_mission, upload_mission_with_progress, Link, LinkAddress, LinkConfig, LinkError,
    Operation, ProgressEvent, TransferConfig, TransferError,
};
use isac_planner::mission::{Autopilot, MissionItem};
use mavlink::dialects::ardupilotmega::MavMissionResult;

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

/// The address of a URL the tests know to be well formed.
fn addr(url: &str) -> LinkAddress {
    url.parse()
        .unwrap_or_else(|e| panic!("{url} does not parse: {e}"))
}

fn link_cfg(url: &str) -> LinkConfig {
    LinkConfig {
        heartbeat_timeout: Duration::from_secs(5),
        ..LinkConfig::new(addr(url))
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
fn mission(n: usize, flavor: Autopilot) -> Vec<MissionItem> {
    assert!(n >= 4);
    let lat0 = (HOME_LAT * 1e7) as i32;
    let lon0 = (HOME_LON * 1e7) as i32;
    let mut v = Vec::with_capacity(n);
    if flavor == Autopilot::Ardupilot {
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

/// The fake stored exactly `items` (ArduPilot: its own home as item 0).
fn assert_stored(fake: &Fake, items: &[MissionItem], flavor: Autopilot) {
    let doc = fake.store();
    let stored = fake.stored_items();
    assert_eq!(
        doc["count"].as_u64(),
        Some(items.len() as u64),
        "stored count\n{}",
        fake.log_tail()
    );
    assert_eq!(stored.len(), items.len());
    for (i, (s, w)) in stored.iter().zip(items).enumerate() {
        if i == 0 && flavor == Autopilot::Ardupilot {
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
fn assert_stored_empty(fake: &Fake, flavor: Autopilot) {
    let doc = fake.store();
    let want = u64::from(flavor == Autopilot::Ardupilot);
    assert_eq!(
        doc["count"].as_u64(),
        Some(want),
        "{doc}\n{}",
        fake.log_tail()
    );
    assert_eq!(doc["uploads_completed"].as_u64(), Some(0));
}

fn flavor_arg(f: Autopilot) -> &'static str {
    f.as_str()
}

const BOTH: [Autopilot; 2] = [Autopilot::Ardupilot, Autopilot::Px4];

/// Upload + verify `n` items through a fake started with `extra` args; asserts
/// on our report and on the store. Returns the elapsed time.
async fn upload_verify_case(
    flavor: Autopilot,
    n: usize,
    extra: &[&str],
    cfg: &TransferConfig,
) -> Duration {
    let mut args = vec!["--flavor", flavor_arg(flavor)];
    args.extend_from_slice(extra);
    let fake = Fake::start(&args);
    let link = connect(&fake.url()).await;
    assert_eq!(link.vehicle().flavor, Some(flavor));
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
    assert_eq!(report.home_skipped, flavor == Autopilot::Ardupilot);
    assert_eq!(
        report.compared,
        n - usize::from(flavor == Autopilot::Ardupilot)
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
            if flavor == Autopilot::Ardupilot {
                11
            } else {
                12
            }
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
            Some(u64::from(flavor == Autopilot::Ardupilot))
        );
        let dl = download_mission(&link, &TransferConfig::default())
            .await
            .unwrap();
        assert_eq!(dl.items.len(), usize::from(flavor == Autopilot::Ardupilot));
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
    for (flavor, seed) in [(Autopilot::Ardupilot, "1"), (Autopilot::Px4, "2")] {
        let mut args = vec!["--drop", "0.3", "--seed", seed];
        args.extend_from_slice(&FAKE_FAST);
        upload_verify_case(flavor, 40, &args, &fast()).await;
    }
}

#[tokio::test]
async fn duplicates_and_reorder_both_flavours() {
    for (flavor, seed) in [(Autopilot::Ardupilot, "3"), (Autopilot::Px4, "4")] {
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
    for (flavor, seed) in [(Autopilot::Ardupilot, "5"), (Autopilot::Px4, "6")] {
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
        ..LinkConfig::new(addr(&url))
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
    let e = upload_mission(&link, &mission(5, Autopilot::Px4), &cfg)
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
    // A URL of the wrong form is rejected when it is parsed, before any socket.
    for url in ["udp:127.0.0.1:14550", "udpout:127.0.0.1", "nonsense"] {
        let e = LinkError::from(url.parse::<LinkAddress>().unwrap_err());
        eprintln!("{e}");
        assert!(matches!(e, LinkError::BadUrl { .. }), "{url}: {e}");
        assert!(e.to_string().contains("bad link URL"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }
    // A well-formed one that names an address this machine cannot bind
    // (TEST-NET-3, not local) fails when connecting, as bad input too.
    let e = Link::connect(LinkConfig::new(addr("udpin:203.0.113.7:14550")))
        .await
        .unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, LinkError::BadUrl { .. }), "{e}");
    assert_eq!(e.exit_code(), 2);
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
                        result: MavMissionResult::MAV_MISSION_NO_SPACE,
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
                        result: MavMissionResult::MAV_MISSION_UNSUPPORTED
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
        ..LinkConfig::new(addr(&fake.url()))
    };
    let e = Link::connect(cfg).await.unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
    assert!(e.to_string().contains("signing"), "{e}");
    assert_eq!(e.exit_code(), 4);
    assert_stored_empty(&fake, Autopilot::Ardupilot);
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
        ..LinkConfig::new(addr(&format!("udpin:127.0.0.1:{port}")))
    };
    let e = Link::connect(cfg).await.unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
    assert!(e.to_string().contains("is the signing key right?"), "{e}");
    assert_eq!(e.exit_code(), 4);
    assert_stored_empty(&fake, Autopilot::Px4);

    // We send first with the wrong key: the fake rejects everything.
    let fake = Fake::start(&["--require-signing", &kf]);
    let cfg = LinkConfig {
        signing_key: Some(wrong),
        heartbeat_timeout: Duration::from_millis(1500),
        ..LinkConfig::new(addr(&fake.url()))
    };
    let e = Link::connect(cfg).await.unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
    assert!(e.to_string().contains("signing"), "{e}");
    assert_stored_empty(&fake, Autopilot::Ardupilot);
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

// --- issue 18: undecodable items, adaptive timeouts, restarts -----------------------

#[tokio::test]
async fn download_keeps_an_item_outside_the_dialect() {
    // The vehicle holds command 50000 in frame 99 as item 1: it is kept with
    // its numbers, not dropped and re-requested until the transfer gives up.
    let dir = common::temp_dir();
    let store = vendor_store(dir.path());
    let store = store.to_str().unwrap();
    let fake = Fake::start(&["--flavor", "px4", "--store", store, "--load-store"]);
    let link = connect(&fake.url()).await;
    let dl = download_mission(&link, &TransferConfig::default())
        .await
        .unwrap_or_else(|e| panic!("{e}\n{}", fake.log_tail()));
    assert_eq!(dl.items.len(), 3);
    let v = &dl.items[1];
    assert_eq!((v.seq, v.command, v.frame), (1, 50_000, 99));
    assert_eq!((v.param1, v.z), (1.5, 7.25));
    assert_eq!(v.x, (HOME_LAT * 1e7) as i32 + 1);
    assert_eq!((dl.items[0].command, dl.items[2].command), (22, 16));
    assert_eq!(dl.stats.unknown_items, 1);
    assert_eq!(dl.stats.resends, 0, "{:?}", dl.stats);
    assert!(
        link.stats().undecodable >= 1,
        "the crate could not decode it"
    );
}

#[tokio::test]
async fn adaptive_upload_through_30_percent_loss_with_the_spec_timings_of_the_vehicle() {
    // The fake re-requests after its default 1.5 s and cancels after 5: with
    // the fixed 1.5 s each loss cost seconds (issue 18: 78 s for 65 items);
    // the adaptive timeout makes it round trips. 24 items, two seeds per flavour.
    for (flavor, seed) in [
        (Autopilot::Ardupilot, "1"),
        (Autopilot::Ardupilot, "2"),
        (Autopilot::Px4, "3"),
        (Autopilot::Px4, "4"),
    ] {
        let t = upload_verify_case(
            flavor,
            24,
            &["--drop", "0.3", "--seed", seed],
            &TransferConfig::default(),
        )
        .await;
        assert!(t < Duration::from_secs(8), "{flavor:?} seed {seed}: {t:?}");
    }
}

#[tokio::test]
async fn vehicle_cancels_mid_upload_and_the_upload_restarts() {
    // The fake ends the first two attempts with OPERATION_CANCELLED when item
    // 3 is due: two restarts, reported as progress events, then verified.
    for flavor in BOTH {
        let fake = Fake::start(&[
            "--flavor",
            flavor_arg(flavor),
            "--cancel-at",
            "3",
            "--cancel-times",
            "2",
        ]);
        let link = connect(&fake.url()).await;
        let items = mission(8, flavor);
        let mut seen = Vec::new();
        let r =
            upload_and_verify_with_progress(&link, &items, &TransferConfig::default(), &mut |p| {
                seen.push(p)
            })
            .await
            .unwrap_or_else(|e| panic!("{flavor:?}: {e}\n{}", fake.log_tail()));
        assert_eq!(r.upload.stats.restarts, 2);
        let restarts: Vec<_> = seen
            .iter()
            .filter_map(|p| match p.event {
                ProgressEvent::Restarted(r) => Some((p.op, r.attempt, r.max, r.cause, r.done)),
                ProgressEvent::Items => None,
            })
            .collect();
        let cancelled = MavMissionResult::MAV_MISSION_OPERATION_CANCELLED;
        assert_eq!(
            restarts,
            [
                (Operation::Upload, 1, 3, cancelled, 3),
                (Operation::Upload, 2, 3, cancelled, 3)
            ]
        );
        assert_stored(&fake, &items, flavor);
        assert_eq!(fake.store()["uploads_completed"].as_u64(), Some(1));
    }
}

#[tokio::test]
async fn vehicle_that_keeps_cancelling_is_refused_after_three_restarts() {
    let fake = Fake::start(&["--flavor", "px4", "--cancel-at", "2", "--cancel-times", "9"]);
    let link = connect(&fake.url()).await;
    let mut restarts = 0;
    let e = upload_mission_with_progress(
        &link,
        &mission(5, Autopilot::Px4),
        &TransferConfig::default(),
        &mut |p| restarts += usize::from(matches!(p.event, ProgressEvent::Restarted(_))),
    )
    .await
    .unwrap_err();
    assert_eq!(restarts, 3);
    assert_eq!(e.exit_code(), 5, "{e}");
    assert!(
        matches!(
            e,
            LinkError::Rejected {
                op: Operation::Upload,
                source: TransferError::Rejected {
                    result: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
                }
            }
        ),
        "{e}"
    );
    assert_eq!(fake.store()["uploads_completed"].as_u64(), Some(0));
}
