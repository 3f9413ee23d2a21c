"""The flight model: copter-like kinematics in simulated time, arming, the
basic behaviours (hold, takeoff, goto, land, RTL) and the speed-up clock.

A behaviour is a generator that sets the desired velocity once per tick
(``yield``); ``step`` runs the current one, then moves the vehicle: the
velocity goes toward the desired one by at most a_max * dt per tick.
"""

from __future__ import annotations

import math
from typing import Optional

from .geo import h_norm, v_add, v_norm, v_scale, v_sub

# a simulation catching up runs at most this many ticks per loop pass
MAX_CATCH_UP_STEPS = 5000


class Flight:
    """Kinematic state and behaviours.  ``v`` is the vehicle: args, log,
    telemetry (heartbeat on arm / disarm)."""

    def __init__(self, v):
        self.v = v
        self.args = v.args
        self.log = v.log
        self.armed = False
        self.pos = (0.0, 0.0, 0.0)  # NED metres around home
        self.vel = (0.0, 0.0, 0.0)
        self.v_des = (0.0, 0.0, 0.0)
        self.heading = 0.0
        self.landed = True
        self.speed = v.args.default_speed
        self.behaviour = None  # generator, one step per tick
        self.behaviour_name = "idle"
        self.sim_time = 0.0
        self.dt = v.args.tick
        self.wall_sim0 = 0.0  # wall time of sim_time 0 (moves when the simulation slips)

    # ------------------------------------------------------------------ arming
    def arm(self) -> None:
        if not self.armed:
            self.armed = True
            self.behaviour = None
            self.behaviour_name = "idle"
            self.log("ARMED")
            self.v.telemetry.heartbeat()

    def disarm(self, why: str) -> None:
        if self.armed:
            self.armed = False
            self.log("DISARMED (%s)" % why)
            self.v.telemetry.heartbeat()
        self.behaviour = None
        self.behaviour_name = "idle"

    def set_behaviour(self, name: str, gen) -> None:
        if name != self.behaviour_name:
            self.log("behaviour %s -> %s" % (self.behaviour_name, name))
        self.behaviour_name = name
        self.behaviour = gen

    def hold_here(self) -> None:
        self.set_behaviour("hold", self.beh_hold(self.pos))

    # ------------------------------------------------------------------ guidance
    def guide(self, tgt, stop: bool, corner_speed: Optional[float] = None,
              speed: Optional[float] = None) -> float:
        """Set the desired velocity toward tgt; returns the 3D distance."""
        a = self.args
        d = v_sub(tgt, self.pos)
        dist = v_norm(d)
        s = self.speed if speed is None else speed
        brake = a.brake_fraction * a.a_max
        if stop:
            # braking profile; never more than what reaches the point within one tick
            s = min(s, math.sqrt(2.0 * brake * dist), dist / self.dt)
        elif corner_speed is not None:
            s = min(s, math.sqrt(corner_speed ** 2 + 2.0 * brake * dist))
        if dist < 1e-6:
            vd = (0.0, 0.0, 0.0)
        else:
            vd = v_scale(d, s / dist)
        vz = min(max(vd[2], -a.climb_rate), a.descent_rate)
        self.v_des = (vd[0], vd[1], vz)
        return dist

    def guide_vertical(self, target_alt: float, rate: float, hold_ne) -> float:
        """Climb/descend vertically to target_alt while holding hold_ne; returns |dalt|."""
        a = self.args
        dalt = target_alt - (-self.pos[2])
        s = min(rate, math.sqrt(2.0 * 0.8 * a.a_max * abs(dalt)), abs(dalt) / self.dt)
        vz = -math.copysign(s, dalt)
        hd = (hold_ne[0] - self.pos[0], hold_ne[1] - self.pos[1])
        hdist = math.hypot(hd[0], hd[1])
        hs = min(self.speed, math.sqrt(2.0 * 0.8 * a.a_max * hdist), hdist / self.dt)
        if hdist > 1e-6:
            self.v_des = (hd[0] / hdist * hs, hd[1] / hdist * hs, vz)
        else:
            self.v_des = (0.0, 0.0, vz)
        return abs(dalt)

    # ------------------------------------------------------------------ behaviours (generators)
    def beh_hold(self, tgt):
        tgt = tuple(tgt)
        while True:
            self.guide(tgt, stop=True)
            yield

    def beh_takeoff(self, alt: float):
        ne = (self.pos[0], self.pos[1])
        if -self.pos[2] >= alt - 0.2:
            return
        self.landed = False
        while self.guide_vertical(alt, self.args.climb_rate, ne) > 0.2:
            yield

    def beh_takeoff_then_hold(self, alt: float):
        yield from self.beh_takeoff(alt)
        self.log("takeoff to %.1f m complete" % alt)
        yield from self.beh_hold(self.pos)

    def beh_goto(self, tgt, radius: float, stop: bool, corner: Optional[float]):
        """Fly toward tgt until within radius; a stop point must also be (nearly) at rest."""
        while True:
            dist = self.guide(tgt, stop=stop, corner_speed=corner)
            if dist <= radius and (not stop or v_norm(self.vel) <= 0.5):
                return
            yield

    def beh_land(self, ne):
        if ne is not None:
            tgt = (ne[0], ne[1], self.pos[2])
            if h_norm(v_sub(tgt, self.pos)) > self.args.accept_radius:
                yield from self.beh_goto(tgt, self.args.accept_radius, True, None)
        hold = (self.pos[0], self.pos[1]) if ne is None else ne
        while not (self.pos[2] >= -0.01 and abs(self.vel[2]) < 0.05):
            self.guide_vertical(-10.0, self.args.land_speed, hold)
            vz = min(self.v_des[2], self.args.land_speed)
            self.v_des = (self.v_des[0], self.v_des[1], vz)
            yield
        self.landed = True
        self.log("landed")
        self.disarm("landed")

    def beh_rtl(self):
        a = self.args
        alt = -self.pos[2]
        if alt < a.rtl_alt:
            here = (self.pos[0], self.pos[1])
            while self.guide_vertical(a.rtl_alt, a.climb_rate, here) > 0.2:
                yield
            alt = a.rtl_alt
        tgt = (0.0, 0.0, -alt)
        yield from self.beh_goto(tgt, a.accept_radius, True, None)
        yield from self.beh_land((0.0, 0.0))

    # ------------------------------------------------------------------ simulation
    def _run_behaviour(self) -> None:
        if self.armed and self.behaviour is not None:
            gen = self.behaviour
            try:
                next(gen)
            except StopIteration:
                if self.behaviour is gen:
                    # the behaviour ended without handing over to another one
                    if self.armed and not self.landed:
                        self.hold_here()
                    else:
                        self.set_behaviour("idle", None)
        elif self.armed:
            self.v_des = (0.0, 0.0, 0.0) if self.landed else self.v_des
            if not self.landed and self.behaviour is None:
                self.hold_here()
        else:
            # disarmed: on the ground nothing moves; in the air it falls (forced disarm)
            self.v_des = (0.0, 0.0, 0.0) if self.landed else (0.0, 0.0, 10.0)

    def step(self) -> None:
        """One tick: the behaviour, then the kinematics."""
        a = self.args
        dt = self.dt
        self._run_behaviour()
        if not self.armed and self.landed:
            self.vel = (0.0, 0.0, 0.0)
        else:
            dv = v_sub(self.v_des, self.vel)
            mag = v_norm(dv)
            lim = a.a_max * dt
            if mag > lim:
                dv = v_scale(dv, lim / mag)
            self.vel = v_add(self.vel, dv)
            self.pos = v_add(self.pos, v_scale(self.vel, dt))
            if self.pos[2] > 0.0:
                self.pos = (self.pos[0], self.pos[1], 0.0)
                self.vel = (0.0, 0.0, 0.0) if not self.armed or self.landed else (self.vel[0], self.vel[1], min(self.vel[2], 0.0))
                if not self.armed:
                    self.landed = True
        if h_norm(self.vel) > 0.3:
            self.heading = math.degrees(math.atan2(self.vel[1], self.vel[0])) % 360.0
        self.sim_time += dt

    # ------------------------------------------------------------------ speed-up clock
    def start_clock(self, now: float) -> None:
        self.wall_sim0 = now

    def catch_up(self, now: float, on_tick) -> None:
        """Run the ticks (each followed by on_tick()) that simulated time owes
        at wall time now (--speedup); if that is too many, let it slip."""
        target = (now - self.wall_sim0) * self.args.speedup
        steps = 0
        while self.sim_time + self.dt <= target and steps < MAX_CATCH_UP_STEPS:
            self.step()
            on_tick()
            steps += 1
        if steps >= MAX_CATCH_UP_STEPS:  # too slow to keep up: let simulated time slip
            self.wall_sim0 = now - self.sim_time / self.args.speedup

    def next_tick_wall(self) -> float:
        return self.wall_sim0 + (self.sim_time + self.dt) / self.args.speedup
