//! [`MissionItem`] ↔ the wire messages `MISSION_ITEM_INT` (and the legacy
//! float `MISSION_ITEM`, read only).
//!
//! The `mavlink` crate stores command and frame as enums; a [`MissionItem`]
//! holds their numbers. Encoding goes through the wire payload, so exactly the
//! commands and frames the dialect (ardupilotmega, which includes common)
//! knows are accepted.

// The deprecated MISSION_ITEM is read on purpose (legacy vehicles).
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::{
    MavFrame, MavMessage, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA,
};
use mavlink::{MavlinkVersion, MessageData};

use crate::mission::MissionItem;

/// An item that cannot be sent: its command or frame is not in the dialect.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("item {seq} (command {command}, frame {frame}) cannot be encoded: {reason}")]
pub struct EncodeError {
    /// The item's sequence number.
    pub seq: u16,
    /// Its `MAV_CMD` number.
    pub command: u16,
    /// Its `MAV_FRAME` number.
    pub frame: u8,
    /// The decoder's complaint.
    pub reason: String,
}

/// `MISSION_ITEM_INT` for `item`, addressed to the target.
pub fn item_to_message(
    item: &MissionItem,
    target_system: u8,
    target_component: u8,
) -> Result<MavMessage, EncodeError> {
    // MISSION_ITEM_INT's wire order: the 4-byte fields, then seq and command,
    // then the bytes (mavlink.io orders fields by size).
    let mut p = [0u8; MISSION_ITEM_INT_DATA::ENCODED_LEN];
    p[0..4].copy_from_slice(&item.param1.to_le_bytes());
    p[4..8].copy_from_slice(&item.param2.to_le_bytes());
    p[8..12].copy_from_slice(&item.param3.to_le_bytes());
    p[12..16].copy_from_slice(&item.param4.to_le_bytes());
    p[16..20].copy_from_slice(&item.x.to_le_bytes());
    p[20..24].copy_from_slice(&item.y.to_le_bytes());
    p[24..28].copy_from_slice(&item.z.to_le_bytes());
    p[28..30].copy_from_slice(&item.seq.to_le_bytes());
    p[30..32].copy_from_slice(&item.command.to_le_bytes());
    p[32] = target_system;
    p[33] = target_component;
    p[34] = item.frame;
    p[35] = item.current;
    p[36] = item.autocontinue;
    p[37] = item.mission_type;
    MISSION_ITEM_INT_DATA::deser(MavlinkVersion::V2, &p)
        .map(MavMessage::MISSION_ITEM_INT)
        .map_err(|e| EncodeError {
            seq: item.seq,
            command: item.command,
            frame: item.frame,
            reason: e.to_string(),
        })
}

/// `MissionItem` from a `MISSION_ITEM_INT`.
pub fn item_from_int(d: &MISSION_ITEM_INT_DATA) -> MissionItem {
    MissionItem {
        seq: d.seq,
        frame: d.frame as u8,
        command: d.command as u16,
        current: d.current,
        autocontinue: d.autocontinue,
        param1: d.param1,
        param2: d.param2,
        param3: d.param3,
        param4: d.param4,
        x: d.x,
        y: d.y,
        z: d.z,
        mission_type: d.mission_type as u8,
    }
}

/// Scale of x/y in `MISSION_ITEM_INT` relative to `MISSION_ITEM`'s floats:
/// degE7 for global frames, metres × 1e4 for local frames, unscaled otherwise
/// (e.g. `MAV_FRAME_MISSION`, where x/y are plain param5/param6).
fn int_scale(frame: MavFrame) -> f64 {
    use MavFrame::*;
    match frame {
        MAV_FRAME_GLOBAL
        | MAV_FRAME_GLOBAL_RELATIVE_ALT
        | MAV_FRAME_GLOBAL_INT
        | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        | MAV_FRAME_GLOBAL_TERRAIN_ALT
        | MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => 1e7,
        MAV_FRAME_LOCAL_NED
        | MAV_FRAME_LOCAL_ENU
        | MAV_FRAME_LOCAL_OFFSET_NED
        | MAV_FRAME_BODY_NED
        | MAV_FRAME_BODY_OFFSET_NED
        | MAV_FRAME_BODY_FRD
        | MAV_FRAME_LOCAL_FRD
        | MAV_FRAME_LOCAL_FLU => 1e4,
        _ => 1.0,
    }
}

fn scale_to_i32(v: f32, scale: f64) -> i32 {
    let s = (f64::from(v) * scale).round();
    if s.is_nan() {
        0
    } else {
        // `as` saturates at the i32 range.
        s as i32
    }
}

/// `MissionItem` from a legacy float `MISSION_ITEM` (x/y × 1e7 for global
/// frames, × 1e4 for local ones).
pub fn item_from_float(d: &MISSION_ITEM_DATA) -> MissionItem {
    let scale = int_scale(d.frame);
    MissionItem {
        seq: d.seq,
        frame: d.frame as u8,
        command: d.command as u16,
        current: d.current,
        autocontinue: d.autocontinue,
        param1: d.param1,
        param2: d.param2,
        param3: d.param3,
        param4: d.param4,
        x: scale_to_i32(d.x, scale),
        y: scale_to_i32(d.y, scale),
        z: d.z,
        mission_type: d.mission_type as u8,
    }
}

#[cfg(test)]
mod tests {
    use mavlink::dialects::ardupilotmega::{MavCmd, MavMissionType};

    use super::*;

    fn waypoint() -> MissionItem {
        MissionItem {
            seq: 4,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT as u8,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT as u16,
            current: 0,
            autocontinue: 1,
            param1: 0.5,
            param2: f32::NAN,
            param3: -1.0,
            param4: 90.0,
            x: 473_977_420,
            y: 85_455_940,
            z: 30.5,
            mission_type: 0,
        }
    }

    #[test]
    fn item_round_trips_through_mission_item_int() {
        let it = waypoint();
        let m = item_to_message(&it, 1, 2).unwrap();
        let MavMessage::MISSION_ITEM_INT(d) = &m else {
            panic!("{m:?}")
        };
        assert_eq!((d.target_system, d.target_component), (1, 2));
        assert_eq!(d.command, MavCmd::MAV_CMD_NAV_WAYPOINT);
        assert_eq!(d.frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT);
        assert_eq!(d.mission_type, MavMissionType::MAV_MISSION_TYPE_MISSION);
        assert!(item_from_int(d).same_as(&it));
        assert_eq!(item_from_int(d).seq, 4);
    }

    #[test]
    fn unknown_command_or_frame_is_an_encode_error() {
        let mut it = waypoint();
        it.command = 65_000;
        let e = item_to_message(&it, 1, 1).unwrap_err();
        assert_eq!((e.seq, e.command, e.frame), (4, 65_000, 3));
        assert!(
            e.to_string()
                .starts_with("item 4 (command 65000, frame 3) cannot be encoded: "),
            "{e}"
        );
        let mut it = waypoint();
        it.frame = 200;
        assert!(item_to_message(&it, 1, 1).is_err());
    }

    #[test]
    fn float_conversion_scales_by_frame() {
        // 47.5° → 475 000 000 degE7 (global), 47.5 m → 475 000 (local, m × 1e4),
        // 8.25 → 8 unscaled (MAV_FRAME_MISSION), NaN → 0.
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
}
