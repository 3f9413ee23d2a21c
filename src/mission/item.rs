//! The MAVLink mission item as the mission protocol carries it (MISSION_ITEM_INT).
//!
//! Numeric command and frame ids are kept as the MAVLink spec numbers them
//! (`MAV_CMD`, `MAV_FRAME`), so the item serialises plainly and the link layer
//! converts to the `mavlink` crate's enums at the edge.

use serde::{Deserialize, Serialize};

/// `MAV_FRAME_MISSION`: for DO_ commands without a position.
pub const MAV_FRAME_MISSION: u8 = 2;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`: x/y are degE7 latitude/longitude, z metres above home.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
/// `MAV_FRAME_GLOBAL`: z in metres above mean sea level (ArduPilot's home item).
pub const MAV_FRAME_GLOBAL: u8 = 0;

/// `MAV_CMD_NAV_WAYPOINT`
pub const MAV_CMD_NAV_WAYPOINT: u16 = 16;
/// `MAV_CMD_NAV_LOITER_TIME`
pub const MAV_CMD_NAV_LOITER_TIME: u16 = 19;
/// `MAV_CMD_NAV_RETURN_TO_LAUNCH`
pub const MAV_CMD_NAV_RETURN_TO_LAUNCH: u16 = 20;
/// `MAV_CMD_NAV_LAND`
pub const MAV_CMD_NAV_LAND: u16 = 21;
/// `MAV_CMD_NAV_TAKEOFF`
pub const MAV_CMD_NAV_TAKEOFF: u16 = 22;
/// `MAV_CMD_DO_CHANGE_SPEED`
pub const MAV_CMD_DO_CHANGE_SPEED: u16 = 178;

/// `MAV_MISSION_TYPE_MISSION`
pub const MAV_MISSION_TYPE_MISSION: u8 = 0;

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
    pub param1: f32,
    pub param2: f32,
    pub param3: f32,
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
