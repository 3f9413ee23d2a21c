//! The mission items this tool writes, one builder per `MAV_CMD` (see the
//! item list in [`super::convert`]). No NaN is ever written: ArduPilot
//! rejects NaN in params 1–3 of WAYPOINT/TAKEOFF/LAND and in every param of
//! the other commands, so unused params are 0, yaw (param4) included.

use mavlink::dialects::ardupilotmega::{MavCmd, MavFrame};

use super::item::MissionItem;

/// ArduPilot's home position: `NAV_WAYPOINT` in `MAV_FRAME_GLOBAL` at (x, y)
/// degE7 and `alt_amsl` metres above mean sea level.
pub fn home(x: i32, y: i32, alt_amsl: f32) -> MissionItem {
    MissionItem::new(
        MavFrame::MAV_FRAME_GLOBAL,
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        [0.0; 4],
        x,
        y,
        alt_amsl,
    )
}

/// `NAV_TAKEOFF` at (x, y) to `alt` metres above home.
pub fn takeoff(x: i32, y: i32, alt: f32) -> MissionItem {
    MissionItem::new(
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0; 4],
        x,
        y,
        alt,
    )
}

/// `DO_CHANGE_SPEED`: param1 1 = ground speed, param2 the speed (m/s),
/// param3 −1 = throttle unchanged, param4 0 = absolute.
pub fn change_speed(speed_mps: f32) -> MissionItem {
    MissionItem::new(
        MavFrame::MAV_FRAME_MISSION,
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        [1.0, speed_mps, -1.0, 0.0],
        0,
        0,
        0.0,
    )
}

/// `NAV_WAYPOINT` at (x, y), `alt` above home, with acceptance radius
/// `accept_m` (param2).
pub fn waypoint(x: i32, y: i32, alt: f32, accept_m: f32) -> MissionItem {
    MissionItem::new(
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        [0.0, accept_m, 0.0, 0.0],
        x,
        y,
        alt,
    )
}

/// `NAV_LOITER_TIME` of `seconds` (param1) at (x, y), `alt` above home.
pub fn loiter_time(seconds: f32, x: i32, y: i32, alt: f32) -> MissionItem {
    MissionItem::new(
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MavCmd::MAV_CMD_NAV_LOITER_TIME,
        [seconds, 0.0, 0.0, 0.0],
        x,
        y,
        alt,
    )
}

/// `NAV_LAND` at (x, y), z = 0.
pub fn land(x: i32, y: i32) -> MissionItem {
    MissionItem::new(
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MavCmd::MAV_CMD_NAV_LAND,
        [0.0; 4],
        x,
        y,
        0.0,
    )
}

/// `NAV_RETURN_TO_LAUNCH` (frame `MAV_FRAME_MISSION`, zero position, which
/// older PX4 requires and ArduPilot accepts).
pub fn return_to_launch() -> MissionItem {
    MissionItem::new(
        MavFrame::MAV_FRAME_MISSION,
        MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
        [0.0; 4],
        0,
        0,
        0.0,
    )
}
