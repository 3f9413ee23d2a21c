"""Flying the stored mission: MISSION_START, the current item, pause / resume,
DO_JUMP and DO_CHANGE_SPEED, and the waypoint planning (corner speeds, stop
points, one leg of look-ahead)."""

from __future__ import annotations

import math
from typing import Any, Dict, Optional, Tuple

from .defs import GLOBAL_FRAMES, NAV_COMMANDS, mavlink
from .geo import v_norm, v_sub

WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
LOITER_TIME = mavlink.MAV_CMD_NAV_LOITER_TIME
LAND = mavlink.MAV_CMD_NAV_LAND
TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
RTL = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
DO_JUMP = mavlink.MAV_CMD_DO_JUMP
DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED


def _positive(v: float) -> float:
    """v if it is a finite positive number, else 0."""
    return v if math.isfinite(v) and v > 0 else 0.0


class MissionRunner:
    """Mission execution state.  ``v`` is the vehicle: args, log, send, mav,
    server (the mission), flight, modes, telemetry."""

    def __init__(self, v):
        self.v = v
        self.args = v.args
        self.log = v.log
        self.is_ap = v.is_ap
        self.mission_state = mavlink.MISSION_STATE_NOT_STARTED
        self.mission_started = False
        self.mission_paused = False
        self.current_seq = self.first_item()
        self.jump_counters: Dict[int, int] = {}
        self.last_nav_target: Optional[Tuple[float, float, float]] = None

    @property
    def mission(self):
        return self.v.server.mission

    def first_item(self) -> int:
        return 1 if self.is_ap else 0

    # ------------------------------------------------------------------ control
    def mission_changed(self) -> None:
        """The stored mission changed (upload, clear)."""
        if self.mission_started and self.current_seq >= len(self.mission):
            self.log("mission changed under a running mission: current item gone, holding")
            self.finish(complete=False)
        if not self.mission_started:
            self.current_seq = self.first_item()
            self.mission_state = (mavlink.MISSION_STATE_NOT_STARTED if self.first_item() < len(self.mission)
                                  else mavlink.MISSION_STATE_NO_MISSION)

    def start(self, first: int) -> int:
        """MISSION_START; returns the MAV_RESULT."""
        R = mavlink
        v = self.v
        if not v.flight.armed:
            self.log("MISSION_START denied: not armed")
            return R.MAV_RESULT_DENIED
        if self.is_ap and not v.modes.in_auto_mission_mode():
            self.log("MISSION_START denied: mode %s is not AUTO" % v.modes.name())
            return R.MAV_RESULT_DENIED
        start = first if first > 0 else self.first_item()
        if start < self.first_item():
            start = self.first_item()
        if start >= len(self.mission):
            self.log("MISSION_START denied: no mission items (count %d)" % len(self.mission))
            return R.MAV_RESULT_DENIED
        if not self.is_ap:
            v.modes.enter_px4_mission()
        self.jump_counters = {}
        self.last_nav_target = None
        v.flight.speed = self.args.default_speed
        self.mission_started = True
        self.mission_paused = False
        self.mission_state = R.MISSION_STATE_ACTIVE
        self.log("mission started at item %d of %d" % (start, len(self.mission)))
        v.flight.set_behaviour("mission", self.run(start))
        v.telemetry.heartbeat()
        return R.MAV_RESULT_ACCEPTED

    def set_current_cmd(self, seq: int) -> int:
        """DO_SET_MISSION_CURRENT / MISSION_SET_CURRENT; returns the MAV_RESULT."""
        if seq < 0 or seq >= len(self.mission):
            return mavlink.MAV_RESULT_DENIED
        self.set_current(seq)
        if self.mission_started and not self.mission_paused and self.v.flight.behaviour_name == "mission":
            self.v.flight.set_behaviour("mission", self.run(seq))
        return mavlink.MAV_RESULT_ACCEPTED

    def set_current(self, seq: int) -> None:
        if seq != self.current_seq:
            self.current_seq = seq
            self.v.telemetry.mission_current("telemetry")

    def pause(self) -> None:
        if self.mission_started and self.v.flight.behaviour_name == "mission":
            self.mission_paused = True
            self.mission_state = mavlink.MISSION_STATE_PAUSED
            self.log("mission paused at item %d" % self.current_seq)

    def resume(self) -> None:
        """Back in the mission mode: a paused mission goes on (in the air only)."""
        if self.mission_started and self.mission_paused and not self.v.flight.landed:
            self.log("resuming mission at item %d" % self.current_seq)
            self.mission_paused = False
            self.mission_state = mavlink.MISSION_STATE_ACTIVE
            self.v.flight.set_behaviour("mission", self.run(self.current_seq))

    def stop(self) -> None:
        if self.mission_started:
            self.mission_started = False
            self.mission_paused = False
            self.mission_state = mavlink.MISSION_STATE_NOT_STARTED

    def finish(self, complete: bool = True) -> None:
        v = self.v
        fl = v.flight
        self.mission_started = False
        self.mission_paused = False
        self.mission_state = mavlink.MISSION_STATE_COMPLETE if complete else mavlink.MISSION_STATE_NOT_STARTED
        if complete:
            self.log("mission complete")
            v.send(v.mav.statustext_encode(mavlink.MAV_SEVERITY_INFO, b"Mission complete"), "telemetry")
        v.telemetry.mission_current("telemetry")
        if fl.landed or not fl.armed:
            fl.set_behaviour("idle", None)
        else:
            tgt = self.last_nav_target if self.last_nav_target is not None else fl.pos
            fl.set_behaviour("hold", fl.beh_hold(tgt))

    def reached(self, seq: int) -> None:
        self.v.send(self.v.mav.mission_item_reached_encode(seq), "telemetry")
        self.log("reached item %d" % seq)

    # ------------------------------------------------------------------ geometry and look-ahead
    def item_target(self, it: Dict[str, Any]) -> Tuple[float, float, float]:
        """NED target (metres around home) of a nav item; lat=lon=0 means here."""
        pos = self.v.flight.pos
        if it["frame"] in GLOBAL_FRAMES:
            if it["x"] == 0 and it["y"] == 0:
                n, e = pos[0], pos[1]
            else:
                n, e = self.v.frame.ll_to_ne(it["x"] / 1e7, it["y"] / 1e7)
        else:
            n, e = pos[0], pos[1]
        z = it["z"] if math.isfinite(it["z"]) else -pos[2]
        alt = z - self.v.frame.alt if it["frame"] in (0, 5) else z
        return (n, e, -alt)

    def next_nav(self, i: int) -> Optional[Dict[str, Any]]:
        """Peek the next nav item after index i (following DO_JUMPs that still have repeats)."""
        seen = 0
        j = i + 1
        counters = dict(self.jump_counters)
        while j < len(self.mission) and seen < 50:
            seen += 1
            it = self.mission[j]
            c = it["command"]
            if c in NAV_COMMANDS:
                return it
            if c == DO_JUMP:
                left = counters.get(j, int(it["param2"]) if math.isfinite(it["param2"]) else 0)
                if left != 0:
                    counters[j] = left - 1 if left > 0 else left
                    j = int(it["param1"]) if math.isfinite(it["param1"]) else j + 1
                    continue
            j += 1
        return None

    def leg_after(self, i: int, nxt: Dict[str, Any]) -> Tuple[float, bool]:
        """The commanded speed of the leg from item i to the nav item nxt (a
        DO_CHANGE_SPEED between them applies) and whether nxt is a stop point
        (a hover, a hold, the last nav item, or followed by an item at its own
        position)."""
        j = int(nxt["seq"]) if isinstance(nxt.get("seq"), int) else i + 1
        speed = self.v.flight.speed
        for k in range(i + 1, min(j, len(self.mission))):
            it = self.mission[k]
            if it["command"] == DO_CHANGE_SPEED and math.isfinite(it["param2"]) \
                    and it["param2"] > 0:
                speed = float(it["param2"])
        hold = _positive(nxt["param1"])
        after = self.next_nav(j) if j < len(self.mission) else None
        stop = nxt["command"] == LOITER_TIME or hold > 0 or after is None \
            or after["command"] in (LAND, TAKEOFF)
        if not stop and after["command"] in (16, 19):
            stop = v_norm(v_sub(self.item_target(after), self.item_target(nxt))) <= 1e-3
        return speed, stop

    def _approach(self, i: int, cmd: int, tgt, hold: float) -> Tuple[bool, Optional[float]]:
        """How to arrive at the waypoint / loiter item i at tgt: (stop point?, corner speed)."""
        a = self.args
        fl = self.v.flight
        nxt = self.next_nav(i)
        stop = cmd == LOITER_TIME or hold > 0 or nxt is None or nxt["command"] in (LAND, TAKEOFF)
        corner = None
        if not stop and nxt is not None and nxt["command"] in (16, 19):
            nt = self.item_target(nxt)
            leg1 = v_sub(tgt, fl.pos)
            leg2 = v_sub(nt, tgt)
            n1, n2 = v_norm(leg1), v_norm(leg2)
            if n2 <= 1e-3:
                # the next nav item is at this very point (the waypoint
                # that ends the leg into a hover): arrive at rest, as a
                # copter braking for the hover does, instead of
                # overshooting and coming back
                stop = True
            elif n1 > 1e-3:
                cosang = (leg1[0] * leg2[0] + leg1[1] * leg2[1] + leg1[2] * leg2[2]) / (n1 * n2)
                corner = fl.speed * max(0.2, min(1.0, cosang))
            if not stop:
                # look one leg ahead, as a copter's waypoint planner does:
                # arrive no faster than the next leg's commanded speed,
                # and slow enough to brake for a stop at its end
                nxt_speed, nxt_stop = self.leg_after(i, nxt)
                lim = nxt_speed
                if nxt_stop:
                    lim = min(lim, math.sqrt(2.0 * a.brake_fraction * a.a_max * n2))
                corner = lim if corner is None else min(corner, lim)
        return stop, corner

    # ------------------------------------------------------------------ the mission behaviour
    def _do_item(self, i: int, it: Dict[str, Any]) -> int:
        """Run a DO_CHANGE_SPEED / DO_JUMP item; returns the next index."""
        if it["command"] == DO_CHANGE_SPEED:
            if math.isfinite(it["param2"]) and it["param2"] > 0:
                self.v.flight.speed = float(it["param2"])
                self.log("speed set to %.2f m/s" % self.v.flight.speed)
            self.reached(i)
            return i + 1
        tgt = int(it["param1"]) if math.isfinite(it["param1"]) else -1
        rep = int(it["param2"]) if math.isfinite(it["param2"]) else 0
        left = self.jump_counters.get(i, rep)
        self.reached(i)
        if left != 0 and 0 <= tgt < len(self.mission):
            if left > 0:
                self.jump_counters[i] = left - 1
            self.log("DO_JUMP to %d (%s left)" % (tgt, "inf" if left < 0 else left - 1))
            return tgt
        return i + 1

    def _fly_waypoint(self, i: int, it: Dict[str, Any]):
        """Fly a WAYPOINT / LOITER_TIME item, then its hold time."""
        fl = self.v.flight
        cmd = it["command"]
        radius = self.args.accept_radius
        tgt = self.item_target(it)
        hold = _positive(it["param1"])
        if cmd == WAYPOINT and math.isfinite(it["param2"]) and it["param2"] > 0:
            radius = float(it["param2"])
        stop, corner = self._approach(i, cmd, tgt, hold)
        if fl.landed:
            fl.landed = False
        self.last_nav_target = tgt
        yield from fl.beh_goto(tgt, radius, stop, corner)
        if hold > 0:
            self.log("item %d: holding %.1f s" % (i, hold))
            t_end = fl.sim_time + hold
            while fl.sim_time < t_end:
                fl.guide(tgt, stop=True)
                yield

    def run(self, start: int):
        """The mission behaviour (a flight behaviour generator) from item start."""
        fl = self.v.flight
        i = start
        while True:
            if i >= len(self.mission):
                self.finish(True)
                return
            it = self.mission[i]
            self.set_current(i)
            cmd = it["command"]
            if cmd in (DO_CHANGE_SPEED, DO_JUMP):
                i = self._do_item(i, it)
                continue
            if cmd == TAKEOFF:
                tgt = self.item_target(it)
                yield from fl.beh_takeoff(-tgt[2])
                self.last_nav_target = fl.pos
            elif cmd in (WAYPOINT, LOITER_TIME):
                yield from self._fly_waypoint(i, it)
            elif cmd in (LAND, RTL):
                if cmd == RTL:
                    yield from fl.beh_rtl()
                elif it["frame"] in GLOBAL_FRAMES and not (it["x"] == 0 and it["y"] == 0):
                    yield from fl.beh_land(self.v.frame.ll_to_ne(it["x"] / 1e7, it["y"] / 1e7))
                else:
                    yield from fl.beh_land(None)
                self.reached(i)
                self.finish(True)
                return
            self.reached(i)
            i += 1
