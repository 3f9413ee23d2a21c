"""The MAVLink dialect (ardupilotmega, which includes common) and the numbers
the fake vehicle knows: commands, frames, flight modes."""

from __future__ import annotations

import os
from typing import Tuple

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

UINT16_MAX = 65535

FLAVOR_ARDUPILOT = "ardupilot"
FLAVOR_PX4 = "px4"

SUPPORTED_COMMANDS = {
    mavlink.MAV_CMD_NAV_WAYPOINT,  # 16
    mavlink.MAV_CMD_NAV_LOITER_TIME,  # 19
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,  # 20
    mavlink.MAV_CMD_NAV_LAND,  # 21
    mavlink.MAV_CMD_NAV_TAKEOFF,  # 22
    mavlink.MAV_CMD_DO_JUMP,  # 177
    mavlink.MAV_CMD_DO_CHANGE_SPEED,  # 178
}
NAV_COMMANDS = {16, 19, 20, 21, 22}
# commands whose x/y are a latitude/longitude (checked for range)
POSITION_COMMANDS = {16, 19, 21, 22}
# ArduPilot: NaN allowed in param4 (yaw) only for these
NAN_PARAM4_OK = {16, 21, 22}

SUPPORTED_FRAMES = {0, 2, 3, 5, 6}
GLOBAL_FRAMES = {0, 3, 5, 6}
RELATIVE_ALT_FRAMES = {3, 6}

# ArduPilot copter modes we know
AP_MODES = {
    0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED",
    5: "LOITER", 6: "RTL", 7: "CIRCLE", 9: "LAND", 16: "POSHOLD",
    17: "BRAKE", 21: "SMART_RTL",
}
AP_MODE_AUTO = 3
AP_MODE_GUIDED = 4
AP_MODE_LOITER = 5
AP_MODE_RTL = 6
AP_MODE_LAND = 9
AP_MODE_SMART_RTL = 21

# PX4 main modes / auto sub modes
PX4_MAIN = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO",
            6: "OFFBOARD", 7: "STABILIZED", 8: "RATTITUDE"}
PX4_AUTO_SUB = {1: "READY", 2: "TAKEOFF", 3: "LOITER", 4: "MISSION",
                5: "RTL", 6: "LAND", 8: "FOLLOW_TARGET", 9: "PRECLAND"}
PX4_MAIN_AUTO = 4
PX4_SUB_TAKEOFF = 2
PX4_SUB_LOITER = 3
PX4_SUB_MISSION = 4
PX4_SUB_RTL = 5
PX4_SUB_LAND = 6

MSGID_SET_MODE = 11


def px4_custom_mode(main: int, sub: int) -> int:
    return (main << 16) | (sub << 24)


def px4_split_mode(custom_mode: int) -> Tuple[int, int]:
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
