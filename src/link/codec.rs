//! [`MissionItem`] ↔ the wire messages `MISSION_ITEM_INT` (and the legacy
//! float `MISSION_ITEM`, read only).
//!
//! The `mavlink` crate stores command and frame as enums; a [`MissionItem`]
//! holds their numbers. Encoding goes through the wire payload, so exactly the
//! commands and frames the dialect (ardupilotmega, which includes common)
//! knows are accepted. Decoding an item the dialect cannot represent (a
//! vehicle's own command 50000, frame 99) is done from the payload bytes by
//! [`raw_item`], so a download keeps such items as raw numbers ([`RawItem`]).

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

/// A mission item read straight from a `MISSION_ITEM_INT` / `MISSION_ITEM`
/// payload, for items whose command, frame or mission type the dialect does
/// not define (the `mavlink` crate refuses to decode those).
#[derive(Debug, Clone, PartialEq)]
pub struct RawItem {
    /// The item, numbers as on the wire (x/y scaled to integers for `MISSION_ITEM`).
    pub item: MissionItem,
    /// The message's `target_system`.
    pub target_system: u8,
    /// The message's `target_component`.
    pub target_component: u8,
    /// Read from the legacy float `MISSION_ITEM`.
    pub legacy: bool,
}

/// `MISSION_ITEM_INT`'s message id.
pub const MISSION_ITEM_INT_ID: u32 = MISSION_ITEM_INT_DATA::ID;
/// The legacy `MISSION_ITEM`'s message id.
pub const MISSION_ITEM_ID: u32 = MISSION_ITEM_DATA::ID;

/// The item in the payload of message `id` (`MISSION_ITEM_INT` or
/// `MISSION_ITEM`, whose fields share their offsets), read without the
/// dialect's enums; `None` for another message id. A MAVLink 2 payload may be
/// truncated (trailing zero bytes are not sent): missing bytes are zeros;
/// bytes beyond the message's length are ignored.
pub fn raw_item(id: u32, payload: &[u8]) -> Option<RawItem> {
    let legacy = match id {
        MISSION_ITEM_INT_ID => false,
        MISSION_ITEM_ID => true,
        _ => return None,
    };
    let mut p = [0u8; MISSION_ITEM_INT_DATA::ENCODED_LEN];
    let n = payload.len().min(p.len());
    p[..n].copy_from_slice(&payload[..n]);
    let f = |o: usize| f32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]);
    let i = |o: usize| i32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]);
    let frame = p[34];
    let (x, y) = if legacy {
        // The float frame scale of a frame the dialect does not know is 1.
        let scale = float_scale_of(frame);
        (scale_to_i32(f(16), scale), scale_to_i32(f(20), scale))
    } else {
        (i(16), i(20))
    };
    Some(RawItem {
        item: MissionItem {
            seq: u16::from_le_bytes([p[28], p[29]]),
            frame,
            command: u16::from_le_bytes([p[30], p[31]]),
            current: p[35],
            autocontinue: p[36],
            param1: f(0),
            param2: f(4),
            param3: f(8),
            param4: f(12),
            x,
            y,
            z: f(24),
            mission_type: p[37],
        },
        target_system: p[32],
        target_component: p[33],
        legacy,
    })
}

/// [`int_scale`] of a frame number (1 for a frame the dialect does not know).
fn float_scale_of(frame: u8) -> f64 {
    // A waypoint (command 16) in `frame`: only the frame can fail to decode.
    let mut p = [0u8; MISSION_ITEM_DATA::ENCODED_LEN];
    p[30] = 16;
    p[34] = frame;
    MISSION_ITEM_DATA::deser(MavlinkVersion::V2, &p).map_or(1.0, |d| int_scale(d.frame))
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
    fn raw_item_keeps_what_the_dialect_does_not_know() {
        // The payload of a waypoint, then command 50000 and frame 99 patched in
        // (offsets 30..32 and 34): the crate refuses it, raw_item keeps it.
        let it = waypoint();
        let MavMessage::MISSION_ITEM_INT(d) = item_to_message(&it, 255, 190).unwrap() else {
            panic!()
        };
        let mut p = [0u8; MISSION_ITEM_INT_DATA::ENCODED_LEN];
        d.ser(MavlinkVersion::V2, &mut p);
        p[30..32].copy_from_slice(&50_000u16.to_le_bytes());
        p[34] = 99;
        assert!(MISSION_ITEM_INT_DATA::deser(MavlinkVersion::V2, &p).is_err());
        let r = raw_item(MISSION_ITEM_INT_ID, &p).unwrap();
        assert_eq!((r.item.command, r.item.frame, r.item.seq), (50_000, 99, 4));
        assert_eq!(
            (r.target_system, r.target_component, r.legacy),
            (255, 190, false)
        );
        let back = MissionItem {
            command: it.command,
            frame: it.frame,
            ..r.item.clone()
        };
        assert!(back.same_as(&it), "every other field as sent: {:?}", r.item);
        // Truncated payload (MAVLink 2 drops trailing zeros): zeros.
        let r = raw_item(MISSION_ITEM_INT_ID, &p[..20]).unwrap();
        assert_eq!((r.item.seq, r.item.command, r.item.z), (0, 0, 0.0));
        assert_eq!(r.item.param1, 0.5);
        // Legacy MISSION_ITEM: x/y floats; an unknown frame is unscaled.
        let mut q = [0u8; MISSION_ITEM_DATA::ENCODED_LEN];
        q[16..20].copy_from_slice(&47.5f32.to_le_bytes());
        q[34] = 99;
        let r = raw_item(MISSION_ITEM_ID, &q).unwrap();
        assert_eq!((r.item.x, r.legacy), (48, true));
        q[34] = MavFrame::MAV_FRAME_GLOBAL as u8;
        assert_eq!(raw_item(MISSION_ITEM_ID, &q).unwrap().item.x, 475_000_000);
        assert!(raw_item(0, &p).is_none());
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
