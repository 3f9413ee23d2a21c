//! The clear machine.

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use super::*;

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
    cl.on_message(
        &hdr(9, 9),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(1600),
    );
    assert!(cl.outcome().is_none());
    cl.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(1700),
    );
    assert_eq!(cl.outcome(), Some(&Ok(())));
    assert_eq!(cl.progress(), (1, 1));
}

#[test]
fn clear_rejected_and_timeout() {
    let mut cl = Clear::new(VS, VC, cfg());
    cl.start(ms(0));
    cl.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_DENIED),
        ms(10),
    );
    assert_eq!(
        cl.outcome(),
        Some(&Err(TransferError::Rejected {
            result: MavMissionResult::MAV_MISSION_DENIED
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
