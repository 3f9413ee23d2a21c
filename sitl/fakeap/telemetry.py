"""Heartbeat (wall clock, 1 Hz and on changes) and the streams in simulated
time: GLOBAL_POSITION_INT, LOCAL_POSITION_NED, MISSION_CURRENT,
EXTENDED_SYS_STATE (SET_MESSAGE_INTERVAL / REQUEST_MESSAGE too)."""

from __future__ import annotations

import time

from .defs import UINT16_MAX, mavlink

R = mavlink
POSITION_IDS = (R.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, R.MAVLINK_MSG_ID_LOCAL_POSITION_NED)  # 33, 32


class Telemetry:
    """``v`` is the vehicle: args, send, mav, frame (home), flight, modes, runner, server."""

    def __init__(self, v):
        self.v = v
        self.args = v.args
        self.is_ap = v.is_ap
        self.next_hb_wall = v.t0
        hz = v.args.telemetry_hz
        self.intervals = {  # sim seconds; None = disabled.  The order is the send order within a tick.
            R.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 1.0 / hz,
            R.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 1.0 / hz,
            R.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
            R.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
        }
        self.next_telem = {k: 0.0 for k in self.intervals}

    # ------------------------------------------------------------------ heartbeat (wall clock)
    def greet(self) -> None:
        """A new peer: heartbeat right away."""
        self.next_hb_wall = time.monotonic()

    def heartbeat_timer(self, now: float) -> None:
        if now >= self.next_hb_wall:
            self.heartbeat()
            self.next_hb_wall = max(self.next_hb_wall + 1.0, now + 0.5)

    def heartbeat(self) -> None:
        v = self.v
        base = R.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | R.MAV_MODE_FLAG_STABILIZE_ENABLED
        if v.flight.armed:
            base |= R.MAV_MODE_FLAG_SAFETY_ARMED
        base |= v.modes.base_mode_flags()
        autopilot = R.MAV_AUTOPILOT_ARDUPILOTMEGA if self.is_ap else R.MAV_AUTOPILOT_PX4
        status = R.MAV_STATE_ACTIVE if v.flight.armed else R.MAV_STATE_STANDBY
        v.send(v.mav.heartbeat_encode(R.MAV_TYPE_QUADROTOR, autopilot, base, v.modes.custom_mode(), status, 3),
               "telemetry")

    # ------------------------------------------------------------------ streams (simulated time)
    def periodic(self) -> None:
        """After every tick: whatever stream is due."""
        sim_time = self.v.flight.sim_time
        for mid, iv in self.intervals.items():
            if iv is None:
                continue
            if sim_time + 1e-9 >= self.next_telem[mid]:
                self.next_telem[mid] = max(self.next_telem[mid] + iv, sim_time + iv * 0.5)
                self._send_stream(mid, "telemetry")

    def set_interval(self, mid: int, us: float) -> int:
        """SET_MESSAGE_INTERVAL; returns the MAV_RESULT."""
        if mid not in self.intervals:
            return R.MAV_RESULT_DENIED
        if us < 0:
            self.intervals[mid] = None
        elif us == 0:
            self.intervals[mid] = (1.0 / self.args.telemetry_hz) if mid in POSITION_IDS else 1.0
        else:
            self.intervals[mid] = max(us / 1e6, self.v.flight.dt)
        self.next_telem[mid] = self.v.flight.sim_time
        return R.MAV_RESULT_ACCEPTED

    def _send_stream(self, mid: int, cls: str) -> None:
        if mid == R.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            self.global_position(cls)
        elif mid == R.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            self.local_position(cls)
        elif mid == R.MAVLINK_MSG_ID_MISSION_CURRENT:
            self.mission_current(cls)
        elif mid == R.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            self.ext_sys_state(cls)

    def send_requested(self, mid: int) -> bool:
        """REQUEST_MESSAGE (answers are protocol class); False for an id we do not send."""
        v = self.v
        if mid == R.MAVLINK_MSG_ID_HEARTBEAT:
            self.heartbeat()
        elif mid == R.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (R.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | R.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                    | R.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | R.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
            ver = ((4 << 24) | (5 << 16) | (0 << 8) | 255) if self.is_ap else ((1 << 24) | (15 << 16) | (0 << 8) | 255)
            v.send(v.mav.autopilot_version_encode(caps, ver, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8,
                                                  0, 0, 0x46414B45))
        elif mid == R.MAVLINK_MSG_ID_HOME_POSITION:
            home = v.frame
            v.send(v.mav.home_position_encode(
                int(round(home.lat * 1e7)), int(round(home.lon * 1e7)),
                int(round(home.alt * 1000)), 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
                int(v.flight.sim_time * 1e6)))
        elif mid in self.intervals:
            self._send_stream(mid, "proto")
        else:
            return False
        return True

    # ------------------------------------------------------------------ the messages
    def _tboot(self) -> int:
        return int(self.v.flight.sim_time * 1000) & 0xFFFFFFFF

    def global_position(self, cls: str) -> None:
        v = self.v
        fl = v.flight
        lat, lon = v.frame.ne_to_ll(fl.pos[0], fl.pos[1])
        alt_rel = -fl.pos[2]

        def cms(x):
            return max(-32768, min(32767, int(round(x * 100))))
        hdg = int(round(fl.heading * 100)) % 36000
        v.send(v.mav.global_position_int_encode(
            self._tboot(), int(round(lat * 1e7)), int(round(lon * 1e7)),
            int(round((v.frame.alt + alt_rel) * 1000)), int(round(alt_rel * 1000)),
            cms(fl.vel[0]), cms(fl.vel[1]), cms(fl.vel[2]), hdg), cls)

    def local_position(self, cls: str) -> None:
        v = self.v
        fl = v.flight
        v.send(v.mav.local_position_ned_encode(
            self._tboot(), fl.pos[0], fl.pos[1], fl.pos[2],
            fl.vel[0], fl.vel[1], fl.vel[2]), cls)

    def mission_current(self, cls: str) -> None:
        v = self.v
        runner = v.runner
        n = len(v.server.mission)
        if self.is_ap:
            total = n - 1 if n > 1 else UINT16_MAX
        else:
            total = n if n > 0 else UINT16_MAX
        state = runner.mission_state
        if total == UINT16_MAX:
            state = R.MISSION_STATE_NO_MISSION
        mode = 1 if (v.modes.in_auto_mission_mode() and runner.mission_started) else 0
        v.send(v.mav.mission_current_encode(runner.current_seq, total, state, mode), cls)

    def ext_sys_state(self, cls: str) -> None:
        v = self.v
        fl = v.flight
        if fl.landed:
            ls = R.MAV_LANDED_STATE_ON_GROUND
        elif fl.behaviour_name == "land" or (fl.vel[2] > 0.3 and -fl.pos[2] < 3.0):
            ls = R.MAV_LANDED_STATE_LANDING
        elif fl.vel[2] < -0.3 and -fl.pos[2] < 3.0:
            ls = R.MAV_LANDED_STATE_TAKEOFF
        else:
            ls = R.MAV_LANDED_STATE_IN_AIR
        v.send(v.mav.extended_sys_state_encode(R.MAV_VTOL_STATE_UNDEFINED, ls), cls)

