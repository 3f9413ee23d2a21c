#!/usr/bin/env python3
"""Fake MAVLink 2 autopilot (ArduPilot or PX4 flavour) for integration tests.

It speaks the MAVLink mission protocol (upload / download / clear) over UDP,
with seeded fault injection on whole datagrams, optional MAVLink 2 signing,
a JSON "store" of the accepted mission, and a copter-like kinematic flight
simulation that can fly the stored mission at an adjustable speed-up.

Socket I/O is done here with the ``socket`` module; a pymavlink ``MAVLink``
object (ardupilotmega dialect, which includes common) is used only to encode
and decode, so that faults act on whole datagrams.

Run ``fake_autopilot.py --help`` for the command line.  Once the socket is
bound the script prints ``READY <port>`` on stdout.  Everything else (the
protocol log) goes to stderr, or to ``--log FILE``.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import os
import random
import select
import signal
import socket
import sys
import tempfile
import time
from typing import Any, Dict, List, Optional, Tuple

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

# --------------------------------------------------------------------------
# constants

EARTH_RADIUS = 6378137.0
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

# incoming message ids that are "background" traffic (own fault RNG stream)
IN_BACKGROUND_IDS = {0, 2, 66, 111, 109, 4}  # HEARTBEAT SYSTEM_TIME REQUEST_DATA_STREAM TIMESYNC RADIO_STATUS PING

MSGID_SET_MODE = 11


def px4_custom_mode(main: int, sub: int) -> int:
    return (main << 16) | (sub << 24)


def px4_split_mode(custom_mode: int) -> Tuple[int, int]:
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def _fmt_float(v: float) -> Any:
    return None if (v is None or not math.isfinite(v)) else float(v)


def _now_signing_timestamp() -> int:
    """MAVLink 2 signing timestamp: 10 us units since 2015-01-01."""
    return int(max(time.time() - 1420070400, 0) * 100_000)


# --------------------------------------------------------------------------
# logging

class Log:
    def __init__(self, stream, t0: float):
        self.stream = stream
        self.t0 = t0
        self.sim_time = lambda: 0.0

    def __call__(self, msg: str) -> None:
        try:
            self.stream.write("[fake-ap %8.3f sim=%8.2f] %s\n" % (
                time.monotonic() - self.t0, self.sim_time(), msg))
            self.stream.flush()
        except (OSError, ValueError):
            pass


# --------------------------------------------------------------------------
# small vector helpers (N, E, D tuples)

def v_sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def v_add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def v_scale(a, k):
    return (a[0] * k, a[1] * k, a[2] * k)


def v_norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def h_norm(a):
    return math.hypot(a[0], a[1])


# --------------------------------------------------------------------------
# sink used by the pymavlink encoder

class _Sink:
    def __init__(self):
        self.chunks: List[bytes] = []

    def write(self, data):
        self.chunks.append(bytes(data))

    def take(self) -> bytes:
        data = b"".join(self.chunks)
        self.chunks = []
        return data


class _MAVLink(mavlink.MAVLink):
    """pymavlink's MAVLink with one change to signature checking: a stream's
    last timestamp is only remembered once the signature verified (pymavlink
    stores it first, so a wrongly keyed sender could lock out the real GCS).
    The timestamp rules are otherwise pymavlink's: strictly increasing per
    (link id, system, component); a new stream at most 60 s behind us."""

    def check_signature(self, msgbuf, srcSystem, srcComponent):
        import hashlib
        import struct
        link_id = msgbuf[-13]
        tlow, thigh = struct.unpack("<IH", bytes(msgbuf[-12:-6]))
        timestamp = tlow + (thigh << 32)
        key = (link_id, srcSystem, srcComponent)
        last = self.signing.stream_timestamps.get(key)
        if last is not None:
            if timestamp <= last:
                return False
        elif timestamp + 6000 * 1000 < self.signing.timestamp:
            return False
        h = hashlib.new("sha256")
        h.update(self.signing.secret_key)
        h.update(msgbuf[:-6])
        if h.digest()[:6] != bytes(msgbuf[-6:]):
            return False
        self.signing.stream_timestamps[key] = timestamp
        self.signing.timestamp = max(self.signing.timestamp, timestamp)
        return True


# --------------------------------------------------------------------------
# fault injection

class FaultStream:
    """One seeded fault decision stream; every packet consumes exactly 5 draws,
    so the decisions only depend on the packet's index in its stream."""

    def __init__(self, seed: int):
        self.rng = random.Random(seed)
        self.count = 0

    def draw(self) -> Tuple[float, float, float, float, float]:
        self.count += 1
        r = self.rng
        return (r.random(), r.random(), r.random(), r.random(), r.random())


def corrupt_datagram(data: bytes, r: float) -> bytes:
    """Flip one byte after the MAVLink header (in payload or CRC), so the CRC
    check of the receiver fails."""
    if len(data) < 3:
        return bytes(b ^ 0xFF for b in data)
    if data[0] == 0xFD:
        hdr = 10
    elif data[0] == 0xFE:
        hdr = 6
    else:
        hdr = 1
    mlen = data[1]
    end = min(len(data), hdr + mlen + 2)
    if end <= hdr:
        idx = len(data) - 1
    else:
        idx = hdr + min(int(r * (end - hdr)), end - hdr - 1)
    b = bytearray(data)
    b[idx] ^= 0xFF
    return bytes(b)


def peek_msgid(data: bytes) -> Optional[int]:
    if len(data) >= 10 and data[0] == 0xFD:
        return data[7] | (data[8] << 8) | (data[9] << 16)
    if len(data) >= 6 and data[0] == 0xFE:
        return data[5]
    return None


# --------------------------------------------------------------------------
# the autopilot

class FakeAutopilot:
    def __init__(self, args: argparse.Namespace, log: Log):
        self.args = args
        self.log = log
        self.flavor = args.flavor
        self.is_ap = self.flavor == FLAVOR_ARDUPILOT
        self.t0 = time.monotonic()
        self.running = True

        # ---- network
        self.sock: Optional[socket.socket] = None
        self.peer: Optional[Tuple] = None
        self.fixed_peer = False
        self._open_socket(args.listen)

        # ---- MAVLink encoder/decoder
        self.sink = _Sink()
        self.mav = _MAVLink(self.sink, srcSystem=args.sysid, srcComponent=args.compid)
        self.mav.robust_parsing = True
        self.signing = False
        if args.require_signing:
            with open(args.require_signing, "rb") as f:
                key = f.read()
            if len(key) != 32:
                raise SystemExit("--require-signing: key file must hold exactly 32 bytes, got %d" % len(key))
            self.mav.signing.secret_key = key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = args.signing_link_id
            self.mav.signing.timestamp = _now_signing_timestamp()
            self.mav.signing.allow_unsigned_callback = self._allow_unsigned
            self.signing = True

        # ---- faults
        master = random.Random(args.seed)
        seeds = [master.getrandbits(64) for _ in range(4)]
        self.fault_in = {"proto": FaultStream(seeds[0]), "background": FaultStream(seeds[1])}
        self.fault_out = {"proto": FaultStream(seeds[2]), "telemetry": FaultStream(seeds[3])}
        self.held_in: Dict[str, Optional[Tuple[float, bytes, Tuple]]] = {"proto": None, "background": None}
        self.held_out: Dict[str, Optional[Tuple[float, bytes]]] = {"proto": None, "telemetry": None}
        self.out_queue: List[Tuple[float, int, bytes]] = []  # (due wall, order, data)
        self.out_order = 0
        self.stats = {"rx": 0, "rx_drop": 0, "rx_dup": 0, "rx_corrupt": 0, "rx_reorder": 0,
                      "rx_bad": 0, "rx_sig_reject": 0,
                      "tx": 0, "tx_drop": 0, "tx_dup": 0, "tx_corrupt": 0, "tx_reorder": 0}

        # ---- home
        self.home_lat, self.home_lon, self.home_alt = args.home
        self.cos_lat0 = math.cos(math.radians(self.home_lat))

        # ---- mission store
        self.mission: List[Dict[str, Any]] = []
        if self.is_ap:
            self.mission = [self._home_item()]
        self.uploads_completed = 0
        self.clears = 0
        if args.load_store and args.store and os.path.exists(args.store):
            self._load_store(args.store)
        self.store_dirty = False
        self.store_next_write = 0.0
        self.upload: Optional[Dict[str, Any]] = None
        self.last_upload_done: Optional[Tuple[int, float]] = None  # (count, wall)
        self.download_gcs: Optional[Tuple[int, int]] = None

        # ---- vehicle state
        self.armed = False
        self.mode_ap = 0  # STABILIZE
        self.px4_main, self.px4_sub = PX4_MAIN_AUTO, PX4_SUB_LOITER
        self.pos = (0.0, 0.0, 0.0)  # NED metres around home
        self.vel = (0.0, 0.0, 0.0)
        self.v_des = (0.0, 0.0, 0.0)
        self.heading = 0.0
        self.landed = True
        self.speed = args.default_speed
        self.behaviour = None  # generator, one step per tick
        self.behaviour_name = "idle"
        self.mission_state = mavlink.MISSION_STATE_NOT_STARTED
        self.mission_started = False
        self.mission_paused = False
        self.current_seq = 1 if self.is_ap else 0
        self.jump_counters: Dict[int, int] = {}
        self.last_nav_target: Optional[Tuple[float, float, float]] = None

        # ---- timing
        self.sim_time = 0.0
        self.log.sim_time = lambda: self.sim_time
        self.dt = args.tick
        self.next_hb_wall = self.t0
        self.intervals = {  # sim seconds; None = disabled
            mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 1.0 / args.telemetry_hz,
            mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 1.0 / args.telemetry_hz,
            mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
            mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
        }
        self.next_telem = {k: 0.0 for k in self.intervals}
        self.gcs_seen = False

        self.write_store()

    # ------------------------------------------------------------------ net
    def _open_socket(self, spec: str) -> None:
        try:
            kind, rest = spec.split(":", 1)
            host, port_s = rest.rsplit(":", 1)
            port = int(port_s)
        except ValueError:
            raise SystemExit("--listen must be udpin:HOST:PORT or udpout:HOST:PORT, got %r" % spec)
        host = host.strip("[]")
        infos = socket.getaddrinfo(host, port, 0, socket.SOCK_DGRAM)
        if not infos:
            raise SystemExit("cannot resolve %r" % host)
        family, _, _, _, addr = infos[0]
        sock = socket.socket(family, socket.SOCK_DGRAM)
        if kind == "udpin":
            sock.bind(addr)
        elif kind == "udpout":
            sock.bind(("::", 0) if family == socket.AF_INET6 else ("0.0.0.0", 0))
            self.peer = addr
            self.fixed_peer = True
        else:
            raise SystemExit("--listen kind must be udpin or udpout, got %r" % kind)
        sock.setblocking(False)
        self.sock = sock
        self.port = sock.getsockname()[1]

    def _allow_unsigned(self, mav, msgid: int) -> bool:
        self.stats["rx_sig_reject"] += 1
        self.log("signing: REJECTED incoming msgid=%d (unsigned or bad signature)" % msgid)
        return False

    # ------------------------------------------------------------------ send
    def send(self, msg, cls: str = "proto", quiet: bool = False) -> None:
        if self.signing:
            self.mav.signing.timestamp = max(self.mav.signing.timestamp, _now_signing_timestamp())
        self.mav.send(msg)
        data = self.sink.take()
        if cls == "proto" and not quiet:
            self.log("TX %s" % msg)
        self._emit(data, cls, msg.get_type())

    def _emit(self, data: bytes, cls: str, name: str) -> None:
        a = self.args
        r_drop, r_corrupt, r_pos, r_dup, r_reorder = self.fault_out[cls].draw()
        loud = cls == "proto"
        if r_drop < a.drop:
            self.stats["tx_drop"] += 1
            if loud:
                self.log("FAULT tx drop %s" % name)
            return
        if r_corrupt < a.corrupt:
            data = corrupt_datagram(data, r_pos)
            self.stats["tx_corrupt"] += 1
            if loud:
                self.log("FAULT tx corrupt %s" % name)
        copies = [data]
        if r_dup < a.duplicate:
            copies.append(data)
            self.stats["tx_dup"] += 1
            if loud:
                self.log("FAULT tx duplicate %s" % name)
        now = time.monotonic()
        for i, d in enumerate(copies):
            if i == 0 and r_reorder < a.reorder and self.held_out[cls] is None:
                self.held_out[cls] = (now + a.reorder_hold_ms / 1000.0, d)
                self.stats["tx_reorder"] += 1
                if loud:
                    self.log("FAULT tx hold back (reorder) %s" % name)
                continue
            self._queue_out(d, now)
            held = self.held_out[cls]
            if held is not None and i == len(copies) - 1:
                self.held_out[cls] = None
                self._queue_out(held[1], now)

    def _queue_out(self, data: bytes, now: float) -> None:
        due = now + self.args.delay_ms / 1000.0
        self.out_order += 1
        if self.args.delay_ms <= 0 and not self.out_queue:
            self._sendto(data)
        else:
            heapq.heappush(self.out_queue, (due, self.out_order, data))

    def _flush_out(self, now: float) -> None:
        for cls, held in self.held_out.items():
            if held is not None and held[0] <= now:
                self.held_out[cls] = None
                self._queue_out(held[1], now)
        while self.out_queue and self.out_queue[0][0] <= now:
            _, _, data = heapq.heappop(self.out_queue)
            self._sendto(data)

    def _sendto(self, data: bytes) -> None:
        if self.peer is None:
            return
        try:
            self.sock.sendto(data, self.peer)
            self.stats["tx"] += 1
        except OSError as e:
            self.log("sendto %s failed: %s" % (self.peer, e))

    # ------------------------------------------------------------------ receive
    def _recv_all(self) -> None:
        for _ in range(1000):
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as e:  # e.g. ICMP port unreachable reported on Linux
                self.log("recvfrom: %s" % e)
                return
            self._incoming_datagram(data, addr)

    def _incoming_datagram(self, data: bytes, addr) -> None:
        a = self.args
        self.stats["rx"] += 1
        msgid = peek_msgid(data)
        cls = "background" if (msgid is None or msgid in IN_BACKGROUND_IDS) else "proto"
        loud = cls == "proto"
        r_drop, r_corrupt, r_pos, r_dup, r_reorder = self.fault_in[cls].draw()
        if r_drop < a.drop:
            self.stats["rx_drop"] += 1
            if loud:
                self.log("FAULT rx drop msgid=%s" % msgid)
            return
        if r_corrupt < a.corrupt:
            data = corrupt_datagram(data, r_pos)
            self.stats["rx_corrupt"] += 1
            if loud:
                self.log("FAULT rx corrupt msgid=%s" % msgid)
        times = 1
        if r_dup < a.duplicate:
            times = 2
            self.stats["rx_dup"] += 1
            if loud:
                self.log("FAULT rx duplicate msgid=%s" % msgid)
        if r_reorder < a.reorder and self.held_in[cls] is None:
            self.held_in[cls] = (time.monotonic() + a.reorder_hold_ms / 1000.0, data, addr)
            self.stats["rx_reorder"] += 1
            if loud:
                self.log("FAULT rx hold back (reorder) msgid=%s" % msgid)
            times -= 1
        for _ in range(times):
            self._process_datagram(data, addr)
        held = self.held_in[cls]
        if held is not None and held[1] is not data:
            self.held_in[cls] = None
            self._process_datagram(held[1], held[2])

    def _release_held_in(self, now: float) -> None:
        for cls, held in self.held_in.items():
            if held is not None and held[0] <= now:
                self.held_in[cls] = None
                self._process_datagram(held[1], held[2])

    def _reset_parser(self) -> None:
        self.mav.buf = bytearray()
        self.mav.buf_index = 0
        self.mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        self.mav.have_prefix_error = False

    def _process_datagram(self, data: bytes, addr) -> None:
        self._reset_parser()
        msgs = []
        try:
            m = self.mav.parse_char(data)
            while m is not None:
                msgs.append(m)
                m = self.mav.parse_char(b"")
        except mavlink.MAVError as e:
            self.stats["rx_bad"] += 1
            self.log("RX bad datagram (%d bytes): %s" % (len(data), e))
            return
        finally:
            self._reset_parser()
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                reason = getattr(m, "reason", "?")
                if "signature" in str(reason).lower():
                    self.log("RX ignored (signing): %s" % reason)
                else:
                    self.stats["rx_bad"] += 1
                    self.log("RX discarded bad data (%d bytes): %s" % (len(data), reason))
                continue
            if self.signing and not m.get_signed():
                # defensive: decode() already rejects these via the callback
                self.log("RX ignored unsigned %s" % m.get_type())
                continue
            if not self.fixed_peer and self.peer != addr:
                self.log("peer is now %s" % (addr,))
                self.peer = addr
                self.next_hb_wall = time.monotonic()  # greet the new peer right away
            try:
                self.handle(m)
            except Exception as e:  # never die on a weird message
                import traceback
                self.log("ERROR handling %s: %s\n%s" % (m.get_type(), e, traceback.format_exc()))

    # ------------------------------------------------------------------ helpers
    def _for_us(self, m) -> bool:
        ts = getattr(m, "target_system", 0)
        tc = getattr(m, "target_component", 0)
        ok = ts in (0, self.args.sysid) and tc in (0, self.args.compid)
        if not ok:
            self.log("RX %s not for us (target %d/%d), ignored" % (m.get_type(), ts, tc))
        return ok

    def _home_item(self) -> Dict[str, Any]:
        return {
            "seq": 0, "frame": 0, "command": 16, "current": 0, "autocontinue": 1,
            "param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0,
            "x": int(round(self.home_lat * 1e7)), "y": int(round(self.home_lon * 1e7)),
            "z": float(self.home_alt), "mission_type": 0,
        }

    def mission_count(self) -> int:
        return len(self.mission)

    def mission_ack(self, src, result: int, mission_type: int = 0) -> None:
        self.send(self.mav.mission_ack_encode(src[0], src[1], result, mission_type))

    # ------------------------------------------------------------------ store
    def write_store_soon(self) -> None:
        """Per-item write during an ArduPilot upload: done at once unless writes are
        piling up (large missions), then at most every max(0.1 s, 5 x write time);
        every transfer end (complete, reject, abort, restart, cancel) flushes."""
        self.store_dirty = True
        if time.monotonic() >= self.store_next_write:
            self.write_store()

    def flush_store(self) -> None:
        if self.store_dirty:
            self.write_store()

    def write_store(self) -> None:
        path = self.args.store
        self.store_dirty = False
        if not path:
            return
        t_start = time.monotonic()
        items = []
        for it in self.mission:
            d = dict(it)
            for k in ("param1", "param2", "param3", "param4", "z"):
                d[k] = _fmt_float(d[k])
            items.append(d)
        doc = {
            "flavor": self.flavor,
            "count": len(self.mission),
            "items": items,
            "uploads_completed": self.uploads_completed,
            "clears": self.clears,
            "home": {"lat": self.home_lat, "lon": self.home_lon, "alt": self.home_alt},
        }
        d = os.path.dirname(os.path.abspath(path))
        fd, tmp = tempfile.mkstemp(prefix=".store-", suffix=".tmp", dir=d)
        try:
            with os.fdopen(fd, "w") as f:
                json.dump(doc, f, indent=1, allow_nan=False)
                f.write("\n")
            os.replace(tmp, path)
            took = time.monotonic() - t_start
            self.store_next_write = time.monotonic() + (0.0 if took < 0.002 else max(0.1, 5 * took))
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise

    def _load_store(self, path: str) -> None:
        try:
            with open(path) as f:
                doc = json.load(f)
            items = []
            for it in doc.get("items", []):
                d = dict(it)
                for k in ("param1", "param2", "param3", "param4", "z"):
                    d[k] = float("nan") if d.get(k) is None else float(d[k])
                items.append(d)
            if self.is_ap:
                items = [self._home_item()] + items[1:]
            self.mission = items
            self.uploads_completed = int(doc.get("uploads_completed", 0))
            self.log("loaded %d items from store %s" % (len(items), path))
        except (OSError, ValueError, KeyError, TypeError) as e:
            self.log("could not load store %s: %s" % (path, e))

    # ------------------------------------------------------------------ dispatch
    def handle(self, m) -> None:
        t = m.get_type()
        src = (m.get_srcSystem(), m.get_srcComponent())
        if t == "HEARTBEAT":
            if not self.gcs_seen:
                self.gcs_seen = True
                self.log("RX first HEARTBEAT from %d/%d: %s" % (src[0], src[1], m))
            return
        if t in ("SYSTEM_TIME", "REQUEST_DATA_STREAM", "TIMESYNC", "RADIO_STATUS", "PING"):
            return
        self.log("RX %s from %d/%d%s: %s" % (t, src[0], src[1],
                                            " signed(link %s)" % m.get_link_id() if m.get_signed() else "", m))
        h = getattr(self, "on_" + t, None)
        if h is None:
            return
        if not self._for_us(m):
            return
        h(m, src)

    # ------------------------------------------------------------------ mission: upload
    def on_MISSION_COUNT(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.log("upload of mission_type %d unsupported" % mt)
            self.mission_ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        if self.upload is not None:
            self.log("new MISSION_COUNT during upload: restarting transfer")
            self._end_upload()
        count = m.count
        if count > self.args.max_items:
            self.log("upload rejected: count %d > max-items %d" % (count, self.args.max_items))
            self.mission_ack(src, mavlink.MAV_MISSION_NO_SPACE)
            return
        if count == 0:
            self.log("upload of 0 items: mission cleared")
            self._set_mission([self._home_item()] if self.is_ap else [])
            self.uploads_completed += 1
            self.write_store()
            self.last_upload_done = (0, time.monotonic())
            self.mission_ack(src, mavlink.MAV_MISSION_ACCEPTED)
            return
        self.upload = {"count": count, "expected": 0, "gcs": src, "items": [],
                       "last_req": 0.0, "retries": 0}
        self.last_upload_done = None
        if self.is_ap:
            # ArduPilot truncates at MISSION_COUNT and then writes items in place.
            keep = max(1, min(len(self.mission), count))
            if keep < len(self.mission):
                self.mission = self.mission[:keep]
                self._mission_changed()
                self.write_store()
        self.log("upload started: %d items from %d/%d" % (count, src[0], src[1]))
        self._request_item()

    def _end_upload(self) -> None:
        self.upload = None
        self.flush_store()

    def _request_item(self, retry: bool = False) -> None:
        up = self.upload
        if up is None:
            return
        gcs = up["gcs"]
        seq = up["expected"]
        if self.args.legacy:
            msg = self.mav.mission_request_encode(gcs[0], gcs[1], seq, 0)
        else:
            msg = self.mav.mission_request_int_encode(gcs[0], gcs[1], seq, 0)
        if retry:
            self.log("upload: re-request %d (retry %d/%d)" % (seq, up["retries"], self.args.request_retries))
        self.send(msg)
        up["last_req"] = time.monotonic()

    def on_MISSION_ITEM_INT(self, m, src) -> None:
        item = {
            "seq": m.seq, "frame": m.frame, "command": m.command, "current": m.current,
            "autocontinue": m.autocontinue, "param1": m.param1, "param2": m.param2,
            "param3": m.param3, "param4": m.param4, "x": int(m.x), "y": int(m.y),
            "z": m.z, "mission_type": getattr(m, "mission_type", 0),
        }
        self._on_item(item, src, None)

    def on_MISSION_ITEM(self, m, src) -> None:
        err = None
        xy = []
        for v, code in ((m.x, mavlink.MAV_MISSION_INVALID_PARAM5_X), (m.y, mavlink.MAV_MISSION_INVALID_PARAM6_Y)):
            if not math.isfinite(v):
                if m.frame in GLOBAL_FRAMES and m.command in POSITION_COMMANDS and err is None:
                    err = code
                xy.append(0)
            elif m.frame in GLOBAL_FRAMES:
                xy.append(int(round(v * 1e7)))
            else:
                xy.append(int(round(v)))
        item = {
            "seq": m.seq, "frame": m.frame, "command": m.command, "current": m.current,
            "autocontinue": m.autocontinue, "param1": m.param1, "param2": m.param2,
            "param3": m.param3, "param4": m.param4, "x": xy[0], "y": xy[1],
            "z": m.z, "mission_type": getattr(m, "mission_type", 0),
        }
        self._on_item(item, src, err)

    def validate(self, it: Dict[str, Any]) -> Optional[int]:
        if it["frame"] not in SUPPORTED_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        cmd = it["command"]
        if cmd not in SUPPORTED_COMMANDS:
            return mavlink.MAV_MISSION_UNSUPPORTED
        if self.is_ap:
            nparams = 3 if cmd in NAN_PARAM4_OK else 4
            for i in range(nparams):
                if not math.isfinite(it["param%d" % (i + 1)]):
                    return mavlink.MAV_MISSION_INVALID_PARAM1 + i
            if cmd in NAV_COMMANDS and not math.isfinite(it["z"]):
                return mavlink.MAV_MISSION_INVALID_PARAM7
        if it["frame"] in GLOBAL_FRAMES and cmd in POSITION_COMMANDS:
            if abs(it["x"]) > 900000000:
                return mavlink.MAV_MISSION_INVALID_PARAM5_X
            if abs(it["y"]) > 1800000000:
                return mavlink.MAV_MISSION_INVALID_PARAM6_Y
        return None

    def _on_item(self, it: Dict[str, Any], src, pre_err: Optional[int]) -> None:
        mt = it["mission_type"]
        if mt != 0:
            self.log("item for mission_type %d unsupported" % mt)
            self.mission_ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        up = self.upload
        if up is None:
            done = self.last_upload_done
            if done is not None and done[0] > 0 and it["seq"] == done[0] - 1 \
                    and time.monotonic() - done[1] < 10.0:
                self.log("last item %d received again after completion: re-sending ACCEPTED" % it["seq"])
                self.mission_ack(src, mavlink.MAV_MISSION_ACCEPTED)
            else:
                self.log("item %d received with no upload in progress: ignored" % it["seq"])
            return
        seq = it["seq"]
        exp = up["expected"]
        if seq < exp:
            self.log("upload: duplicate item %d (expecting %d) ignored" % (seq, exp))
            return
        if seq > exp:
            if self.is_ap:
                self.log("upload: item %d out of sequence (expecting %d): INVALID_SEQUENCE, re-request" % (seq, exp))
                self.mission_ack(src, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            else:
                self.log("upload: item %d out of sequence (expecting %d): ignored, re-request" % (seq, exp))
            self._request_item()
            return
        err = pre_err if pre_err is not None else self.validate(it)
        if err is not None:
            name = mavlink.enums["MAV_MISSION_RESULT"][err].name
            self.log("upload: item %d rejected: %s (cmd %d frame %d); transfer ended" % (
                seq, name, it["command"], it["frame"]))
            self._end_upload()
            self.mission_ack(src, err)
            return
        up["retries"] = 0
        if self.is_ap:
            if seq == 0:
                pass  # accepted but the vehicle keeps its own home as item 0
            elif seq < len(self.mission):
                self.mission[seq] = it
            else:
                self.mission.append(it)
            self._mission_changed()
            self.write_store_soon()
        else:
            up["items"].append(it)
        up["expected"] = exp + 1
        if up["expected"] >= up["count"]:
            if not self.is_ap:
                self._set_mission(up["items"])
            self.uploads_completed += 1
            self.write_store()
            self._end_upload()
            self.last_upload_done = (up["count"], time.monotonic())
            self.log("upload complete: %d items (uploads_completed=%d)" % (up["count"], self.uploads_completed))
            self.mission_ack(src, mavlink.MAV_MISSION_ACCEPTED)
        else:
            self._request_item()

    def _upload_timer(self, now: float) -> None:
        up = self.upload
        if up is None or now - up["last_req"] < self.args.request_timeout:
            return
        if up["retries"] >= self.args.request_retries:
            self.log("upload: no answer for item %d after %d retries: transfer aborted" % (
                up["expected"], up["retries"]))
            self._end_upload()
            self.mission_ack(up["gcs"], mavlink.MAV_MISSION_OPERATION_CANCELLED)
            return
        up["retries"] += 1
        self._request_item(retry=True)

    # ------------------------------------------------------------------ mission: download / clear
    def on_MISSION_REQUEST_LIST(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.mission_ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        if self.upload is not None:
            self.log("download requested during upload: upload cancelled")
            self._end_upload()
        self.download_gcs = src
        self.log("download: sending count %d" % self.mission_count())
        self.send(self.mav.mission_count_encode(src[0], src[1], self.mission_count(), 0))

    def _send_item(self, seq: int, src, as_int: bool) -> None:
        mt = 0
        if seq >= len(self.mission):
            self.log("download: item %d requested but count is %d" % (seq, len(self.mission)))
            self.mission_ack(src, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        it = self.mission[seq]
        if as_int:
            msg = self.mav.mission_item_int_encode(
                src[0], src[1], seq, it["frame"], it["command"], it["current"], it["autocontinue"],
                it["param1"], it["param2"], it["param3"], it["param4"], it["x"], it["y"], it["z"], mt)
        else:
            if it["frame"] in GLOBAL_FRAMES:
                x, y = it["x"] / 1e7, it["y"] / 1e7
            else:
                x, y = float(it["x"]), float(it["y"])
            msg = self.mav.mission_item_encode(
                src[0], src[1], seq, it["frame"], it["command"], it["current"], it["autocontinue"],
                it["param1"], it["param2"], it["param3"], it["param4"], x, y, it["z"], mt)
        self.send(msg)

    def on_MISSION_REQUEST_INT(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.mission_ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        self._send_item(m.seq, src, True)

    def on_MISSION_REQUEST(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.mission_ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        self._send_item(m.seq, src, False)

    def on_MISSION_ACK(self, m, src) -> None:
        if self.download_gcs is not None:
            self.log("download finished, GCS ack type %d" % m.type)
            self.download_gcs = None

    def on_MISSION_CLEAR_ALL(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt not in (0, mavlink.MAV_MISSION_TYPE_ALL):
            self.mission_ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        if self.upload is not None:
            self.log("clear during upload: upload cancelled")
            self._end_upload()
        self._set_mission([self._home_item()] if self.is_ap else [])
        self.clears += 1
        self.write_store()
        self.log("mission cleared")
        self.mission_ack(src, mavlink.MAV_MISSION_ACCEPTED, mt)

    def on_MISSION_SET_CURRENT(self, m, src) -> None:
        self._set_current_cmd(m.seq)

    def _set_mission(self, items: List[Dict[str, Any]]) -> None:
        self.mission = items
        self._mission_changed()

    def _mission_changed(self) -> None:
        if self.mission_started and self.current_seq >= len(self.mission):
            self.log("mission changed under a running mission: current item gone, holding")
            self._finish_mission(complete=False)
        if not self.mission_started:
            self.current_seq = 1 if self.is_ap else 0
            self.mission_state = (mavlink.MISSION_STATE_NOT_STARTED if self._first_item() < len(self.mission)
                                  else mavlink.MISSION_STATE_NO_MISSION)

    def _first_item(self) -> int:
        return 1 if self.is_ap else 0

    # ------------------------------------------------------------------ commands
    def on_COMMAND_LONG(self, m, src) -> None:
        p = (m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7)
        res = self.command(m.command, p, src)
        self.send(self.mav.command_ack_encode(m.command, res, 0, 0, src[0], src[1]))

    def on_COMMAND_INT(self, m, src) -> None:
        p = (m.param1, m.param2, m.param3, m.param4, m.x / 1e7, m.y / 1e7, m.z)
        res = self.command(m.command, p, src)
        self.send(self.mav.command_ack_encode(m.command, res, 0, 0, src[0], src[1]))

    def on_SET_MODE(self, m, src) -> None:
        if self.is_ap:
            res = self._set_mode_ap(int(m.custom_mode))
        else:
            main, sub = px4_split_mode(int(m.custom_mode))
            res = self._set_mode_px4(main, sub)
        # ArduPilot answers SET_MODE with a COMMAND_ACK whose command is the message id 11
        self.send(self.mav.command_ack_encode(MSGID_SET_MODE, res, 0, 0, src[0], src[1]))

    def command(self, cmd: int, p, src) -> int:
        R = mavlink
        if cmd == R.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] >= 0.5:
                if not self.armed:
                    self.armed = True
                    self.behaviour = None
                    self.behaviour_name = "idle"
                    self.log("ARMED")
                    self._send_heartbeat()
                return R.MAV_RESULT_ACCEPTED
            if self.armed and not self.landed and int(round(p[1])) != 21196:
                self.log("disarm refused: in the air")
                return R.MAV_RESULT_DENIED
            self._disarm("by command")
            return R.MAV_RESULT_ACCEPTED
        if cmd == R.MAV_CMD_DO_SET_MODE:
            if self.is_ap:
                return self._set_mode_ap(int(round(p[1])))
            return self._set_mode_px4(int(round(p[1])), int(round(p[2])))
        if cmd == R.MAV_CMD_MISSION_START:
            return self._mission_start(int(p[0]) if math.isfinite(p[0]) else 0)
        if cmd == R.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            if not self.armed:
                return R.MAV_RESULT_DENIED
            return self._set_mode_ap(AP_MODE_RTL) if self.is_ap else self._set_mode_px4(PX4_MAIN_AUTO, PX4_SUB_RTL)
        if cmd == R.MAV_CMD_NAV_LAND:
            if not self.armed:
                return R.MAV_RESULT_DENIED
            return self._set_mode_ap(AP_MODE_LAND) if self.is_ap else self._set_mode_px4(PX4_MAIN_AUTO, PX4_SUB_LAND)
        if cmd == R.MAV_CMD_NAV_TAKEOFF:
            if not self.armed:
                return R.MAV_RESULT_DENIED
            alt = p[6] if math.isfinite(p[6]) and p[6] > 0 else 2.5
            if self.is_ap:
                self.mode_ap = AP_MODE_GUIDED
            else:
                self.px4_main, self.px4_sub = PX4_MAIN_AUTO, PX4_SUB_TAKEOFF
            self._stop_mission()
            self._set_behaviour("takeoff", self._beh_takeoff_then_hold(alt))
            return R.MAV_RESULT_ACCEPTED
        if cmd == R.MAV_CMD_DO_SET_MISSION_CURRENT:
            return self._set_current_cmd(int(p[0]))
        if cmd == R.MAV_CMD_SET_MESSAGE_INTERVAL:
            mid = int(p[0])
            if mid not in self.intervals:
                return R.MAV_RESULT_DENIED
            us = p[1]
            if us < 0:
                self.intervals[mid] = None
            elif us == 0:
                self.intervals[mid] = (1.0 / self.args.telemetry_hz) if mid in (32, 33) else 1.0
            else:
                self.intervals[mid] = max(us / 1e6, self.dt)
            self.next_telem[mid] = self.sim_time
            return R.MAV_RESULT_ACCEPTED
        if cmd == R.MAV_CMD_REQUEST_MESSAGE:
            return R.MAV_RESULT_ACCEPTED if self._send_requested(int(p[0])) else R.MAV_RESULT_DENIED
        if cmd == R.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._send_requested(R.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            return R.MAV_RESULT_ACCEPTED
        if cmd == R.MAV_CMD_GET_HOME_POSITION:
            self._send_requested(R.MAVLINK_MSG_ID_HOME_POSITION)
            return R.MAV_RESULT_ACCEPTED
        self.log("command %d unsupported" % cmd)
        return R.MAV_RESULT_UNSUPPORTED

    def _send_requested(self, mid: int) -> bool:
        R = mavlink
        if mid == R.MAVLINK_MSG_ID_HEARTBEAT:
            self._send_heartbeat()
        elif mid == R.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (R.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | R.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                    | R.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | R.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
            ver = ((4 << 24) | (5 << 16) | (0 << 8) | 255) if self.is_ap else ((1 << 24) | (15 << 16) | (0 << 8) | 255)
            self.send(self.mav.autopilot_version_encode(caps, ver, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8,
                                                        0, 0, 0x46414B45))
        elif mid == R.MAVLINK_MSG_ID_HOME_POSITION:
            self.send(self.mav.home_position_encode(
                int(round(self.home_lat * 1e7)), int(round(self.home_lon * 1e7)),
                int(round(self.home_alt * 1000)), 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
                int(self.sim_time * 1e6)))
        elif mid == R.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            self._send_global_position("proto")
        elif mid == R.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            self._send_local_position("proto")
        elif mid == R.MAVLINK_MSG_ID_MISSION_CURRENT:
            self._send_mission_current("proto")
        elif mid == R.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            self._send_ext_sys_state("proto")
        else:
            return False
        return True

    # ---- modes
    def _mode_name(self) -> str:
        if self.is_ap:
            return AP_MODES.get(self.mode_ap, str(self.mode_ap))
        main = PX4_MAIN.get(self.px4_main, str(self.px4_main))
        if self.px4_main == PX4_MAIN_AUTO:
            return "%s.%s" % (main, PX4_AUTO_SUB.get(self.px4_sub, str(self.px4_sub)))
        return main

    def _in_auto_mission_mode(self) -> bool:
        if self.is_ap:
            return self.mode_ap == AP_MODE_AUTO
        return self.px4_main == PX4_MAIN_AUTO and self.px4_sub == PX4_SUB_MISSION

    def _set_mode_ap(self, mode: int) -> int:
        if mode not in AP_MODES:
            self.log("mode %d unknown: denied" % mode)
            return mavlink.MAV_RESULT_DENIED
        old = self.mode_ap
        self.mode_ap = mode
        if old != mode:
            self.log("mode %s -> %s" % (AP_MODES.get(old), AP_MODES[mode]))
        self._apply_mode()
        return mavlink.MAV_RESULT_ACCEPTED

    def _set_mode_px4(self, main: int, sub: int) -> int:
        if main not in PX4_MAIN or (main == PX4_MAIN_AUTO and sub not in PX4_AUTO_SUB):
            self.log("PX4 mode %d/%d unknown: denied" % (main, sub))
            return mavlink.MAV_RESULT_DENIED
        if main != PX4_MAIN_AUTO:
            sub = 0
        old = self._mode_name()
        self.px4_main, self.px4_sub = main, sub
        if old != self._mode_name():
            self.log("mode %s -> %s" % (old, self._mode_name()))
        self._apply_mode()
        return mavlink.MAV_RESULT_ACCEPTED

    def _apply_mode(self) -> None:
        """React to the mode that was just set."""
        self._send_heartbeat()
        if self.is_ap:
            kind = {AP_MODE_AUTO: "mission", AP_MODE_RTL: "rtl", AP_MODE_LAND: "land",
                    21: "rtl"}.get(self.mode_ap, "hold")
        elif self.px4_main == PX4_MAIN_AUTO:
            kind = {PX4_SUB_MISSION: "mission", PX4_SUB_RTL: "rtl", PX4_SUB_LAND: "land",
                    PX4_SUB_TAKEOFF: "takeoff"}.get(self.px4_sub, "hold")
        else:
            kind = "hold"
        if not self.armed:
            return
        if kind == "mission":
            if self.mission_started and self.mission_paused and not self.landed:
                self.log("resuming mission at item %d" % self.current_seq)
                self.mission_paused = False
                self.mission_state = mavlink.MISSION_STATE_ACTIVE
                self._set_behaviour("mission", self._beh_mission(self.current_seq))
            return
        if kind == "takeoff":
            if self.behaviour_name != "takeoff":
                self._pause_mission()
                self._set_behaviour("takeoff", self._beh_takeoff_then_hold(2.5))
            return
        if self.landed and kind in ("hold", "rtl", "land"):
            self._pause_mission()
            self._set_behaviour("idle", None)
            return
        self._pause_mission()
        if kind == "rtl":
            self._set_behaviour("rtl", self._beh_rtl())
        elif kind == "land":
            self._set_behaviour("land", self._beh_land(None))
        else:
            self._set_behaviour("hold", self._beh_hold(self.pos))

    def _set_behaviour(self, name: str, gen) -> None:
        if name != self.behaviour_name:
            self.log("behaviour %s -> %s" % (self.behaviour_name, name))
        self.behaviour_name = name
        self.behaviour = gen

    # ---- mission execution control
    def _mission_start(self, first: int) -> int:
        R = mavlink
        if not self.armed:
            self.log("MISSION_START denied: not armed")
            return R.MAV_RESULT_DENIED
        if self.is_ap and self.mode_ap != AP_MODE_AUTO:
            self.log("MISSION_START denied: mode %s is not AUTO" % self._mode_name())
            return R.MAV_RESULT_DENIED
        start = first if first > 0 else self._first_item()
        if start < self._first_item():
            start = self._first_item()
        if start >= len(self.mission):
            self.log("MISSION_START denied: no mission items (count %d)" % len(self.mission))
            return R.MAV_RESULT_DENIED
        if not self.is_ap:
            old = self._mode_name()
            self.px4_main, self.px4_sub = PX4_MAIN_AUTO, PX4_SUB_MISSION
            if old != self._mode_name():
                self.log("mode %s -> %s" % (old, self._mode_name()))
        self.jump_counters = {}
        self.last_nav_target = None
        self.speed = self.args.default_speed
        self.mission_started = True
        self.mission_paused = False
        self.mission_state = R.MISSION_STATE_ACTIVE
        self.log("mission started at item %d of %d" % (start, len(self.mission)))
        self._set_behaviour("mission", self._beh_mission(start))
        self._send_heartbeat()
        return R.MAV_RESULT_ACCEPTED

    def _set_current_cmd(self, seq: int) -> int:
        if seq < 0 or seq >= len(self.mission):
            return mavlink.MAV_RESULT_DENIED
        self._set_current(seq)
        if self.mission_started and not self.mission_paused and self.behaviour_name == "mission":
            self._set_behaviour("mission", self._beh_mission(seq))
        return mavlink.MAV_RESULT_ACCEPTED

    def _set_current(self, seq: int) -> None:
        if seq != self.current_seq:
            self.current_seq = seq
            self._send_mission_current("telemetry")

    def _pause_mission(self) -> None:
        if self.mission_started and self.behaviour_name == "mission":
            self.mission_paused = True
            self.mission_state = mavlink.MISSION_STATE_PAUSED
            self.log("mission paused at item %d" % self.current_seq)

    def _stop_mission(self) -> None:
        if self.mission_started:
            self.mission_started = False
            self.mission_paused = False
            self.mission_state = mavlink.MISSION_STATE_NOT_STARTED

    def _finish_mission(self, complete: bool = True) -> None:
        self.mission_started = False
        self.mission_paused = False
        self.mission_state = mavlink.MISSION_STATE_COMPLETE if complete else mavlink.MISSION_STATE_NOT_STARTED
        if complete:
            self.log("mission complete")
            self.send(self.mav.statustext_encode(mavlink.MAV_SEVERITY_INFO, b"Mission complete"), "telemetry")
        self._send_mission_current("telemetry")
        if self.landed or not self.armed:
            self._set_behaviour("idle", None)
        else:
            tgt = self.last_nav_target if self.last_nav_target is not None else self.pos
            self._set_behaviour("hold", self._beh_hold(tgt))

    def _disarm(self, why: str) -> None:
        if self.armed:
            self.armed = False
            self.log("DISARMED (%s)" % why)
            self._send_heartbeat()
        self.behaviour = None
        self.behaviour_name = "idle"

    # ------------------------------------------------------------------ geometry
    def item_target(self, it: Dict[str, Any]) -> Tuple[float, float, float]:
        """NED target (metres around home) of a nav item; lat=lon=0 means here."""
        if it["frame"] in GLOBAL_FRAMES:
            if it["x"] == 0 and it["y"] == 0:
                n, e = self.pos[0], self.pos[1]
            else:
                n, e = self.ll_to_ne(it["x"] / 1e7, it["y"] / 1e7)
        else:
            n, e = self.pos[0], self.pos[1]
        z = it["z"] if math.isfinite(it["z"]) else -self.pos[2]
        alt = z - self.home_alt if it["frame"] in (0, 5) else z
        return (n, e, -alt)

    def ll_to_ne(self, lat: float, lon: float) -> Tuple[float, float]:
        n = math.radians(lat - self.home_lat) * EARTH_RADIUS
        e = math.radians(lon - self.home_lon) * EARTH_RADIUS * self.cos_lat0
        return n, e

    def ne_to_ll(self, n: float, e: float) -> Tuple[float, float]:
        lat = self.home_lat + math.degrees(n / EARTH_RADIUS)
        lon = self.home_lon + math.degrees(e / (EARTH_RADIUS * self.cos_lat0))
        return lat, lon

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
    def _beh_hold(self, tgt):
        tgt = tuple(tgt)
        while True:
            self.guide(tgt, stop=True)
            yield

    def _beh_takeoff(self, alt: float):
        ne = (self.pos[0], self.pos[1])
        if -self.pos[2] >= alt - 0.2:
            return
        self.landed = False
        while self.guide_vertical(alt, self.args.climb_rate, ne) > 0.2:
            yield

    def _beh_takeoff_then_hold(self, alt: float):
        yield from self._beh_takeoff(alt)
        self.log("takeoff to %.1f m complete" % alt)
        yield from self._beh_hold(self.pos)

    def _beh_goto(self, tgt, radius: float, stop: bool, corner: Optional[float]):
        """Fly toward tgt until within radius; a stop point must also be (nearly) at rest."""
        while True:
            dist = self.guide(tgt, stop=stop, corner_speed=corner)
            if dist <= radius and (not stop or v_norm(self.vel) <= 0.5):
                return
            yield

    def _beh_land(self, ne):
        if ne is not None:
            tgt = (ne[0], ne[1], self.pos[2])
            if h_norm(v_sub(tgt, self.pos)) > self.args.accept_radius:
                yield from self._beh_goto(tgt, self.args.accept_radius, True, None)
        hold = (self.pos[0], self.pos[1]) if ne is None else ne
        while not (self.pos[2] >= -0.01 and abs(self.vel[2]) < 0.05):
            self.guide_vertical(-10.0, self.args.land_speed, hold)
            vz = min(self.v_des[2], self.args.land_speed)
            self.v_des = (self.v_des[0], self.v_des[1], vz)
            yield
        self.landed = True
        self.log("landed")
        self._disarm("landed")

    def _beh_rtl(self):
        a = self.args
        alt = -self.pos[2]
        if alt < a.rtl_alt:
            here = (self.pos[0], self.pos[1])
            while self.guide_vertical(a.rtl_alt, a.climb_rate, here) > 0.2:
                yield
            alt = a.rtl_alt
        tgt = (0.0, 0.0, -alt)
        yield from self._beh_goto(tgt, a.accept_radius, True, None)
        yield from self._beh_land((0.0, 0.0))

    def _next_nav(self, i: int) -> Optional[Dict[str, Any]]:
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
            if c == mavlink.MAV_CMD_DO_JUMP:
                left = counters.get(j, int(it["param2"]) if math.isfinite(it["param2"]) else 0)
                if left != 0:
                    counters[j] = left - 1 if left > 0 else left
                    j = int(it["param1"]) if math.isfinite(it["param1"]) else j + 1
                    continue
            j += 1
        return None

    def _leg_after(self, i: int, nxt: Dict[str, Any]) -> Tuple[float, bool]:
        """The commanded speed of the leg from item i to the nav item nxt (a
        DO_CHANGE_SPEED between them applies) and whether nxt is a stop point
        (a hover, a hold, the last nav item, or followed by an item at its own
        position)."""
        j = int(nxt["seq"]) if isinstance(nxt.get("seq"), int) else i + 1
        speed = self.speed
        for k in range(i + 1, min(j, len(self.mission))):
            it = self.mission[k]
            if it["command"] == mavlink.MAV_CMD_DO_CHANGE_SPEED and math.isfinite(it["param2"]) \
                    and it["param2"] > 0:
                speed = float(it["param2"])
        hold = nxt["param1"] if math.isfinite(nxt["param1"]) and nxt["param1"] > 0 else 0.0
        after = self._next_nav(j) if j < len(self.mission) else None
        stop = nxt["command"] == mavlink.MAV_CMD_NAV_LOITER_TIME or hold > 0 or after is None \
            or after["command"] in (mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF)
        if not stop and after["command"] in (16, 19):
            stop = v_norm(v_sub(self.item_target(after), self.item_target(nxt))) <= 1e-3
        return speed, stop

    def _reached(self, seq: int) -> None:
        self.send(self.mav.mission_item_reached_encode(seq), "telemetry")
        self.log("reached item %d" % seq)

    def _beh_mission(self, start: int):
        a = self.args
        i = start
        while True:
            if i >= len(self.mission):
                self._finish_mission(True)
                return
            it = self.mission[i]
            self._set_current(i)
            cmd = it["command"]
            if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
                if math.isfinite(it["param2"]) and it["param2"] > 0:
                    self.speed = float(it["param2"])
                    self.log("speed set to %.2f m/s" % self.speed)
                self._reached(i)
                i += 1
                continue
            if cmd == mavlink.MAV_CMD_DO_JUMP:
                tgt = int(it["param1"]) if math.isfinite(it["param1"]) else -1
                rep = int(it["param2"]) if math.isfinite(it["param2"]) else 0
                left = self.jump_counters.get(i, rep)
                self._reached(i)
                if left != 0 and 0 <= tgt < len(self.mission):
                    if left > 0:
                        self.jump_counters[i] = left - 1
                    self.log("DO_JUMP to %d (%s left)" % (tgt, "inf" if left < 0 else left - 1))
                    i = tgt
                else:
                    i += 1
                continue
            # ---- nav commands
            radius = a.accept_radius
            if cmd == mavlink.MAV_CMD_NAV_TAKEOFF:
                tgt = self.item_target(it)
                yield from self._beh_takeoff(-tgt[2])
                self.last_nav_target = self.pos
            elif cmd in (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TIME):
                tgt = self.item_target(it)
                if cmd == mavlink.MAV_CMD_NAV_WAYPOINT:
                    hold = it["param1"] if math.isfinite(it["param1"]) and it["param1"] > 0 else 0.0
                    if math.isfinite(it["param2"]) and it["param2"] > 0:
                        radius = float(it["param2"])
                else:
                    hold = it["param1"] if math.isfinite(it["param1"]) and it["param1"] > 0 else 0.0
                nxt = self._next_nav(i)
                stop = cmd == mavlink.MAV_CMD_NAV_LOITER_TIME or hold > 0 or nxt is None \
                    or nxt["command"] in (mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF)
                corner = None
                if not stop and nxt is not None and nxt["command"] in (16, 19):
                    nt = self.item_target(nxt)
                    leg1 = v_sub(tgt, self.pos)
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
                        corner = self.speed * max(0.2, min(1.0, cosang))
                    if not stop:
                        # look one leg ahead, as a copter's waypoint planner does:
                        # arrive no faster than the next leg's commanded speed,
                        # and slow enough to brake for a stop at its end
                        nxt_speed, nxt_stop = self._leg_after(i, nxt)
                        lim = nxt_speed
                        if nxt_stop:
                            lim = min(lim, math.sqrt(2.0 * a.brake_fraction * a.a_max * n2))
                        corner = lim if corner is None else min(corner, lim)
                if self.landed:
                    self.landed = False
                self.last_nav_target = tgt
                yield from self._beh_goto(tgt, radius, stop, corner)
                if hold > 0:
                    self.log("item %d: holding %.1f s" % (i, hold))
                    t_end = self.sim_time + hold
                    while self.sim_time < t_end:
                        self.guide(tgt, stop=True)
                        yield
            elif cmd == mavlink.MAV_CMD_NAV_LAND:
                if it["frame"] in GLOBAL_FRAMES and not (it["x"] == 0 and it["y"] == 0):
                    ne = self.ll_to_ne(it["x"] / 1e7, it["y"] / 1e7)
                else:
                    ne = None
                yield from self._beh_land(ne)
                self._reached(i)
                self._finish_mission(True)
                return
            elif cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                yield from self._beh_rtl()
                self._reached(i)
                self._finish_mission(True)
                return
            self._reached(i)
            i += 1

    # ------------------------------------------------------------------ simulation
    def step(self) -> None:
        a = self.args
        dt = self.dt
        if self.armed and self.behaviour is not None:
            gen = self.behaviour
            try:
                next(gen)
            except StopIteration:
                if self.behaviour is gen:
                    # the behaviour ended without handing over to another one
                    if self.armed and not self.landed:
                        self._set_behaviour("hold", self._beh_hold(self.pos))
                    else:
                        self._set_behaviour("idle", None)
        elif self.armed:
            self.v_des = (0.0, 0.0, 0.0) if self.landed else self.v_des
            if not self.landed and self.behaviour is None:
                self._set_behaviour("hold", self._beh_hold(self.pos))
        else:
            # disarmed: on the ground nothing moves; in the air it falls (forced disarm)
            self.v_des = (0.0, 0.0, 0.0) if self.landed else (0.0, 0.0, 10.0)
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
        self._telemetry()

    def _telemetry(self) -> None:
        for mid, iv in self.intervals.items():
            if iv is None:
                continue
            if self.sim_time + 1e-9 >= self.next_telem[mid]:
                self.next_telem[mid] = max(self.next_telem[mid] + iv, self.sim_time + iv * 0.5)
                if mid == mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
                    self._send_global_position("telemetry")
                elif mid == mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
                    self._send_local_position("telemetry")
                elif mid == mavlink.MAVLINK_MSG_ID_MISSION_CURRENT:
                    self._send_mission_current("telemetry")
                elif mid == mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
                    self._send_ext_sys_state("telemetry")

    def _tboot(self) -> int:
        return int(self.sim_time * 1000) & 0xFFFFFFFF

    def _send_global_position(self, cls: str) -> None:
        lat, lon = self.ne_to_ll(self.pos[0], self.pos[1])
        alt_rel = -self.pos[2]

        def cms(v):
            return max(-32768, min(32767, int(round(v * 100))))
        hdg = int(round(self.heading * 100)) % 36000
        self.send(self.mav.global_position_int_encode(
            self._tboot(), int(round(lat * 1e7)), int(round(lon * 1e7)),
            int(round((self.home_alt + alt_rel) * 1000)), int(round(alt_rel * 1000)),
            cms(self.vel[0]), cms(self.vel[1]), cms(self.vel[2]), hdg), cls)

    def _send_local_position(self, cls: str) -> None:
        self.send(self.mav.local_position_ned_encode(
            self._tboot(), self.pos[0], self.pos[1], self.pos[2],
            self.vel[0], self.vel[1], self.vel[2]), cls)

    def _send_mission_current(self, cls: str) -> None:
        n = len(self.mission)
        if self.is_ap:
            total = n - 1 if n > 1 else UINT16_MAX
        else:
            total = n if n > 0 else UINT16_MAX
        state = self.mission_state
        if total == UINT16_MAX:
            state = mavlink.MISSION_STATE_NO_MISSION
        mode = 1 if (self._in_auto_mission_mode() and self.mission_started) else 0
        self.send(self.mav.mission_current_encode(self.current_seq, total, state, mode), cls)

    def _send_ext_sys_state(self, cls: str) -> None:
        R = mavlink
        if self.landed:
            ls = R.MAV_LANDED_STATE_ON_GROUND
        elif self.behaviour_name == "land" or (self.vel[2] > 0.3 and -self.pos[2] < 3.0):
            ls = R.MAV_LANDED_STATE_LANDING
        elif self.vel[2] < -0.3 and -self.pos[2] < 3.0:
            ls = R.MAV_LANDED_STATE_TAKEOFF
        else:
            ls = R.MAV_LANDED_STATE_IN_AIR
        self.send(self.mav.extended_sys_state_encode(R.MAV_VTOL_STATE_UNDEFINED, ls), cls)

    def _send_heartbeat(self) -> None:
        R = mavlink
        base = R.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | R.MAV_MODE_FLAG_STABILIZE_ENABLED
        if self.armed:
            base |= R.MAV_MODE_FLAG_SAFETY_ARMED
        if self.is_ap:
            custom = self.mode_ap
            if self.mode_ap in (AP_MODE_AUTO, AP_MODE_RTL, AP_MODE_LAND, 21):
                base |= R.MAV_MODE_FLAG_AUTO_ENABLED | R.MAV_MODE_FLAG_GUIDED_ENABLED
            elif self.mode_ap == AP_MODE_GUIDED:
                base |= R.MAV_MODE_FLAG_GUIDED_ENABLED
            autopilot = R.MAV_AUTOPILOT_ARDUPILOTMEGA
        else:
            custom = px4_custom_mode(self.px4_main, self.px4_sub)
            if self.px4_main == PX4_MAIN_AUTO:
                base |= R.MAV_MODE_FLAG_AUTO_ENABLED | R.MAV_MODE_FLAG_GUIDED_ENABLED
            autopilot = R.MAV_AUTOPILOT_PX4
        status = R.MAV_STATE_ACTIVE if self.armed else R.MAV_STATE_STANDBY
        self.send(self.mav.heartbeat_encode(R.MAV_TYPE_QUADROTOR, autopilot, base, custom, status, 3),
                  "telemetry")

    # ------------------------------------------------------------------ main loop
    def run(self) -> int:
        a = self.args
        deadline = self.t0 + a.exit_after
        self.log("fake autopilot: flavor=%s sysid=%d compid=%d port=%d legacy=%s signing=%s speedup=%g "
                 "faults(drop=%g dup=%g reorder=%g delay_ms=%g corrupt=%g seed=%d) home=%s"
                 % (self.flavor, a.sysid, a.compid, self.port, a.legacy, self.signing, a.speedup,
                    a.drop, a.duplicate, a.reorder, a.delay_ms, a.corrupt, a.seed, a.home))
        wall_sim0 = time.monotonic()
        while self.running:
            now = time.monotonic()
            if now >= deadline:
                self.log("--exit-after %.1f s reached: exiting" % a.exit_after)
                break
            # heartbeats (wall clock, 1 Hz)
            if now >= self.next_hb_wall:
                self._send_heartbeat()
                self.next_hb_wall = max(self.next_hb_wall + 1.0, now + 0.5)
            # simulation ticks
            target = (now - wall_sim0) * a.speedup
            steps = 0
            while self.sim_time + self.dt <= target and steps < 5000:
                self.step()
                steps += 1
            if steps >= 5000:  # too slow to keep up: let simulated time slip
                wall_sim0 = now - self.sim_time / a.speedup
            self._upload_timer(now)
            self._release_held_in(now)
            self._flush_out(now)
            # wait
            now = time.monotonic()
            wake = min(self.next_hb_wall, deadline,
                       wall_sim0 + (self.sim_time + self.dt) / a.speedup)
            if self.upload is not None:
                wake = min(wake, self.upload["last_req"] + a.request_timeout)
            if self.out_queue:
                wake = min(wake, self.out_queue[0][0])
            for held in list(self.held_out.values()) + list(self.held_in.values()):
                if held is not None:
                    wake = min(wake, held[0])
            timeout = min(max(wake - now, 0.0), 0.05)
            timeout = max(timeout, 0.004) if timeout > 0 else 0.0
            try:
                r, _, _ = select.select([self.sock], [], [], timeout)
            except (InterruptedError, OSError):
                r = []
            if r:
                self._recv_all()
        self.flush_store()
        self.log("exit: stats %s" % json.dumps(self.stats, sort_keys=True))
        try:
            self.sock.close()
        except OSError:
            pass
        return 0


# --------------------------------------------------------------------------
# command line

def _prob(s: str) -> float:
    v = float(s)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError("probability must be in [0, 1]")
    return v


def _home(s: str) -> Tuple[float, float, float]:
    try:
        lat, lon, alt = (float(x) for x in s.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError("--home must be LAT,LON,ALT")
    return lat, lon, alt


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--listen", required=True,
                   help="udpin:HOST:PORT (bind, reply to last sender; port 0 = any free port) "
                        "or udpout:HOST:PORT (send to a GCS that binds)")
    p.add_argument("--flavor", choices=[FLAVOR_ARDUPILOT, FLAVOR_PX4], default=FLAVOR_ARDUPILOT)
    p.add_argument("--legacy", action="store_true",
                   help="request upload items with MISSION_REQUEST instead of MISSION_REQUEST_INT")
    p.add_argument("--max-items", type=int, default=10000)
    p.add_argument("--drop", type=_prob, default=0.0, help="drop probability per datagram and direction")
    p.add_argument("--duplicate", type=_prob, default=0.0)
    p.add_argument("--reorder", type=_prob, default=0.0)
    p.add_argument("--reorder-hold-ms", type=float, default=300.0,
                   help="a held-back datagram is released after the next one, or after this long")
    p.add_argument("--delay-ms", type=float, default=0.0, help="delay of outgoing datagrams")
    p.add_argument("--corrupt", type=_prob, default=0.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--require-signing", metavar="KEYFILE", default=None,
                   help="file with the raw 32-byte secret key")
    p.add_argument("--signing-link-id", type=int, default=0, help="link id in our outgoing signatures")
    p.add_argument("--store", metavar="FILE", default=None, help="JSON file mirroring the stored mission")
    p.add_argument("--load-store", action="store_true",
                   help="start with the mission found in --store FILE (if it exists)")
    p.add_argument("--speedup", type=float, default=1.0, help="simulated time / wall time")
    p.add_argument("--exit-after", type=float, default=600.0, help="wall seconds before exiting on our own")
    p.add_argument("--home", type=_home, default=(49.5730, 11.0270, 280.0), metavar="LAT,LON,ALT",
                   help="home position (alt metres AMSL)")
    p.add_argument("--default-speed", type=float, default=5.0, help="m/s")
    p.add_argument("--a-max", type=float, default=5.0, help="m/s^2")
    p.add_argument("--brake-fraction", type=float, default=1.0,
                   help="horizontal braking profiles decelerate at this fraction of --a-max")
    p.add_argument("--accept-radius", type=float, default=1.0, help="m, when the waypoint's param2 is 0")
    p.add_argument("--climb-rate", type=float, default=2.5, help="m/s")
    p.add_argument("--descent-rate", type=float, default=1.5, help="m/s, max descent on waypoint legs")
    p.add_argument("--land-speed", type=float, default=1.0, help="m/s")
    p.add_argument("--rtl-alt", type=float, default=15.0, help="m above home")
    p.add_argument("--tick", type=float, default=0.02, help="simulation step, simulated seconds")
    p.add_argument("--telemetry-hz", type=float, default=10.0,
                   help="GLOBAL_POSITION_INT / LOCAL_POSITION_NED rate, simulated time")
    p.add_argument("--request-timeout", type=float, default=1.5,
                   help="upload: wall seconds before re-requesting an unanswered item")
    p.add_argument("--request-retries", type=int, default=5,
                   help="upload: re-requests before the transfer is aborted")
    p.add_argument("--sysid", type=int, default=1)
    p.add_argument("--compid", type=int, default=1)
    p.add_argument("--log", metavar="FILE", default=None, help="log here instead of stderr")
    args = p.parse_args(argv)
    if args.speedup <= 0:
        p.error("--speedup must be > 0")
    if not 0.001 <= args.tick <= 0.1:
        p.error("--tick must be in [0.001, 0.1]")
    if args.telemetry_hz <= 0:
        p.error("--telemetry-hz must be > 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    t0 = time.monotonic()
    stream = open(args.log, "a", buffering=1) if args.log else sys.stderr
    log = Log(stream, t0)
    ap = FakeAutopilot(args, log)

    def _stop(signum, frame):
        ap.running = False
        log("signal %d: exiting" % signum)
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)

    sys.stdout.write("READY %d\n" % ap.port)
    sys.stdout.flush()
    return ap.run()


if __name__ == "__main__":
    sys.exit(main())
