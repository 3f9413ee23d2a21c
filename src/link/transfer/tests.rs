//! Tests of the transfer state machines, with a fake clock and no sockets.

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use super::*;
use crate::mission::item::{
    MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_RELATIVE_ALT,
};
use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, HEARTBEAT_DATA, MISSION_REQUEST_DATA, PARAM_VALUE_DATA,
};
use proptest::prelude::*;

const VS: u8 = 1; // vehicle system
const VC: u8 = 1; // vehicle component
const GCS: u8 = 255;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn hdr(sys: u8, comp: u8) -> MavHeader {
    MavHeader {
        system_id: u32::from(sys),
        component_id: comp,
        sequence: 0,
    }
}

fn vehicle() -> MavHeader {
    hdr(VS, VC)
}

fn item(seq: u16) -> MissionItem {
    MissionItem {
        seq,
        frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
        command: if seq == 0 {
            MAV_CMD_NAV_TAKEOFF
        } else {
            MAV_CMD_NAV_WAYPOINT
        },
        current: u8::from(seq == 0),
        autocontinue: 1,
        param1: 0.0,
        param2: f32::NAN,
        param3: 0.0,
        param4: f32::NAN,
        x: 473_977_420 + i32::from(seq),
        y: 85_455_940 - i32::from(seq),
        z: 30.0 + f32::from(seq),
        mission_type: 0,
    }
}

fn items(n: u16) -> Vec<MissionItem> {
    (0..n).map(item).collect()
}

fn cfg() -> TransferConfig {
    TransferConfig::default()
}

fn req_int(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: GCS,
        target_component: 190,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

fn req_legacy(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
        seq,
        target_system: GCS,
        target_component: 190,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

fn ack_msg(result: MissionResult) -> MavMessage {
    ack(GCS, 190, result)
}

fn count_msg(count: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count,
        target_system: GCS,
        target_component: 190,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

fn item_int(it: &MissionItem) -> MavMessage {
    item_to_message(it, GCS, 190).unwrap()
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())
}

/// The single item a machine sent, as (seq, MISSION_ITEM_INT).
fn sent_item_seq(out: &[MavMessage]) -> u16 {
    assert_eq!(out.len(), 1, "expected one message, got {out:?}");
    match &out[0] {
        MavMessage::MISSION_ITEM_INT(d) => d.seq,
        other => panic!("expected MISSION_ITEM_INT, got {other:?}"),
    }
}

fn is_count(out: &[MavMessage], n: u16) -> bool {
    matches!(out, [MavMessage::MISSION_COUNT(d)] if d.count == n)
}

fn requested_seq(out: &[MavMessage]) -> u16 {
    match out {
        [MavMessage::MISSION_REQUEST_INT(d)] => d.seq,
        other => panic!("expected one MISSION_REQUEST_INT, got {other:?}"),
    }
}

fn is_ack(out: &[MavMessage], result: MissionResult) -> bool {
    matches!(out, [MavMessage::MISSION_ACK(d)] if d.mavtype == result.to_mav())
}

fn started_upload(n: u16) -> Upload {
    let mut up = Upload::new(&items(n), VS, VC, cfg()).unwrap();
    let out = up.start(ms(0));
    assert!(is_count(&out, n));
    up
}

// --- upload ----------------------------------------------------------------

#[test]
fn upload_sends_count_with_extensions() {
    let mut up = Upload::new(&items(3), VS, VC, cfg()).unwrap();
    let out = up.start(ms(0));
    match out.as_slice() {
        [MavMessage::MISSION_COUNT(d)] => {
            assert_eq!(d.count, 3);
            assert_eq!((d.target_system, d.target_component), (VS, VC));
            assert_eq!(d.mission_type, MavMissionType::MAV_MISSION_TYPE_MISSION);
            assert_eq!(d.opaque_id, 0);
        }
        other => panic!("{other:?}"),
    }
    assert!(up.start(ms(10)).is_empty(), "start twice does nothing");
    assert_eq!(up.progress(), (0, 3));
    assert!(up.outcome().is_none());
}

#[test]
fn upload_happy_path() {
    let mut up = started_upload(3);
    for seq in 0..3 {
        let out = up.on_message(&vehicle(), &req_int(seq), ms(100 * u64::from(seq + 1)));
        assert_eq!(sent_item_seq(&out), seq);
        assert_eq!(up.progress(), (usize::from(seq) + 1, 3));
    }
    assert!(up.outcome().is_none(), "no success before the ack");
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(400));
    assert_eq!(up.outcome(), Some(&Ok(())));
    // After the end nothing is sent any more.
    assert!(up.on_tick(ms(60_000)).is_empty());
    assert!(up
        .on_message(&vehicle(), &req_int(0), ms(60_001))
        .is_empty());
}

#[test]
fn item_sent_carries_all_fields() {
    let mut up = started_upload(2);
    let out = up.on_message(&vehicle(), &req_int(1), ms(10));
    let MavMessage::MISSION_ITEM_INT(d) = &out[0] else {
        panic!()
    };
    assert_eq!((d.target_system, d.target_component), (VS, VC));
    assert_eq!(d.command, MavCmd::MAV_CMD_NAV_WAYPOINT);
    assert_eq!(d.frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT);
    assert!(item_from_int(d).same_as(&item(1)));
    assert_eq!(item_from_int(d).mission_type, 0);
}

#[test]
fn count_resent_after_timeout() {
    let mut up = started_upload(2);
    assert!(up.on_tick(ms(1499)).is_empty());
    assert!(is_count(&up.on_tick(ms(1500)), 2));
    assert!(up.on_tick(ms(2999)).is_empty());
    assert!(is_count(&up.on_tick(ms(3000)), 2));
    assert_eq!(up.stats().resends, 2);
}

#[test]
fn count_gives_up_after_retries() {
    let mut up = started_upload(2);
    let mut resends = 0;
    let mut t = 0;
    while up.outcome().is_none() {
        t += 50;
        let out = up.on_tick(ms(t));
        if is_count(&out, 2) {
            resends += 1;
        }
        assert!(t < 60_000, "never gave up");
    }
    assert_eq!(resends, 5);
    assert_eq!(t, 9000, "gives up after (5 + 1) × 1500 ms");
    match up.outcome() {
        Some(Err(TransferError::Timeout {
            waiting_for: Waiting::FirstRequest,
            resends: 5,
            ..
        })) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn give_up_tells_vehicle_we_cancelled() {
    let mut up = started_upload(1);
    let out = up.on_tick(ms(9000));
    assert!(is_ack(&out, MissionResult::OperationCancelled));
    assert!(matches!(
        up.outcome(),
        Some(Err(TransferError::Timeout { .. }))
    ));
}

#[test]
fn retries_are_configurable() {
    let c = TransferConfig {
        timeout: ms(300),
        count_retries: 2,
        ..cfg()
    };
    let mut up = Upload::new(&items(1), VS, VC, c).unwrap();
    up.start(ms(0));
    assert!(is_count(&up.on_tick(ms(300)), 1));
    assert!(is_count(&up.on_tick(ms(600)), 1));
    up.on_tick(ms(900));
    assert!(matches!(
        up.outcome(),
        Some(Err(TransferError::Timeout { resends: 2, .. }))
    ));
}

#[test]
fn mid_transfer_gives_up_after_item_retries() {
    let mut up = started_upload(3);
    up.on_message(&vehicle(), &req_int(0), ms(100));
    let mut resent = 0;
    let mut t = 100;
    while up.outcome().is_none() {
        t += 50;
        let out = up.on_tick(ms(t));
        if !out.is_empty() && matches!(out[0], MavMessage::MISSION_ITEM_INT(_)) {
            assert_eq!(sent_item_seq(&out), 0, "the last item sent is resent");
            resent += 1;
        }
    }
    assert_eq!(resent, 10);
    assert_eq!(t, 100 + 11 * 1500);
    assert!(matches!(
        up.outcome(),
        Some(Err(TransferError::Timeout {
            waiting_for: Waiting::NextRequest { after: 0 },
            resends: 10,
            ..
        }))
    ));
}

#[test]
fn progress_resets_retries() {
    let mut up = started_upload(3);
    up.on_tick(ms(1500));
    up.on_tick(ms(3000));
    up.on_message(&vehicle(), &req_int(0), ms(3100));
    // 10 item retries from here, not 5 - 2 count retries.
    up.on_tick(ms(3100 + 1500 * 10));
    assert!(up.outcome().is_none());
    up.on_tick(ms(3100 + 1500 * 11));
    assert!(up.outcome().is_some());
}

#[test]
fn ack_too_early_is_an_error() {
    let mut up = started_upload(3);
    up.on_message(&vehicle(), &req_int(0), ms(10));
    up.on_message(&vehicle(), &req_int(1), ms(20));
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(30));
    assert_eq!(
        up.outcome(),
        Some(&Err(TransferError::AckTooEarly {
            requested: 2,
            count: 3
        }))
    );
    let text = up.outcome().unwrap().as_ref().unwrap_err().to_string();
    assert!(text.contains("ack too early"), "{text}");
}

#[test]
fn ack_before_any_request_is_too_early() {
    let mut up = started_upload(2);
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(10));
    assert_eq!(
        up.outcome(),
        Some(&Err(TransferError::AckTooEarly {
            requested: 0,
            count: 2
        }))
    );
}

#[test]
fn empty_mission_accepted_on_ack() {
    let mut up = started_upload(0);
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(10));
    assert_eq!(up.outcome(), Some(&Ok(())));
}

#[test]
fn out_of_order_requests_all_needed_before_success() {
    let mut up = started_upload(3);
    for seq in [0, 2, 1] {
        assert_eq!(
            sent_item_seq(&up.on_message(&vehicle(), &req_int(seq), ms(10))),
            seq
        );
    }
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(20));
    assert_eq!(up.outcome(), Some(&Ok(())));
}

#[test]
fn random_messages_do_not_crash_or_count() {
    let mut up = started_upload(2);
    let noise = [
        heartbeat(),
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA::default()),
        count_msg(7),
        item_int(&item(0)),
        MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA::default()),
        MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA::default()),
    ];
    for (i, m) in noise.iter().enumerate() {
        assert!(up.on_message(&vehicle(), m, ms(i as u64)).is_empty());
        assert!(up.on_message(&hdr(42, 1), m, ms(i as u64)).is_empty());
    }
    assert!(up.outcome().is_none());
    assert!(!up.heard_from_target());
    // Still a working upload.
    assert_eq!(
        sent_item_seq(&up.on_message(&vehicle(), &req_int(0), ms(100))),
        0
    );
    assert!(up.heard_from_target());
}

#[test]
fn messages_from_others_or_for_others_ignored() {
    let mut up = started_upload(1);
    // Another system, another component of the vehicle.
    assert!(up.on_message(&hdr(2, 1), &req_int(0), ms(1)).is_empty());
    assert!(up.on_message(&hdr(VS, 2), &req_int(0), ms(1)).is_empty());
    // Addressed to another GCS.
    let mut other = req_int(0);
    if let MavMessage::MISSION_REQUEST_INT(d) = &mut other {
        d.target_system = 254;
    }
    assert!(up.on_message(&vehicle(), &other, ms(1)).is_empty());
    // Geofence transfer.
    let mut fence = req_int(0);
    if let MavMessage::MISSION_REQUEST_INT(d) = &mut fence {
        d.mission_type = MavMissionType::MAV_MISSION_TYPE_FENCE;
    }
    assert!(up.on_message(&vehicle(), &fence, ms(1)).is_empty());
    let mut fence_ack = ack_msg(MissionResult::Accepted);
    if let MavMessage::MISSION_ACK(d) = &mut fence_ack {
        d.mission_type = MavMissionType::MAV_MISSION_TYPE_FENCE;
    }
    up.on_message(&vehicle(), &fence_ack, ms(1));
    // Acks from others.
    up.on_message(&hdr(2, 1), &ack_msg(MissionResult::NoSpace), ms(1));
    assert!(up.outcome().is_none());
    assert_eq!(up.progress(), (0, 1));
    // Broadcast target (0) is accepted.
    let mut bcast = req_int(0);
    if let MavMessage::MISSION_REQUEST_INT(d) = &mut bcast {
        d.target_system = 0;
    }
    assert_eq!(sent_item_seq(&up.on_message(&vehicle(), &bcast, ms(2))), 0);
}

#[test]
fn request_for_earlier_item_answered_again() {
    let mut up = started_upload(3);
    up.on_message(&vehicle(), &req_int(0), ms(10));
    up.on_message(&vehicle(), &req_int(1), ms(20));
    assert_eq!(
        sent_item_seq(&up.on_message(&vehicle(), &req_int(0), ms(30))),
        0
    );
    assert_eq!(
        sent_item_seq(&up.on_message(&vehicle(), &req_int(1), ms(40))),
        1
    );
    assert_eq!(up.stats().duplicates, 2);
    assert_eq!(up.progress(), (2, 3));
    up.on_message(&vehicle(), &req_int(2), ms(50));
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(60));
    assert_eq!(up.outcome(), Some(&Ok(())));
}

#[test]
fn duplicate_requests_do_not_stall_forever() {
    // A vehicle re-requesting the same item forever: the patience window is
    // measured from the last progress, so the upload still ends.
    let mut up = started_upload(3);
    up.on_message(&vehicle(), &req_int(0), ms(0));
    let mut t = 0;
    while up.outcome().is_none() {
        t += 100;
        up.on_message(&vehicle(), &req_int(0), ms(t));
        up.on_tick(ms(t));
        assert!(t < 100_000);
    }
    assert!(matches!(
        up.outcome(),
        Some(Err(TransferError::Timeout { .. }))
    ));
}

#[test]
fn request_beyond_the_end_is_an_error() {
    let mut up = started_upload(3);
    up.on_message(&vehicle(), &req_int(0), ms(10));
    let out = up.on_message(&vehicle(), &req_int(3), ms(20));
    assert!(is_ack(&out, MissionResult::InvalidSequence));
    let err = up.outcome().unwrap().as_ref().unwrap_err().clone();
    assert_eq!(err, TransferError::RequestOutOfRange { seq: 3, count: 3 });
    assert!(
        err.to_string().contains("MAV_MISSION_INVALID_SEQUENCE"),
        "{err}"
    );
}

#[test]
fn each_mission_result_mapped() {
    for (code, &result) in MissionResult::ALL.iter().enumerate() {
        assert_eq!(result.code() as usize, code);
        assert_eq!(MissionResult::from_code(code as u8), Some(result));
        assert_eq!(MissionResult::from_mav(result.to_mav()), result);
        assert_eq!(result.to_mav() as usize, code);
        assert!(result.to_string().starts_with("MAV_MISSION_"));
        assert_eq!(
            result.to_string(),
            format!("{:?}", result.to_mav()),
            "spec name"
        );
    }
    assert_eq!(MissionResult::from_code(16), None);
    assert_eq!(MissionResult::NoSpace.to_string(), "MAV_MISSION_NO_SPACE");

    for &result in &MissionResult::ALL {
        if matches!(
            result,
            MissionResult::Accepted | MissionResult::InvalidSequence
        ) {
            continue;
        }
        let mut up = started_upload(2);
        up.on_message(&vehicle(), &req_int(0), ms(10));
        up.on_message(&vehicle(), &ack_msg(result), ms(20));
        let err = up.outcome().unwrap().as_ref().unwrap_err().clone();
        assert_eq!(err, TransferError::Rejected { result });
        assert!(err.to_string().contains(result.spec_name()), "{err}");
    }
}

#[test]
fn stray_invalid_sequence_ack_tolerated() {
    let mut up = started_upload(2);
    up.on_message(&vehicle(), &ack_msg(MissionResult::InvalidSequence), ms(5));
    up.on_message(&vehicle(), &req_int(0), ms(10));
    up.on_message(&vehicle(), &ack_msg(MissionResult::InvalidSequence), ms(15));
    assert!(up.outcome().is_none());
    up.on_message(&vehicle(), &req_int(1), ms(20));
    up.on_message(&vehicle(), &ack_msg(MissionResult::InvalidSequence), ms(25));
    assert!(up.outcome().is_none());
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(30));
    assert_eq!(up.outcome(), Some(&Ok(())));
    assert_eq!(up.stats().stray_acks, 3);
}

#[test]
fn final_ack_lost_resends_last_item() {
    let mut up = started_upload(3);
    for seq in 0..3 {
        up.on_message(&vehicle(), &req_int(seq), ms(10 * u64::from(seq)));
    }
    // The ACCEPTED ack is lost: after the timeout the last item goes out again.
    assert!(up.on_tick(ms(1000)).is_empty());
    assert_eq!(sent_item_seq(&up.on_tick(ms(1520))), 2);
    assert_eq!(sent_item_seq(&up.on_tick(ms(3020))), 2);
    // PX4 acknowledges the mission again.
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(3030));
    assert_eq!(up.outcome(), Some(&Ok(())));
}

#[test]
fn final_ack_never_comes_is_a_timeout() {
    let mut up = started_upload(1);
    up.on_message(&vehicle(), &req_int(0), ms(0));
    up.on_tick(ms(11 * 1500));
    assert!(matches!(
        up.outcome(),
        Some(Err(TransferError::Timeout {
            waiting_for: Waiting::FinalAck,
            ..
        }))
    ));
}

#[test]
fn legacy_request_answered_with_item_int() {
    let mut up = started_upload(2);
    let out = up.on_message(&vehicle(), &req_legacy(0), ms(10));
    assert_eq!(sent_item_seq(&out), 0);
    let out = up.on_message(&vehicle(), &req_legacy(1), ms(20));
    assert_eq!(sent_item_seq(&out), 1);
    assert_eq!(up.stats().legacy, 2);
    up.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(30));
    assert_eq!(up.outcome(), Some(&Ok(())));
}

#[test]
fn upload_rejects_bad_missions() {
    let mut bad = items(3);
    bad[1].seq = 5;
    assert!(matches!(
        Upload::new(&bad, VS, VC, cfg()),
        Err(TransferError::InvalidMission(_))
    ));
    let mut fence = items(1);
    fence[0].mission_type = 1;
    assert!(matches!(
        Upload::new(&fence, VS, VC, cfg()),
        Err(TransferError::InvalidMission(_))
    ));
    let mut unknown = items(1);
    unknown[0].command = 65_000;
    let e = Upload::new(&unknown, VS, VC, cfg()).unwrap_err();
    assert!(e.to_string().contains("65000"), "{e}");
}

// --- download --------------------------------------------------------------

fn started_download() -> Download {
    let mut dl = Download::new(VS, VC, cfg());
    let out = dl.start(ms(0));
    match out.as_slice() {
        [MavMessage::MISSION_REQUEST_LIST(d)] => {
            assert_eq!((d.target_system, d.target_component), (VS, VC));
            assert_eq!(d.mission_type, MavMissionType::MAV_MISSION_TYPE_MISSION);
        }
        other => panic!("{other:?}"),
    }
    dl
}

#[test]
fn download_happy_path() {
    let mut dl = started_download();
    let want = items(3);
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &count_msg(3), ms(10))),
        0
    );
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &item_int(&want[0]), ms(20))),
        1
    );
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &item_int(&want[1]), ms(30))),
        2
    );
    assert_eq!(dl.progress(), (2, 3));
    let out = dl.on_message(&vehicle(), &item_int(&want[2]), ms(40));
    assert!(
        is_ack(&out, MissionResult::Accepted),
        "ack sent at the end: {out:?}"
    );
    let got = dl.outcome().unwrap().as_ref().unwrap();
    assert_eq!(got.len(), 3);
    for (g, w) in got.iter().zip(&want) {
        assert!(g.same_as(w), "{g:?} vs {w:?}");
    }
    assert_eq!(dl.progress(), (3, 3));
}

#[test]
fn download_empty_mission() {
    let mut dl = started_download();
    let out = dl.on_message(&vehicle(), &count_msg(0), ms(10));
    assert!(is_ack(&out, MissionResult::Accepted));
    assert_eq!(dl.outcome(), Some(&Ok(vec![])));
}

#[test]
fn download_with_gaps() {
    let mut dl = started_download();
    let want = items(5);
    // The first MISSION_REQUEST_LIST is lost: resent after the timeout.
    assert!(dl.on_tick(ms(1000)).is_empty());
    assert!(matches!(
        dl.on_tick(ms(1500)).as_slice(),
        [MavMessage::MISSION_REQUEST_LIST(_)]
    ));
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &count_msg(5), ms(1600))),
        0
    );
    // Item 0 is lost: re-requested after the item timeout (250 ms).
    assert!(dl.on_tick(ms(1800)).is_empty());
    assert_eq!(requested_seq(&dl.on_tick(ms(1850))), 0);
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &item_int(&want[0]), ms(1900))),
        1
    );
    // Item 3 arrives unsolicited (out of order), then 1 and 2, then 3 again.
    assert!(dl
        .on_message(&vehicle(), &item_int(&want[3]), ms(1910))
        .is_empty());
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &item_int(&want[1]), ms(1920))),
        2
    );
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &item_int(&want[2]), ms(1930))),
        4
    );
    assert!(dl
        .on_message(&vehicle(), &item_int(&want[3]), ms(1940))
        .is_empty());
    assert!(dl
        .on_message(&vehicle(), &item_int(&want[0]), ms(1950))
        .is_empty());
    // Item 4 is lost twice.
    assert_eq!(requested_seq(&dl.on_tick(ms(2180))), 4);
    assert_eq!(requested_seq(&dl.on_tick(ms(2430))), 4);
    let out = dl.on_message(&vehicle(), &item_int(&want[4]), ms(2500));
    assert!(is_ack(&out, MissionResult::Accepted));
    let got = dl.outcome().unwrap().as_ref().unwrap();
    assert_eq!(got.len(), 5);
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(usize::from(g.seq), i);
        assert!(g.same_as(w));
    }
    assert_eq!(dl.stats().duplicates, 2);
}

#[test]
fn download_duplicate_count_ignored() {
    let mut dl = started_download();
    dl.on_message(&vehicle(), &count_msg(2), ms(10));
    dl.on_message(&vehicle(), &item_int(&item(0)), ms(20));
    assert!(dl.on_message(&vehicle(), &count_msg(2), ms(30)).is_empty());
    assert!(dl.on_message(&vehicle(), &count_msg(9), ms(30)).is_empty());
    dl.on_message(&vehicle(), &item_int(&item(1)), ms(40));
    assert_eq!(dl.outcome().unwrap().as_ref().unwrap().len(), 2);
}

#[test]
fn download_accepts_legacy_float_items() {
    let mut dl = started_download();
    dl.on_message(&vehicle(), &count_msg(1), ms(10));
    let w = item(0);
    let legacy = MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
        param1: w.param1,
        param2: w.param2,
        param3: w.param3,
        param4: w.param4,
        x: (f64::from(w.x) / 1e7) as f32,
        y: (f64::from(w.y) / 1e7) as f32,
        z: w.z,
        seq: 0,
        command: MavCmd::MAV_CMD_NAV_TAKEOFF,
        target_system: GCS,
        target_component: 190,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        current: 1,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    });
    dl.on_message(&vehicle(), &legacy, ms(20));
    let got = &dl.outcome().unwrap().as_ref().unwrap()[0];
    // A float carries ~7 significant digits: degE7 survive to within a few units.
    assert!((got.x - w.x).abs() <= 64, "{} vs {}", got.x, w.x);
    assert!((got.y - w.y).abs() <= 16, "{} vs {}", got.y, w.y);
    assert_eq!(got.command, MAV_CMD_NAV_TAKEOFF);
    assert_eq!(dl.stats().legacy, 1);
}

#[test]
fn float_conversion_scales_by_frame() {
    let mut d = MISSION_ITEM_DATA {
        x: 47.5,
        y: 8.25,
        ..MISSION_ITEM_DATA::default()
    };
    d.frame = MavFrame::MAV_FRAME_GLOBAL;
    assert_eq!(item_from_float(&d).x, 475_000_000);
    d.frame = MavFrame::MAV_FRAME_LOCAL_NED;
    assert_eq!(item_from_float(&d).x, 475_000);
    d.frame = MavFrame::MAV_FRAME_MISSION;
    assert_eq!(item_from_float(&d).y, 8);
    d.x = f32::NAN;
    assert_eq!(item_from_float(&d).x, 0);
}

#[test]
fn download_gives_up() {
    let mut dl = started_download();
    let mut t = 0;
    while dl.outcome().is_none() {
        t += 50;
        dl.on_tick(ms(t));
    }
    assert_eq!(t, 9000);
    assert!(matches!(
        dl.outcome(),
        Some(Err(TransferError::Timeout {
            waiting_for: Waiting::Count,
            resends: 5,
            ..
        }))
    ));

    let mut dl = started_download();
    dl.on_message(&vehicle(), &count_msg(3), ms(0));
    dl.on_message(&vehicle(), &item_int(&item(0)), ms(0));
    let out = dl.on_tick(ms(11 * 1500));
    assert!(is_ack(&out, MissionResult::OperationCancelled));
    assert!(matches!(
        dl.outcome(),
        Some(Err(TransferError::Timeout {
            waiting_for: Waiting::Item { seq: 1 },
            ..
        }))
    ));
}

#[test]
fn download_rejected() {
    let mut dl = started_download();
    dl.on_message(&vehicle(), &ack_msg(MissionResult::InvalidSequence), ms(5));
    assert!(dl.outcome().is_none());
    dl.on_message(&vehicle(), &ack_msg(MissionResult::Denied), ms(10));
    assert_eq!(
        dl.outcome(),
        Some(&Err(TransferError::Rejected {
            result: MissionResult::Denied
        }))
    );
}

#[test]
fn download_ignores_others() {
    let mut dl = started_download();
    dl.on_message(&hdr(7, 1), &count_msg(2), ms(1));
    dl.on_message(&vehicle(), &item_int(&item(0)), ms(1));
    dl.on_message(&vehicle(), &heartbeat(), ms(1));
    assert_eq!(dl.progress(), (0, 0));
    dl.on_message(&vehicle(), &count_msg(1), ms(2));
    // Item beyond the count, other sender.
    dl.on_message(&vehicle(), &item_int(&item(4)), ms(3));
    dl.on_message(&hdr(7, 1), &item_int(&item(0)), ms(3));
    assert!(dl.outcome().is_none());
    dl.on_message(&vehicle(), &item_int(&item(0)), ms(4));
    assert!(matches!(dl.outcome(), Some(Ok(v)) if v.len() == 1));
}

// --- clear -----------------------------------------------------------------

#[test]
fn clear_ok_after_retry() {
    let mut cl = Clear::new(VS, VC, cfg());
    assert!(
        matches!(cl.start(ms(0)).as_slice(), [MavMessage::MISSION_CLEAR_ALL(d)] if d.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION)
    );
    assert!(matches!(
        cl.on_tick(ms(1500)).as_slice(),
        [MavMessage::MISSION_CLEAR_ALL(_)]
    ));
    cl.on_message(&hdr(9, 9), &ack_msg(MissionResult::Accepted), ms(1600));
    assert!(cl.outcome().is_none());
    cl.on_message(&vehicle(), &ack_msg(MissionResult::Accepted), ms(1700));
    assert_eq!(cl.outcome(), Some(&Ok(())));
    assert_eq!(cl.progress(), (1, 1));
}

#[test]
fn clear_rejected_and_timeout() {
    let mut cl = Clear::new(VS, VC, cfg());
    cl.start(ms(0));
    cl.on_message(&vehicle(), &ack_msg(MissionResult::Denied), ms(10));
    assert_eq!(
        cl.outcome(),
        Some(&Err(TransferError::Rejected {
            result: MissionResult::Denied
        }))
    );

    let mut cl = Clear::new(VS, VC, cfg());
    cl.start(ms(0));
    let mut resends = 0;
    for t in (50..=9000).step_by(50) {
        resends += cl.on_tick(ms(t)).len();
    }
    assert_eq!(resends, 5);
    assert!(matches!(
        cl.outcome(),
        Some(Err(TransferError::Timeout {
            waiting_for: Waiting::ClearAck,
            ..
        }))
    ));
}

// --- property tests --------------------------------------------------------

#[derive(Debug, Clone)]
enum Ev {
    Tick(u64),
    Msg {
        from_target: bool,
        for_us: bool,
        mission: bool,
        kind: u8,
        seq: u16,
        result: u8,
    },
}

fn ev() -> impl Strategy<Value = Ev> {
    prop_oneof![
        (0u64..3000).prop_map(Ev::Tick),
        (
            prop::bool::weighted(0.85),
            prop::bool::weighted(0.9),
            prop::bool::weighted(0.9),
            0u8..8,
            0u16..8,
            0u8..16
        )
            .prop_map(
                |(from_target, for_us, mission, kind, seq, result)| Ev::Msg {
                    from_target,
                    for_us,
                    mission,
                    kind,
                    seq,
                    result
                }
            ),
    ]
}

fn build(kind: u8, seq: u16, result: u8, for_us: bool, mission: bool) -> MavMessage {
    let ts = if for_us { GCS } else { 17 };
    let mt = if mission {
        MavMissionType::MAV_MISSION_TYPE_MISSION
    } else {
        MavMissionType::MAV_MISSION_TYPE_RALLY
    };
    let mut it = item(seq);
    it.seq = seq;
    match kind {
        0 => MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: ts,
            target_component: 190,
            mission_type: mt,
        }),
        1 => MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq,
            target_system: ts,
            target_component: 190,
            mission_type: mt,
        }),
        2 => MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: ts,
            target_component: 190,
            mavtype: MissionResult::from_code(result).unwrap().to_mav(),
            mission_type: mt,
            opaque_id: 0,
        }),
        3 => MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: seq,
            target_system: ts,
            target_component: 190,
            mission_type: mt,
            opaque_id: 0,
        }),
        4 | 5 => {
            let mut m = item_to_message(&it, ts, 190).unwrap();
            if let MavMessage::MISSION_ITEM_INT(d) = &mut m {
                d.mission_type = mt;
            }
            m
        }
        6 => heartbeat(),
        _ => MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: ts,
            target_component: 190,
            mission_type: mt,
        }),
    }
}

/// Whether the message is a request the upload must count: from the target,
/// for us, for the flight mission.
fn counts(from_target: bool, for_us: bool, mission: bool) -> bool {
    from_target && for_us && mission
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn upload_never_panics_and_succeeds_only_after_full_ack(
        n in 0u16..6,
        events in prop::collection::vec(ev(), 0..80),
    ) {
        let mut up = Upload::new(&items(n), VS, VC, cfg()).unwrap();
        let mut now = 0u64;
        let mut out = up.start(ms(now));
        prop_assert!(is_count(&out, n));
        let mut requested = vec![false; usize::from(n)];
        let mut was_done = false;
        for e in events {
            let before = up.outcome().cloned();
            match e {
                Ev::Tick(dt) => {
                    now += dt;
                    out = up.on_tick(ms(now));
                    if let Some(Ok(())) = up.outcome() {
                        prop_assert!(before == Some(Ok(())), "success on a tick");
                    }
                }
                Ev::Msg { from_target, for_us, mission, kind, seq, result } => {
                    let m = build(kind, seq, result, for_us, mission);
                    let h = if from_target { vehicle() } else { hdr(VS, 42) };
                    out = up.on_message(&h, &m, ms(now));
                    let valid = counts(from_target, for_us, mission);
                    if valid && kind <= 1 && seq < n && before.is_none() {
                        requested[usize::from(seq)] = true;
                        prop_assert_eq!(sent_item_seq(&out), seq);
                    }
                    if before.is_none() {
                        if let Some(Ok(())) = up.outcome() {
                            prop_assert!(valid && kind == 2 && result == 0, "success without an ACCEPTED ack from the target");
                            prop_assert!(requested.iter().all(|&r| r), "success before every item was requested");
                        }
                    }
                }
            }
            for m in &out {
                // Only mission-protocol messages for the target.
                let ok = match m {
                    MavMessage::MISSION_COUNT(d) => d.count == n && d.target_system == VS,
                    MavMessage::MISSION_ITEM_INT(d) => d.seq < n && requested[usize::from(d.seq)] && d.target_system == VS,
                    MavMessage::MISSION_ACK(d) => d.target_system == VS,
                    _ => false,
                };
                prop_assert!(ok, "unexpected output {:?}", m);
            }
            if was_done {
                prop_assert_eq!(up.outcome().cloned(), before, "outcome changed after the end");
                prop_assert!(out.is_empty());
            }
            was_done = up.outcome().is_some();
            let (done, total) = up.progress();
            prop_assert!(done <= total && total == usize::from(n));
        }
    }

    #[test]
    fn download_never_panics_and_returns_only_received_items(
        events in prop::collection::vec(ev(), 0..120),
    ) {
        let mut dl = Download::new(VS, VC, cfg());
        let mut now = 0u64;
        dl.start(ms(now));
        let mut count: Option<u16> = None;
        let mut got_item = vec![false; 8];
        let mut was_done = false;
        for e in events {
            let before = dl.outcome().cloned();
            let out = match e {
                Ev::Tick(dt) => {
                    now += dt;
                    dl.on_tick(ms(now))
                }
                Ev::Msg { from_target, for_us, mission, kind, seq, result } => {
                    let m = build(kind, seq, result, for_us, mission);
                    let h = if from_target { vehicle() } else { hdr(VS, 42) };
                    let valid = counts(from_target, for_us, mission) && before.is_none();
                    if valid && kind == 3 && (count.is_none() || !got_item.iter().any(|&g| g)) {
                        count = Some(seq);
                        got_item = vec![false; 8];
                    }
                    if valid && (kind == 4 || kind == 5) && count.is_some_and(|c| seq < c) {
                        got_item[usize::from(seq)] = true;
                    }
                    dl.on_message(&h, &m, ms(now))
                }
            };
            if before.is_none() {
                if let Some(Ok(v)) = dl.outcome() {
                    let c = count.expect("success without a MISSION_COUNT");
                    prop_assert_eq!(v.len(), usize::from(c));
                    for (i, it) in v.iter().enumerate() {
                        prop_assert_eq!(usize::from(it.seq), i);
                        prop_assert!(got_item[i], "item {} never arrived", i);
                        prop_assert!(it.same_as(&item(it.seq)));
                    }
                    prop_assert!(is_ack(&out, MissionResult::Accepted));
                }
            }
            if was_done {
                prop_assert!(out.is_empty());
            }
            for m in &out {
                let ok = matches!(m,
                    MavMessage::MISSION_REQUEST_LIST(_) | MavMessage::MISSION_ACK(_))
                    || matches!(m, MavMessage::MISSION_REQUEST_INT(d) if count.is_some_and(|c| d.seq < c));
                prop_assert!(ok, "unexpected output {:?}", m);
            }
            was_done = dl.outcome().is_some();
        }
    }

    #[test]
    fn clear_never_panics(events in prop::collection::vec(ev(), 0..60)) {
        let mut cl = Clear::new(VS, VC, cfg());
        cl.start(ms(0));
        let mut now = 0;
        for e in events {
            let before = cl.outcome().cloned();
            match e {
                Ev::Tick(dt) => { now += dt; cl.on_tick(ms(now)); }
                Ev::Msg { from_target, for_us, mission, kind, seq, result } => {
                    let h = if from_target { vehicle() } else { hdr(VS, 42) };
                    cl.on_message(&h, &build(kind, seq, result, for_us, mission), ms(now));
                    if before.is_none() && cl.outcome() == Some(&Ok(())) {
                        prop_assert!(counts(from_target, for_us, mission) && kind == 2 && result == 0);
                    }
                }
            }
            if before.is_some() {
                prop_assert_eq!(cl.outcome().cloned(), before);
            }
        }
    }
}

// --- closed-loop simulations: a lossy, duplicating vehicle on the fake clock ---

/// A tiny deterministic RNG (xorshift) so a proptest seed drives the faults.
struct Rng(u64);

impl Rng {
    fn chance(&mut self, p: f64) -> bool {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 > 1.0 - p
    }
}

/// Delivers `msgs` through a link that drops with `loss` and duplicates with `dup`.
fn lossy(msgs: Vec<MavMessage>, rng: &mut Rng, loss: f64, dup: f64) -> Vec<MavMessage> {
    let mut out = Vec::new();
    for m in msgs {
        if rng.chance(loss) {
            continue;
        }
        if rng.chance(dup) {
            out.push(m.clone());
        }
        out.push(m);
    }
    out
}

/// The vehicle side of an upload: requests items in order, re-requests after
/// 100 ms of silence, acknowledges at the end and again if the last item comes
/// back (as PX4 and the fake autopilot do).
struct SimVehicle {
    count: Option<u16>,
    expected: u16,
    got: Vec<MissionItem>,
    last_req: u64,
    done: bool,
    legacy: bool,
}

impl SimVehicle {
    fn request(&self, seq: u16) -> MavMessage {
        if self.legacy {
            req_legacy(seq)
        } else {
            req_int(seq)
        }
    }

    fn on_message(&mut self, m: &MavMessage, now: u64, stray_acks: bool) -> Vec<MavMessage> {
        match m {
            MavMessage::MISSION_COUNT(d) => {
                self.count = Some(d.count);
                self.expected = 0;
                self.got.clear();
                self.done = d.count == 0;
                self.last_req = now;
                if self.done {
                    vec![ack_msg(MissionResult::Accepted)]
                } else {
                    vec![self.request(0)]
                }
            }
            MavMessage::MISSION_ITEM_INT(d) => {
                let Some(count) = self.count else {
                    return vec![];
                };
                if self.done {
                    return if d.seq + 1 == count {
                        vec![ack_msg(MissionResult::Accepted)]
                    } else {
                        vec![]
                    };
                }
                if d.seq < self.expected {
                    return vec![];
                }
                if d.seq > self.expected {
                    let mut v = vec![self.request(self.expected)];
                    if stray_acks {
                        v.insert(0, ack_msg(MissionResult::InvalidSequence));
                    }
                    return v;
                }
                self.got.push(item_from_int(d));
                self.expected += 1;
                self.last_req = now;
                if self.expected == count {
                    self.done = true;
                    vec![ack_msg(MissionResult::Accepted)]
                } else {
                    vec![self.request(self.expected)]
                }
            }
            _ => vec![],
        }
    }

    fn on_tick(&mut self, now: u64) -> Vec<MavMessage> {
        if self.count.is_some() && !self.done && now >= self.last_req + 100 {
            self.last_req = now;
            vec![self.request(self.expected)]
        } else {
            vec![]
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn upload_completes_over_a_lossy_link(
        n in 0u16..40,
        seed in 1u64..u64::MAX,
        loss in 0.0f64..0.4,
        dup in 0.0f64..0.3,
        legacy: bool,
        stray: bool,
    ) {
        let c = TransferConfig { timeout: ms(300), count_retries: 20, item_retries: 40, ..cfg() };
        let want = items(n);
        let mut up = Upload::new(&want, VS, VC, c).unwrap();
        let mut veh = SimVehicle { count: None, expected: 0, got: vec![], last_req: 0, done: false, legacy };
        let mut rng = Rng(seed);
        let mut to_vehicle = lossy(up.start(ms(0)), &mut rng, loss, dup);
        let mut now = 0u64;
        while up.outcome().is_none() && now < 600_000 {
            let mut to_gcs = Vec::new();
            for m in to_vehicle.drain(..) {
                to_gcs.extend(veh.on_message(&m, now, stray));
            }
            to_gcs.extend(veh.on_tick(now));
            for m in lossy(to_gcs, &mut rng, loss, dup) {
                to_vehicle.extend(up.on_message(&vehicle(), &m, ms(now)));
            }
            now += 10;
            to_vehicle.extend(up.on_tick(ms(now)));
            to_vehicle = lossy(to_vehicle, &mut rng, loss, dup);
        }
        match up.outcome() {
            Some(Ok(())) => {
                prop_assert!(veh.done, "success although the vehicle is not done");
                prop_assert_eq!(veh.got.len(), want.len());
                for (g, w) in veh.got.iter().zip(&want) {
                    prop_assert!(g.same_as(w));
                }
            }
            // With 40 % loss the retries can run out; then it is a timeout, never
            // a false success and never another error.
            Some(Err(TransferError::Timeout { .. })) => prop_assert!(loss > 0.2, "timeout at loss {}", loss),
            other => prop_assert!(false, "unexpected outcome {:?}", other),
        }
    }

    #[test]
    fn download_completes_over_a_lossy_link(
        n in 0u16..60,
        seed in 1u64..u64::MAX,
        loss in 0.0f64..0.4,
        dup in 0.0f64..0.3,
        legacy_items: bool,
    ) {
        let c = TransferConfig { timeout: ms(300), count_retries: 20, item_retries: 40, ..cfg() };
        let stored = items(n);
        let mut dl = Download::new(VS, VC, c);
        let mut rng = Rng(seed);
        let mut to_vehicle = lossy(dl.start(ms(0)), &mut rng, loss, dup);
        let mut now = 0u64;
        let mut acked = false;
        while dl.outcome().is_none() && now < 600_000 {
            let mut to_gcs = Vec::new();
            for m in to_vehicle.drain(..) {
                match m {
                    MavMessage::MISSION_REQUEST_LIST(_) => to_gcs.push(count_msg(n)),
                    MavMessage::MISSION_REQUEST_INT(d) if d.seq < n => {
                        let it = &stored[usize::from(d.seq)];
                        if legacy_items && d.seq % 2 == 1 {
                            // float MISSION_ITEM for every other item
                            to_gcs.push(MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                                param1: it.param1, param2: it.param2, param3: it.param3, param4: it.param4,
                                x: (f64::from(it.x) / 1e7) as f32, y: (f64::from(it.y) / 1e7) as f32, z: it.z,
                                seq: it.seq, command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                                target_system: GCS, target_component: 190,
                                frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                current: it.current, autocontinue: it.autocontinue,
                                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                            }));
                        } else {
                            to_gcs.push(item_int(it));
                        }
                    }
                    MavMessage::MISSION_ACK(d) if d.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED => acked = true,
                    _ => {}
                }
            }
            for m in lossy(to_gcs, &mut rng, loss, dup) {
                to_vehicle.extend(dl.on_message(&vehicle(), &m, ms(now)));
            }
            now += 10;
            to_vehicle.extend(dl.on_tick(ms(now)));
            to_vehicle = lossy(to_vehicle, &mut rng, loss, dup);
        }
        match dl.outcome() {
            Some(Ok(got)) => {
                prop_assert_eq!(got.len(), stored.len());
                for (g, w) in got.iter().zip(&stored) {
                    prop_assert_eq!(g.seq, w.seq);
                    if legacy_items && w.seq % 2 == 1 {
                        prop_assert!((g.x - w.x).abs() <= 64 && (g.y - w.y).abs() <= 64);
                    } else {
                        prop_assert!(g.same_as(w));
                    }
                }
                let _ = acked; // the final ack may itself be lost
            }
            Some(Err(TransferError::Timeout { .. })) => prop_assert!(loss > 0.2, "timeout at loss {}", loss),
            other => prop_assert!(false, "unexpected outcome {:?}", other),
        }
    }
}

/// The driver's futures must be `Send` (the binary may run them on any runtime).
#[allow(dead_code)]
fn driver_futures_are_send(link: &crate::link::Link, items: &[MissionItem], cfg: &TransferConfig) {
    fn send<T: Send>(_: T) {}
    send(crate::link::upload_mission(link, items, cfg));
    send(crate::link::download_mission(link, cfg));
    send(crate::link::clear_mission(link, cfg));
    send(crate::link::upload_and_verify(link, items, cfg));
}
