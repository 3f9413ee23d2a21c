"""COMMAND_LONG, COMMAND_INT and SET_MODE: each gets a COMMAND_ACK."""

from __future__ import annotations

import math

from .defs import MSGID_SET_MODE, mavlink, px4_split_mode

R = mavlink
# DISARM param2 that forces a disarm in the air
FORCE_DISARM_MAGIC = 21196


class Commands:
    """``v`` is the vehicle: log, send, mav, flight, modes, runner, telemetry."""

    def __init__(self, v):
        self.v = v
        self.log = v.log
        self.is_ap = v.is_ap

    def handlers(self):
        return {
            "COMMAND_LONG": self.on_COMMAND_LONG,
            "COMMAND_INT": self.on_COMMAND_INT,
            "SET_MODE": self.on_SET_MODE,
        }

    def _ack(self, cmd: int, result: int, src) -> None:
        self.v.send(self.v.mav.command_ack_encode(cmd, result, 0, 0, src[0], src[1]))

    def on_COMMAND_LONG(self, m, src) -> None:
        p = (m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7)
        self._ack(m.command, self.command(m.command, p), src)

    def on_COMMAND_INT(self, m, src) -> None:
        p = (m.param1, m.param2, m.param3, m.param4, m.x / 1e7, m.y / 1e7, m.z)
        self._ack(m.command, self.command(m.command, p), src)

    def on_SET_MODE(self, m, src) -> None:
        modes = self.v.modes
        if self.is_ap:
            res = modes.set_ap(int(m.custom_mode))
        else:
            main, sub = px4_split_mode(int(m.custom_mode))
            res = modes.set_px4(main, sub)
        # ArduPilot answers SET_MODE with a COMMAND_ACK whose command is the message id 11
        self._ack(MSGID_SET_MODE, res, src)

    def _arm_disarm(self, p) -> int:
        fl = self.v.flight
        if p[0] >= 0.5:
            if getattr(self.v.args, "refuse_arming", False):
                self.log("arming refused (--refuse-arming)")
                return R.MAV_RESULT_DENIED
            fl.arm()
            return R.MAV_RESULT_ACCEPTED
        if fl.armed and not fl.landed and int(round(p[1])) != FORCE_DISARM_MAGIC:
            self.log("disarm refused: in the air")
            return R.MAV_RESULT_DENIED
        fl.disarm("by command")
        return R.MAV_RESULT_ACCEPTED

    def _takeoff(self, p) -> int:
        v = self.v
        alt = p[6] if math.isfinite(p[6]) and p[6] > 0 else 2.5
        v.modes.enter_takeoff()
        v.runner.stop()
        v.flight.set_behaviour("takeoff", v.flight.beh_takeoff_then_hold(alt))
        return R.MAV_RESULT_ACCEPTED

    def command(self, cmd: int, p) -> int:
        """Run command cmd with params p (7 floats); returns the MAV_RESULT."""
        v = self.v
        if cmd == R.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._arm_disarm(p)
        if cmd == R.MAV_CMD_DO_SET_MODE:
            if self.is_ap:
                return v.modes.set_ap(int(round(p[1])))
            return v.modes.set_px4(int(round(p[1])), int(round(p[2])))
        if cmd == R.MAV_CMD_MISSION_START:
            return v.runner.start(int(p[0]) if math.isfinite(p[0]) else 0)
        if cmd in (R.MAV_CMD_NAV_RETURN_TO_LAUNCH, R.MAV_CMD_NAV_LAND, R.MAV_CMD_NAV_TAKEOFF):
            if not v.flight.armed:
                return R.MAV_RESULT_DENIED
            if cmd == R.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                return v.modes.set_rtl()
            if cmd == R.MAV_CMD_NAV_LAND:
                return v.modes.set_land()
            return self._takeoff(p)
        if cmd == R.MAV_CMD_DO_SET_MISSION_CURRENT:
            return v.runner.set_current_cmd(int(p[0]))
        if cmd == R.MAV_CMD_SET_MESSAGE_INTERVAL:
            return v.telemetry.set_interval(int(p[0]), p[1])
        if cmd == R.MAV_CMD_REQUEST_MESSAGE:
            return R.MAV_RESULT_ACCEPTED if v.telemetry.send_requested(int(p[0])) else R.MAV_RESULT_DENIED
        if cmd == R.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            v.telemetry.send_requested(R.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            return R.MAV_RESULT_ACCEPTED
        if cmd == R.MAV_CMD_GET_HOME_POSITION:
            v.telemetry.send_requested(R.MAVLINK_MSG_ID_HOME_POSITION)
            return R.MAV_RESULT_ACCEPTED
        self.log("command %d unsupported" % cmd)
        return R.MAV_RESULT_UNSUPPORTED
