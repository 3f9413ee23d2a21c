//! The MAVLink mission item as the mission protocol carries it (MISSION_ITEM_INT).
//!
//! Command and frame are kept as the wire numbers (`MAV_CMD`, `MAV_FRAME`), so
//! an item read from a file or a vehicle keeps a command this tool does not
//! know, and the item serialises plainly. The numbers come from the `mavlink`
//! crate's common dialect ([`MavCmd`], [`MavFrame`], [`MavMissionType`]):
//! build items with [`MissionItem::new`] and ask [`MissionItem::is`].

use mavlink::dialects::ardupilotmega::{MavCmd, MavFrame, MavMissionType};
use serde::{Deserialize, Serialize};

/// `MAV_FRAME_MISSION` (2): for DO_ commands without a position.
pub const MAV_FRAME_MISSION: u8 = MavFrame::MAV_FRAME_MISSION as u8;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT` (3): x/y are degE7 latitude/longitude, z metres above home.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT as u8;
/// `MAV_FRAME_GLOBAL` (0): z in metres above mean sea level (ArduPilot's home item).
pub const MAV_FRAME_GLOBAL: u8 = MavFrame::MAV_FRAME_GLOBAL as u8;

/// `MAV_CMD_NAV_WAYPOINT` (16) as the item carries it.
pub const MAV_CMD_NAV_WAYPOINT: u16 = MavCmd::MAV_CMD_NAV_WAYPOINT as u16;
/// `MAV_CMD_NAV_LOITER_TIME` (19) as the item carries it.
pub const MAV_CMD_NAV_LOITER_TIME: u16 = MavCmd::MAV_CMD_NAV_LOITER_TIME as u16;
/// `MAV_CMD_NAV_RETURN_TO_LAUNCH` (20) as the item carries it.
pub const MAV_CMD_NAV_RETURN_TO_LAUNCH: u16 = MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH as u16;
/// `MAV_CMD_NAV_LAND` (21) as the item carries it.
pub const MAV_CMD_NAV_LAND: u16 = MavCmd::MAV_CMD_NAV_LAND as u16;
/// `MAV_CMD_NAV_TAKEOFF` (22) as the item carries it.
pub const MAV_CMD_NAV_TAKEOFF: u16 = MavCmd::MAV_CMD_NAV_TAKEOFF as u16;
/// `MAV_CMD_DO_CHANGE_SPEED` (178) as the item carries it.
pub const MAV_CMD_DO_CHANGE_SPEED: u16 = MavCmd::MAV_CMD_DO_CHANGE_SPEED as u16;

/// `MAV_MISSION_TYPE_MISSION` (0): the flight mission.
pub const MAV_MISSION_TYPE_MISSION: u8 = MavMissionType::MAV_MISSION_TYPE_MISSION as u8;

/// One mission item with the fields of MISSION_ITEM_INT (MAVLink common.xml, id 73).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionItem {
    /// Sequence number, 0-based, contiguous.
    pub seq: u16,
    /// `MAV_FRAME` of x/y/z.
    pub frame: u8,
    /// `MAV_CMD` id.
    pub command: u16,
    /// 1 for the first item of the mission, 0 otherwise.
    pub current: u8,
    /// 1: continue to the next item when this one completes.
    pub autocontinue: u8,
    /// Command parameter 1.
    pub param1: f32,
    /// Command parameter 2.
    pub param2: f32,
    /// Command parameter 3.
    pub param3: f32,
    /// Command parameter 4.
    pub param4: f32,
    /// Latitude in degE7 (global frames) or local x.
    pub x: i32,
    /// Longitude in degE7 (global frames) or local y.
    pub y: i32,
    /// Altitude in metres, meaning set by `frame`.
    pub z: f32,
    /// `MAV_MISSION_TYPE` (0 = the flight mission).
    pub mission_type: u8,
}

impl MissionItem {
    /// A flight-mission item that continues to the next one; seq 0 and
    /// current 0 until the list is complete.
    pub fn new(frame: MavFrame, command: MavCmd, params: [f32; 4], x: i32, y: i32, z: f32) -> Self {
        MissionItem {
            seq: 0,
            frame: frame as u8,
            command: command as u16,
            current: 0,
            autocontinue: 1,
            param1: params[0],
            param2: params[1],
            param3: params[2],
            param4: params[3],
            x,
            y,
            z,
            mission_type: MAV_MISSION_TYPE_MISSION,
        }
    }

    /// Whether the item's command is `command`.
    pub fn is(&self, command: MavCmd) -> bool {
        self.command == command as u16
    }

    /// Whether the item's frame is `frame`.
    pub fn in_frame(&self, frame: MavFrame) -> bool {
        self.frame == frame as u8
    }

    /// Whether x/y are a position (degE7) in a global frame: a waypoint,
    /// loiter, land or takeoff in `MAV_FRAME_GLOBAL` or `GLOBAL_RELATIVE_ALT`.
    pub fn has_position(&self) -> bool {
        (self.in_frame(MavFrame::MAV_FRAME_GLOBAL)
            || self.in_frame(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT))
            && [
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavCmd::MAV_CMD_NAV_LOITER_TIME,
                MavCmd::MAV_CMD_NAV_LAND,
                MavCmd::MAV_CMD_NAV_TAKEOFF,
            ]
            .into_iter()
            .any(|c| self.is(c))
    }

    /// ArduPilot's home position: a `NAV_WAYPOINT` in `MAV_FRAME_GLOBAL`.
    pub fn is_home(&self) -> bool {
        self.in_frame(MavFrame::MAV_FRAME_GLOBAL) && self.is(MavCmd::MAV_CMD_NAV_WAYPOINT)
    }

    /// Two items describe the same mission step when every field but `seq`
    /// bookkeeping matches; NaN params compare equal to NaN (the protocol
    /// carries NaN for "unused").
    pub fn same_as(&self, other: &MissionItem) -> bool {
        fn feq(a: f32, b: f32) -> bool {
            (a.is_nan() && b.is_nan()) || a == b
        }
        self.seq == other.seq
            && self.frame == other.frame
            && self.command == other.command
            && self.autocontinue == other.autocontinue
            && feq(self.param1, other.param1)
            && feq(self.param2, other.param2)
            && feq(self.param3, other.param3)
            && feq(self.param4, other.param4)
            && self.x == other.x
            && self.y == other.y
            && feq(self.z, other.z)
    }
}

/// Whether an item's x/y are a position (degE7) in a global frame
/// ([`MissionItem::has_position`]).
pub fn item_has_position(item: &MissionItem) -> bool {
    item.has_position()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_the_mavlink_specs() {
        // common.xml: NAV_WAYPOINT 16, LOITER_TIME 19, RTL 20, LAND 21,
        // TAKEOFF 22, DO_CHANGE_SPEED 178; frames GLOBAL 0, MISSION 2,
        // GLOBAL_RELATIVE_ALT 3.
        assert_eq!(
            [
                MAV_CMD_NAV_WAYPOINT,
                MAV_CMD_NAV_LOITER_TIME,
                MAV_CMD_NAV_RETURN_TO_LAUNCH,
                MAV_CMD_NAV_LAND,
                MAV_CMD_NAV_TAKEOFF,
                MAV_CMD_DO_CHANGE_SPEED
            ],
            [16, 19, 20, 21, 22, 178]
        );
        assert_eq!(
            [
                MAV_FRAME_GLOBAL,
                MAV_FRAME_MISSION,
                MAV_FRAME_GLOBAL_RELATIVE_ALT
            ],
            [0, 2, 3]
        );
        let w = MissionItem::new(
            MavFrame::MAV_FRAME_GLOBAL,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            [0.0; 4],
            1,
            2,
            3.0,
        );
        assert!(w.is_home() && w.has_position() && w.autocontinue == 1);
        let s = MissionItem::new(
            MavFrame::MAV_FRAME_MISSION,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1.0, 5.0, -1.0, 0.0],
            0,
            0,
            0.0,
        );
        assert!(!s.has_position() && s.is(MavCmd::MAV_CMD_DO_CHANGE_SPEED));
    }
}
