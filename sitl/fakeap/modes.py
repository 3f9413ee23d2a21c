"""Flight modes: ArduPilot copter mode numbers, PX4 main / auto sub modes, and
what the vehicle does when a mode is set."""

from __future__ import annotations

from .defs import (AP_MODE_AUTO, AP_MODE_GUIDED, AP_MODE_LAND, AP_MODE_RTL, AP_MODE_SMART_RTL, AP_MODES,
                   PX4_AUTO_SUB, PX4_MAIN, PX4_MAIN_AUTO, PX4_SUB_LAND, PX4_SUB_LOITER, PX4_SUB_MISSION,
                   PX4_SUB_RTL, PX4_SUB_TAKEOFF, mavlink, px4_custom_mode)


class Modes:
    """The current mode.  ``v`` is the vehicle: log, flight, runner, telemetry."""

    def __init__(self, v):
        self.v = v
        self.log = v.log
        self.is_ap = v.is_ap
        self.mode_ap = 0  # STABILIZE
        self.px4_main, self.px4_sub = PX4_MAIN_AUTO, PX4_SUB_LOITER

    def name(self) -> str:
        if self.is_ap:
            return AP_MODES.get(self.mode_ap, str(self.mode_ap))
        main = PX4_MAIN.get(self.px4_main, str(self.px4_main))
        if self.px4_main == PX4_MAIN_AUTO:
            return "%s.%s" % (main, PX4_AUTO_SUB.get(self.px4_sub, str(self.px4_sub)))
        return main

    def in_auto_mission_mode(self) -> bool:
        if self.is_ap:
            return self.mode_ap == AP_MODE_AUTO
        return self.px4_main == PX4_MAIN_AUTO and self.px4_sub == PX4_SUB_MISSION

    # ---- what the heartbeat says
    def custom_mode(self) -> int:
        return self.mode_ap if self.is_ap else px4_custom_mode(self.px4_main, self.px4_sub)

    def base_mode_flags(self) -> int:
        """AUTO / GUIDED base_mode flags of the current mode."""
        R = mavlink
        if self.is_ap:
            if self.mode_ap in (AP_MODE_AUTO, AP_MODE_RTL, AP_MODE_LAND, AP_MODE_SMART_RTL):
                return R.MAV_MODE_FLAG_AUTO_ENABLED | R.MAV_MODE_FLAG_GUIDED_ENABLED
            if self.mode_ap == AP_MODE_GUIDED:
                return R.MAV_MODE_FLAG_GUIDED_ENABLED
            return 0
        if self.px4_main == PX4_MAIN_AUTO:
            return R.MAV_MODE_FLAG_AUTO_ENABLED | R.MAV_MODE_FLAG_GUIDED_ENABLED
        return 0

    # ---- setting modes
    def set_ap(self, mode: int) -> int:
        if mode not in AP_MODES:
            self.log("mode %d unknown: denied" % mode)
            return mavlink.MAV_RESULT_DENIED
        old = self.mode_ap
        self.mode_ap = mode
        if old != mode:
            self.log("mode %s -> %s" % (AP_MODES.get(old), AP_MODES[mode]))
        self.apply()
        return mavlink.MAV_RESULT_ACCEPTED

    def set_px4(self, main: int, sub: int) -> int:
        if main not in PX4_MAIN or (main == PX4_MAIN_AUTO and sub not in PX4_AUTO_SUB):
            self.log("PX4 mode %d/%d unknown: denied" % (main, sub))
            return mavlink.MAV_RESULT_DENIED
        if main != PX4_MAIN_AUTO:
            sub = 0
        old = self.name()
        self.px4_main, self.px4_sub = main, sub
        if old != self.name():
            self.log("mode %s -> %s" % (old, self.name()))
        self.apply()
        return mavlink.MAV_RESULT_ACCEPTED

    def set_rtl(self) -> int:
        return self.set_ap(AP_MODE_RTL) if self.is_ap else self.set_px4(PX4_MAIN_AUTO, PX4_SUB_RTL)

    def set_land(self) -> int:
        return self.set_ap(AP_MODE_LAND) if self.is_ap else self.set_px4(PX4_MAIN_AUTO, PX4_SUB_LAND)

    def enter_takeoff(self) -> None:
        """The mode of a TAKEOFF command (no reaction: the command starts the climb)."""
        if self.is_ap:
            self.mode_ap = AP_MODE_GUIDED
        else:
            self.px4_main, self.px4_sub = PX4_MAIN_AUTO, PX4_SUB_TAKEOFF

    def enter_px4_mission(self) -> None:
        """PX4: MISSION_START switches to AUTO.MISSION (no reaction: it starts the mission)."""
        old = self.name()
        self.px4_main, self.px4_sub = PX4_MAIN_AUTO, PX4_SUB_MISSION
        if old != self.name():
            self.log("mode %s -> %s" % (old, self.name()))

    def _kind(self) -> str:
        if self.is_ap:
            return {AP_MODE_AUTO: "mission", AP_MODE_RTL: "rtl", AP_MODE_LAND: "land",
                    AP_MODE_SMART_RTL: "rtl"}.get(self.mode_ap, "hold")
        if self.px4_main == PX4_MAIN_AUTO:
            return {PX4_SUB_MISSION: "mission", PX4_SUB_RTL: "rtl", PX4_SUB_LAND: "land",
                    PX4_SUB_TAKEOFF: "takeoff"}.get(self.px4_sub, "hold")
        return "hold"

    def apply(self) -> None:
        """React to the mode that was just set."""
        v = self.v
        fl, runner = v.flight, v.runner
        v.telemetry.heartbeat()
        kind = self._kind()
        if not fl.armed:
            return
        if kind == "mission":
            runner.resume()
            return
        if kind == "takeoff":
            if fl.behaviour_name != "takeoff":
                runner.pause()
                fl.set_behaviour("takeoff", fl.beh_takeoff_then_hold(2.5))
            return
        if fl.landed and kind in ("hold", "rtl", "land"):
            runner.pause()
            fl.set_behaviour("idle", None)
            return
        runner.pause()
        if kind == "rtl":
            fl.set_behaviour("rtl", fl.beh_rtl())
        elif kind == "land":
            fl.set_behaviour("land", fl.beh_land(None))
        else:
            fl.set_behaviour("hold", fl.beh_hold(fl.pos))
