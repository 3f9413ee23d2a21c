"""The vehicle: owns the pieces (link, codec, mission server and store, flight
model, modes, mission runner, telemetry, commands), dispatches incoming
messages and runs the main loop."""

from __future__ import annotations

import argparse
import json
import time
import traceback

from .codec import Codec
from .commands import Commands
from .defs import FLAVOR_ARDUPILOT
from .flight import Flight
from .geo import HomeFrame
from .log import Log
from .mission_server import MissionServer
from .mission_runner import MissionRunner
from .modes import Modes
from .net import FaultInjector, Link, new_stats
from .store import Store
from .telemetry import Telemetry

# background traffic that is neither logged nor handled
IGNORED_TYPES = ("SYSTEM_TIME", "REQUEST_DATA_STREAM", "TIMESYNC", "RADIO_STATUS", "PING")


class Vehicle:
    def __init__(self, args: argparse.Namespace, log: Log):
        self.args = args
        self.log = log
        self.flavor = args.flavor
        self.is_ap = self.flavor == FLAVOR_ARDUPILOT
        self.t0 = time.monotonic()
        self.running = True
        self.gcs_seen = False

        self.stats = new_stats()
        faults = FaultInjector(args.seed, drop=args.drop, duplicate=args.duplicate, reorder=args.reorder,
                               corrupt=args.corrupt, reorder_hold_ms=args.reorder_hold_ms,
                               stats=self.stats, log=log)
        self.link = Link(args.listen, faults, args.delay_ms, self.stats, log)
        self.codec = Codec(args.sysid, args.compid, self.stats, log,
                           keyfile=args.require_signing, link_id=args.signing_link_id)
        self.mav = self.codec.mav

        self.home = args.home
        self.frame = HomeFrame(*args.home)
        self.server = MissionServer(self)
        self.store = Store(args.store, self.server.store_doc)
        self.flight = Flight(self)
        self.modes = Modes(self)
        self.runner = MissionRunner(self)
        self.telemetry = Telemetry(self)
        self.commands = Commands(self)
        self.handlers = dict(self.server.handlers(), **self.commands.handlers())
        self.log.sim_time = lambda: self.flight.sim_time

        self.store.write()

    @property
    def port(self) -> int:
        return self.link.port

    # ------------------------------------------------------------------ send
    def send(self, msg, cls: str = "proto") -> None:
        """Encode and send msg; cls "proto" (answers, logged) or "telemetry"
        picks the fault stream."""
        data = self.codec.encode(msg)
        if cls == "proto":
            self.log("TX %s" % msg)
        self.link.emit(data, cls, msg.get_type())

    # ------------------------------------------------------------------ receive
    def _process_datagram(self, data: bytes, addr) -> None:
        link = self.link
        for m in self.codec.decode(data):
            if not link.fixed_peer and link.peer != addr:
                self.log("peer is now %s" % (addr,))
                link.peer = addr
                self.telemetry.greet()  # greet the new peer right away
            try:
                self.handle(m)
            except Exception as e:  # never die on a weird message
                self.log("ERROR handling %s: %s\n%s" % (m.get_type(), e, traceback.format_exc()))

    def _for_us(self, m) -> bool:
        ts = getattr(m, "target_system", 0)
        tc = getattr(m, "target_component", 0)
        ok = ts in (0, self.args.sysid) and tc in (0, self.args.compid)
        if not ok:
            self.log("RX %s not for us (target %d/%d), ignored" % (m.get_type(), ts, tc))
        return ok

    def handle(self, m) -> None:
        t = m.get_type()
        src = (m.get_srcSystem(), m.get_srcComponent())
        if t == "HEARTBEAT":
            if not self.gcs_seen:
                self.gcs_seen = True
                self.log("RX first HEARTBEAT from %d/%d: %s" % (src[0], src[1], m))
            return
        if t in IGNORED_TYPES:
            return
        self.log("RX %s from %d/%d%s: %s" % (t, src[0], src[1],
                                            " signed(link %s)" % m.get_link_id() if m.get_signed() else "", m))
        h = self.handlers.get(t)
        if h is None:
            return
        if not self._for_us(m):
            return
        h(m, src)

    # ------------------------------------------------------------------ main loop
    def _wake_time(self, deadline: float) -> float:
        wake = min(self.telemetry.next_hb_wall, deadline, self.flight.next_tick_wall())
        for w in (self.server.next_wake(), self.link.next_wake()):
            if w is not None:
                wake = min(wake, w)
        return wake

    def run(self) -> int:
        a = self.args
        deadline = self.t0 + a.exit_after
        self.log("fake autopilot: flavor=%s sysid=%d compid=%d port=%d legacy=%s signing=%s speedup=%g "
                 "faults(drop=%g dup=%g reorder=%g delay_ms=%g corrupt=%g seed=%d) home=%s"
                 % (self.flavor, a.sysid, a.compid, self.port, a.legacy, self.codec.signing, a.speedup,
                    a.drop, a.duplicate, a.reorder, a.delay_ms, a.corrupt, a.seed, a.home))
        self.flight.start_clock(time.monotonic())
        while self.running:
            now = time.monotonic()
            if now >= deadline:
                self.log("--exit-after %.1f s reached: exiting" % a.exit_after)
                break
            self.telemetry.heartbeat_timer(now)  # wall clock, 1 Hz
            self.flight.catch_up(now, self.telemetry.periodic)  # simulated time
            self.server.timer(now)
            self.link.release_held_in(now, self._process_datagram)
            self.link.flush(now)
            # wait
            now = time.monotonic()
            timeout = min(max(self._wake_time(deadline) - now, 0.0), 0.05)
            timeout = max(timeout, 0.004) if timeout > 0 else 0.0
            if self.link.wait(timeout):
                self.link.recv_all(self._process_datagram)
        self.store.flush()
        self.log("exit: stats %s" % json.dumps(self.stats, sort_keys=True))
        self.link.close()
        return 0
