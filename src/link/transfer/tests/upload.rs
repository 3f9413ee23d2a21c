//! The upload machine.

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::{
    MISSION_CLEAR_ALL_DATA, MISSION_REQUEST_LIST_DATA, PARAM_VALUE_DATA,
};

use super::*;
use crate::link::codec::item_from_int;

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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(400),
    );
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
    assert!(is_ack(
        &out,
        MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
    ));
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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(30),
    );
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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(10),
    );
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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(10),
    );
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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(20),
    );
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
    let mut fence_ack = ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED);
    if let MavMessage::MISSION_ACK(d) = &mut fence_ack {
        d.mission_type = MavMissionType::MAV_MISSION_TYPE_FENCE;
    }
    up.on_message(&vehicle(), &fence_ack, ms(1));
    // Acks from others.
    up.on_message(
        &hdr(2, 1),
        &ack_msg(MavMissionResult::MAV_MISSION_NO_SPACE),
        ms(1),
    );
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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(60),
    );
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
    assert!(is_ack(&out, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE));
    let err = up.outcome().unwrap().as_ref().unwrap_err().clone();
    assert_eq!(err, TransferError::RequestOutOfRange { seq: 3, count: 3 });
    assert!(
        err.to_string().contains("MAV_MISSION_INVALID_SEQUENCE"),
        "{err}"
    );
}

#[test]
fn each_mission_result_mapped() {
    // The crate's enum carries the spec's values 0..=15; `Debug` is the spec name.
    for (code, &result) in ALL_RESULTS.iter().enumerate() {
        assert_eq!(result as usize, code);
        assert!(format!("{result:?}").starts_with("MAV_MISSION_"));
        assert!(!describe_result(result).is_empty());
    }
    assert_eq!(
        format!("{:?}", MavMissionResult::MAV_MISSION_NO_SPACE),
        "MAV_MISSION_NO_SPACE"
    );

    for &result in &ALL_RESULTS {
        if matches!(
            result,
            MavMissionResult::MAV_MISSION_ACCEPTED | MavMissionResult::MAV_MISSION_INVALID_SEQUENCE
        ) {
            continue;
        }
        // Without restarts (CANCELLED and ERROR would restart the transfer).
        let c = TransferConfig {
            max_restarts: 0,
            ..cfg()
        };
        let mut up = Upload::new(&items(2), VS, VC, c).unwrap();
        up.start(ms(0));
        up.on_message(&vehicle(), &req_int(0), ms(10));
        up.on_message(&vehicle(), &ack_msg(result), ms(20));
        let err = up.outcome().unwrap().as_ref().unwrap_err().clone();
        assert_eq!(err, TransferError::Rejected { result });
        assert!(err.to_string().contains(&format!("{result:?}")), "{err}");
        assert!(err.to_string().contains(describe_result(result)), "{err}");
    }
}

#[test]
fn stray_invalid_sequence_ack_tolerated() {
    let mut up = started_upload(2);
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
        ms(5),
    );
    up.on_message(&vehicle(), &req_int(0), ms(10));
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
        ms(15),
    );
    assert!(up.outcome().is_none());
    up.on_message(&vehicle(), &req_int(1), ms(20));
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
        ms(25),
    );
    assert!(up.outcome().is_none());
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(30),
    );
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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(3030),
    );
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
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(30),
    );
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
