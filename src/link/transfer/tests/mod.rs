//! Tests of the transfer state machines, with a fake clock and no sockets:
//! the shared helpers here, one file per machine, property tests and
//! closed-loop simulations of a lossy vehicle.

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, HEARTBEAT_DATA,
    MISSION_COUNT_DATA, MISSION_REQUEST_DATA, MISSION_REQUEST_INT_DATA,
};
use mavlink::MavHeader;

use super::*;
use crate::link::codec::item_to_message;
use crate::mission::MissionItem;

mod adaptive;
mod clear;
mod download;
mod lossy;
mod props;
mod upload;

/// Every `MAV_MISSION_RESULT`, in wire order (the index is the wire value).
const ALL_RESULTS: [MavMissionResult; 16] = [
    MavMissionResult::MAV_MISSION_ACCEPTED,
    MavMissionResult::MAV_MISSION_ERROR,
    MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
    MavMissionResult::MAV_MISSION_UNSUPPORTED,
    MavMissionResult::MAV_MISSION_NO_SPACE,
    MavMissionResult::MAV_MISSION_INVALID,
    MavMissionResult::MAV_MISSION_INVALID_PARAM1,
    MavMissionResult::MAV_MISSION_INVALID_PARAM2,
    MavMissionResult::MAV_MISSION_INVALID_PARAM3,
    MavMissionResult::MAV_MISSION_INVALID_PARAM4,
    MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
    MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y,
    MavMissionResult::MAV_MISSION_INVALID_PARAM7,
    MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
    MavMissionResult::MAV_MISSION_DENIED,
    MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
];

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
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT as u8,
        command: if seq == 0 {
            MavCmd::MAV_CMD_NAV_TAKEOFF as u16
        } else {
            MavCmd::MAV_CMD_NAV_WAYPOINT as u16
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

/// The spec's fixed timings (the tests written against them); the adaptive
/// timeouts have their own tests (`adaptive.rs`).
fn cfg() -> TransferConfig {
    TransferConfig::fixed()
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

fn ack_msg(result: MavMissionResult) -> MavMessage {
    ack_message(GCS, 190, result)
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

fn is_ack(out: &[MavMessage], result: MavMissionResult) -> bool {
    matches!(out, [MavMessage::MISSION_ACK(d)] if d.mavtype == result)
}

fn started_upload(n: u16) -> Upload {
    let mut up = Upload::new(&items(n), VS, VC, cfg()).unwrap();
    let out = up.start(ms(0));
    assert!(is_count(&out, n));
    up
}
