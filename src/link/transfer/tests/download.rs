//! The download machine.

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::MISSION_ITEM_DATA;

use super::*;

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
        is_ack(&out, MavMissionResult::MAV_MISSION_ACCEPTED),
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
    assert!(is_ack(&out, MavMissionResult::MAV_MISSION_ACCEPTED));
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
    assert!(is_ack(&out, MavMissionResult::MAV_MISSION_ACCEPTED));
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
    assert_eq!(got.command, MavCmd::MAV_CMD_NAV_TAKEOFF as u16);
    assert_eq!(dl.stats().legacy, 1);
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
    assert!(is_ack(
        &out,
        MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
    ));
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
    dl.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
        ms(5),
    );
    assert!(dl.outcome().is_none());
    dl.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_DENIED),
        ms(10),
    );
    assert_eq!(
        dl.outcome(),
        Some(&Err(TransferError::Rejected {
            result: MavMissionResult::MAV_MISSION_DENIED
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
