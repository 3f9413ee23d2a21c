"""The UDP socket and the seeded fault injection on whole datagrams.

``FaultInjector`` decides, per datagram, whether it is dropped, corrupted,
duplicated or held back (reorder); it keeps four seeded decision streams
(incoming protocol / background, outgoing protocol / telemetry), so time-driven
telemetry never shifts the protocol fault pattern.  ``Link`` owns the socket,
applies the injector in both directions and the ``--delay-ms`` queue.
"""

from __future__ import annotations

import heapq
import random
import select
import socket
import time
from typing import Callable, Dict, List, Optional, Tuple

# incoming message ids that are "background" traffic (own fault RNG stream)
IN_BACKGROUND_IDS = {0, 2, 66, 111, 109, 4}  # HEARTBEAT SYSTEM_TIME REQUEST_DATA_STREAM TIMESYNC RADIO_STATUS PING


def new_stats() -> Dict[str, int]:
    """The counters printed at exit (shared by the link, the injector and the codec)."""
    return {"rx": 0, "rx_drop": 0, "rx_dup": 0, "rx_corrupt": 0, "rx_reorder": 0,
            "rx_bad": 0, "rx_sig_reject": 0,
            "tx": 0, "tx_drop": 0, "tx_dup": 0, "tx_corrupt": 0, "tx_reorder": 0}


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


def incoming_class(data: bytes) -> str:
    msgid = peek_msgid(data)
    return "background" if (msgid is None or msgid in IN_BACKGROUND_IDS) else "proto"


class FaultInjector:
    """Seeded per-datagram faults, both directions.  Pure apart from the log:
    ``outgoing`` / ``incoming`` return what goes on, in order; held-back
    datagrams come out of ``release_out`` / ``release_in`` once due."""

    def __init__(self, seed: int = 0, drop: float = 0.0, duplicate: float = 0.0, reorder: float = 0.0,
                 corrupt: float = 0.0, reorder_hold_ms: float = 300.0,
                 stats: Optional[Dict[str, int]] = None, log: Optional[Callable[[str], None]] = None):
        self.drop, self.duplicate, self.reorder, self.corrupt = drop, duplicate, reorder, corrupt
        self.hold_s = reorder_hold_ms / 1000.0
        self.stats = stats if stats is not None else new_stats()
        self.log = log if log is not None else (lambda msg: None)
        master = random.Random(seed)
        seeds = [master.getrandbits(64) for _ in range(4)]
        self.streams_in = {"proto": FaultStream(seeds[0]), "background": FaultStream(seeds[1])}
        self.streams_out = {"proto": FaultStream(seeds[2]), "telemetry": FaultStream(seeds[3])}
        self.held_in: Dict[str, Optional[Tuple[float, bytes, Tuple]]] = {"proto": None, "background": None}
        self.held_out: Dict[str, Optional[Tuple[float, bytes]]] = {"proto": None, "telemetry": None}

    def outgoing(self, data: bytes, cls: str, name: str, now: float) -> List[bytes]:
        """Datagrams to send now for one encoded message of class cls
        ("proto" or "telemetry"), in order."""
        r_drop, r_corrupt, r_pos, r_dup, r_reorder = self.streams_out[cls].draw()
        loud = cls == "proto"
        if r_drop < self.drop:
            self.stats["tx_drop"] += 1
            if loud:
                self.log("FAULT tx drop %s" % name)
            return []
        if r_corrupt < self.corrupt:
            data = corrupt_datagram(data, r_pos)
            self.stats["tx_corrupt"] += 1
            if loud:
                self.log("FAULT tx corrupt %s" % name)
        copies = [data]
        if r_dup < self.duplicate:
            copies.append(data)
            self.stats["tx_dup"] += 1
            if loud:
                self.log("FAULT tx duplicate %s" % name)
        out = []
        for i, d in enumerate(copies):
            if i == 0 and r_reorder < self.reorder and self.held_out[cls] is None:
                self.held_out[cls] = (now + self.hold_s, d)
                self.stats["tx_reorder"] += 1
                if loud:
                    self.log("FAULT tx hold back (reorder) %s" % name)
                continue
            out.append(d)
            held = self.held_out[cls]
            if held is not None and i == len(copies) - 1:
                self.held_out[cls] = None
                out.append(held[1])
        return out

    def incoming(self, data: bytes, addr, now: float) -> List[Tuple[bytes, Tuple]]:
        """(datagram, sender) pairs to process now for one received datagram, in order."""
        msgid = peek_msgid(data)
        cls = incoming_class(data)
        loud = cls == "proto"
        r_drop, r_corrupt, r_pos, r_dup, r_reorder = self.streams_in[cls].draw()
        if r_drop < self.drop:
            self.stats["rx_drop"] += 1
            if loud:
                self.log("FAULT rx drop msgid=%s" % msgid)
            return []
        if r_corrupt < self.corrupt:
            data = corrupt_datagram(data, r_pos)
            self.stats["rx_corrupt"] += 1
            if loud:
                self.log("FAULT rx corrupt msgid=%s" % msgid)
        times = 1
        if r_dup < self.duplicate:
            times = 2
            self.stats["rx_dup"] += 1
            if loud:
                self.log("FAULT rx duplicate msgid=%s" % msgid)
        if r_reorder < self.reorder and self.held_in[cls] is None:
            self.held_in[cls] = (now + self.hold_s, data, addr)
            self.stats["rx_reorder"] += 1
            if loud:
                self.log("FAULT rx hold back (reorder) msgid=%s" % msgid)
            times -= 1
        out = [(data, addr)] * times
        held = self.held_in[cls]
        if held is not None and held[1] is not data:
            self.held_in[cls] = None
            out.append((held[1], held[2]))
        return out

    def release_out(self, now: float) -> List[bytes]:
        out = []
        for cls, held in self.held_out.items():
            if held is not None and held[0] <= now:
                self.held_out[cls] = None
                out.append(held[1])
        return out

    def release_in(self, now: float) -> List[Tuple[bytes, Tuple]]:
        out = []
        for cls, held in self.held_in.items():
            if held is not None and held[0] <= now:
                self.held_in[cls] = None
                out.append((held[1], held[2]))
        return out

    def next_due(self) -> Optional[float]:
        dues = [held[0] for held in list(self.held_out.values()) + list(self.held_in.values())
                if held is not None]
        return min(dues) if dues else None


def open_socket(spec: str) -> Tuple[socket.socket, Optional[Tuple]]:
    """Bind the socket of --listen udpin:HOST:PORT or udpout:HOST:PORT; returns
    (socket, fixed peer address or None)."""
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
    peer = None
    if kind == "udpin":
        sock.bind(addr)
    elif kind == "udpout":
        sock.bind(("::", 0) if family == socket.AF_INET6 else ("0.0.0.0", 0))
        peer = addr
    else:
        raise SystemExit("--listen kind must be udpin or udpout, got %r" % kind)
    sock.setblocking(False)
    return sock, peer


class Link:
    """The UDP socket with faults and the outgoing delay queue.  With udpin the
    peer is the sender of the last valid packet (set by the caller); with
    udpout it is fixed."""

    def __init__(self, spec: str, faults: FaultInjector, delay_ms: float,
                 stats: Dict[str, int], log: Callable[[str], None]):
        self.sock, self.peer = open_socket(spec)
        self.fixed_peer = self.peer is not None
        self.port = self.sock.getsockname()[1]
        self.faults = faults
        self.delay_ms = delay_ms
        self.stats = stats
        self.log = log
        self.out_queue: List[Tuple[float, int, bytes]] = []  # (due wall, order, data)
        self.out_order = 0

    # ---- send
    def emit(self, data: bytes, cls: str, name: str) -> None:
        now = time.monotonic()
        for d in self.faults.outgoing(data, cls, name, now):
            self._queue_out(d, now)

    def _queue_out(self, data: bytes, now: float) -> None:
        due = now + self.delay_ms / 1000.0
        self.out_order += 1
        if self.delay_ms <= 0 and not self.out_queue:
            self._sendto(data)
        else:
            heapq.heappush(self.out_queue, (due, self.out_order, data))

    def flush(self, now: float) -> None:
        """Send what is due: released held-back datagrams, then the delay queue."""
        for d in self.faults.release_out(now):
            self._queue_out(d, now)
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

    # ---- receive
    def wait(self, timeout: float) -> bool:
        """Wait up to timeout for input; True if the socket is readable."""
        try:
            r, _, _ = select.select([self.sock], [], [], timeout)
        except (InterruptedError, OSError):
            r = []
        return bool(r)

    def recv_all(self, deliver: Callable[[bytes, Tuple], None]) -> None:
        """Read what is waiting; every datagram that survives the faults goes to deliver."""
        for _ in range(1000):
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as e:  # e.g. ICMP port unreachable reported on Linux
                self.log("recvfrom: %s" % e)
                return
            self.stats["rx"] += 1
            for d, a in self.faults.incoming(data, addr, time.monotonic()):
                deliver(d, a)

    def release_held_in(self, now: float, deliver: Callable[[bytes, Tuple], None]) -> None:
        for d, a in self.faults.release_in(now):
            deliver(d, a)

    def next_wake(self) -> Optional[float]:
        """The wall time of the next queued or held-back datagram, if any."""
        dues = []
        if self.out_queue:
            dues.append(self.out_queue[0][0])
        held = self.faults.next_due()
        if held is not None:
            dues.append(held)
        return min(dues) if dues else None

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass
