"""Self-tests of sitl/fake_autopilot.py.

Each test spawns the fake autopilot as a subprocess on a free loopback UDP port
and drives it with a small pymavlink ground-station client.  Run with
``sitl/.venv/bin/python -m pytest sitl -q``.  On a failure pytest shows the
autopilot's log (captured stdout of the test).
"""

from __future__ import annotations

import json
import math
import os
import select
import signal
import socket
import subprocess
import sys
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "fake_autopilot.py")
HOME = (49.5730, 11.0270, 280.0)
KEY = bytes(range(1, 33))


# --------------------------------------------------------------------------
# harness

class Autopilot:
    def __init__(self, tmp_path, *flags, store=True):
        self.log_path = str(tmp_path / ("ap-%d.log" % time.monotonic_ns()))
        self.store_path = str(tmp_path / "store.json") if store else None
        cmd = [sys.executable, SCRIPT, "--listen", "udpin:127.0.0.1:0", "--exit-after", "60"]
        if self.store_path:
            cmd += ["--store", self.store_path]
        cmd += [str(f) for f in flags]
        self.cmd = cmd
        self.logf = open(self.log_path, "w")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=self.logf, stdin=subprocess.DEVNULL)
        self.port = self._wait_ready(10.0)

    def _wait_ready(self, timeout):
        deadline = time.monotonic() + timeout
        line = b""
        while time.monotonic() < deadline:
            r, _, _ = select.select([self.proc.stdout], [], [], 0.1)
            if r:
                ch = os.read(self.proc.stdout.fileno(), 1)
                if not ch:
                    break
                line += ch
                if ch == b"\n":
                    break
            if self.proc.poll() is not None and not r:
                break
        text = line.decode().strip()
        if not text.startswith("READY "):
            self.stop()
            raise AssertionError("no READY line (got %r); log:\n%s" % (text, self.log()))
        return int(text.split()[1])

    def log(self):
        try:
            with open(self.log_path) as f:
                return f.read()
        except OSError:
            return ""

    def store(self):
        with open(self.store_path) as f:
            return json.load(f)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self.logf.close()
        return self.proc.returncode


@pytest.fixture
def spawn(tmp_path):
    started = []

    def _spawn(*flags, **kw):
        ap = Autopilot(tmp_path, *flags, **kw)
        started.append(ap)
        return ap
    yield _spawn
    for ap in started:
        ap.stop()
        print("==== fake autopilot log (%s) ====" % " ".join(ap.cmd[2:]))
        print(ap.log())


class _Sink:
    def __init__(self):
        self.buf = []

    def write(self, b):
        self.buf.append(bytes(b))


class Gcs:
    """Minimal ground station: one UDP socket, sends to the autopilot's port."""

    def __init__(self, port, key=None, sysid=255, compid=190, link_id=0, reject_unsigned=True):
        self.addr = ("127.0.0.1", port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sink = _Sink()
        self.mav = mavlink.MAVLink(self.sink, sysid, compid)
        self.mav.robust_parsing = True
        self.bad = 0
        self.received = []
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = link_id
            self.mav.signing.timestamp = int((time.time() - 1420070400) * 100000)
            if reject_unsigned:
                self.mav.signing.allow_unsigned_callback = lambda mav, msgid: False

    def close(self):
        self.sock.close()

    def send(self, msg):
        self.mav.send(msg)
        data = b"".join(self.sink.buf)
        self.sink.buf = []
        self.sock.sendto(data, self.addr)

    def heartbeat(self):
        self.send(self.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0))

    def poll(self, timeout):
        """Messages received within timeout (at least one datagram wait)."""
        out = []
        r, _, _ = select.select([self.sock], [], [], max(timeout, 0))
        while r:
            data, _ = self.sock.recvfrom(65535)
            self.mav.buf = bytearray()
            self.mav.buf_index = 0
            self.mav.expected_length = mavlink.HEADER_LEN_V1 + 2
            m = self.mav.parse_char(data)
            while m is not None:
                if m.get_type() == "BAD_DATA":
                    self.bad += 1
                else:
                    out.append(m)
                m = self.mav.parse_char(b"")
            r, _, _ = select.select([self.sock], [], [], 0)
        self.received.extend(out)
        return out

    def mark(self):
        return len(self.received)

    def wait(self, types, timeout=3.0, cond=None, since=None):
        """First matching message arriving within timeout; with since=mark(), messages
        already received after that mark count too."""
        if isinstance(types, str):
            types = (types,)
        if since is not None:
            for m in self.received[since:]:
                if m.get_type() in types and (cond is None or cond(m)):
                    return m
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            for m in self.poll(min(left, 0.1)):
                if m.get_type() in types and (cond is None or cond(m)):
                    return m

    def collect(self, seconds):
        out = []
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            out.extend(self.poll(min(0.05, deadline - time.monotonic())))
        return out

    def connect(self, timeout=3.0):
        """Say hello until a heartbeat comes back (so the autopilot learnt our address)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.heartbeat()
            hb = self.wait("HEARTBEAT", 0.3)
            if hb is not None:
                return hb
        raise AssertionError("no heartbeat from the autopilot")

    # ---- mission protocol, GCS side
    def item_msg(self, seq, it, legacy=False):
        if legacy:
            x, y = it["x"], it["y"]
            if it["frame"] in (0, 3, 5, 6):
                x, y = x / 1e7, y / 1e7
            return self.mav.mission_item_encode(1, 1, seq, it["frame"], it["command"], it.get("current", 0),
                                                it.get("autocontinue", 1), it["param1"], it["param2"],
                                                it["param3"], it["param4"], x, y, it["z"], 0)
        return self.mav.mission_item_int_encode(1, 1, seq, it["frame"], it["command"], it.get("current", 0),
                                                it.get("autocontinue", 1), it["param1"], it["param2"],
                                                it["param3"], it["param4"], it["x"], it["y"], it["z"], 0)

    def upload(self, items, legacy_items=False, timeout=15.0, resend=None, expect_requests=None):
        """Upload; returns (MISSION_ACK type or None, list of requested seqs)."""
        self.send(self.mav.mission_count_encode(1, 1, len(items), 0))
        last = ("count", None)
        requested = []
        deadline = time.monotonic() + timeout
        last_tx = time.monotonic()
        req_types = ("MISSION_REQUEST_INT", "MISSION_REQUEST")
        while time.monotonic() < deadline:
            for m in self.poll(0.05):
                t = m.get_type()
                if t in req_types:
                    if expect_requests is not None:
                        assert t == expect_requests, t
                    requested.append(m.seq)
                    if m.seq < len(items):
                        self.send(self.item_msg(m.seq, items[m.seq], legacy_items))
                        last = ("item", m.seq)
                        last_tx = time.monotonic()
                elif t == "MISSION_ACK":
                    if m.type == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                        continue
                    return m.type, requested
            if resend is not None and time.monotonic() - last_tx > resend:
                if last[0] == "count":
                    self.send(self.mav.mission_count_encode(1, 1, len(items), 0))
                else:
                    self.send(self.item_msg(last[1], items[last[1]], legacy_items))
                last_tx = time.monotonic()
        return None, requested

    def download(self, legacy=False, timeout=10.0, resend=None):
        self.send(self.mav.mission_request_list_encode(1, 1, 0))
        cnt = self.wait("MISSION_COUNT", 2.0 if resend is None else resend)
        deadline = time.monotonic() + timeout
        while cnt is None and resend is not None and time.monotonic() < deadline:
            self.send(self.mav.mission_request_list_encode(1, 1, 0))
            cnt = self.wait("MISSION_COUNT", resend)
        assert cnt is not None, "no MISSION_COUNT"
        assert cnt.mission_type == 0
        items = []
        want = "MISSION_ITEM" if legacy else "MISSION_ITEM_INT"
        for seq in range(cnt.count):
            got = None
            while got is None and time.monotonic() < deadline:
                if legacy:
                    self.send(self.mav.mission_request_encode(1, 1, seq, 0))
                else:
                    self.send(self.mav.mission_request_int_encode(1, 1, seq, 0))
                got = self.wait(want, 2.0 if resend is None else resend, lambda m: m.seq == seq)
            assert got is not None, "no item %d" % seq
            items.append(got)
        self.send(self.mav.mission_ack_encode(1, 1, mavlink.MAV_MISSION_ACCEPTED, 0))
        return items

    def command(self, cmd, *params, timeout=2.0):
        p = list(params) + [0.0] * (7 - len(params))
        self.send(self.mav.command_long_encode(1, 1, cmd, 0, *p))
        ack = self.wait("COMMAND_ACK", timeout, lambda m: m.command == cmd)
        assert ack is not None, "no COMMAND_ACK for %d" % cmd
        return ack.result


@pytest.fixture
def gcs_factory():
    made = []

    def _make(port, **kw):
        g = Gcs(port, **kw)
        made.append(g)
        return g
    yield _make
    for g in made:
        g.close()


def item(cmd, frame=3, p1=0.0, p2=0.0, p3=0.0, p4=0.0, lat=0.0, lon=0.0, z=0.0):
    return {"frame": frame, "command": cmd, "param1": p1, "param2": p2, "param3": p3, "param4": p4,
            "x": int(round(lat * 1e7)), "y": int(round(lon * 1e7)), "z": z}


def offset(north, east):
    lat = HOME[0] + math.degrees(north / 6378137.0)
    lon = HOME[1] + math.degrees(east / (6378137.0 * math.cos(math.radians(HOME[0]))))
    return lat, lon


def sample_mission(with_home):
    a = offset(40, 0)
    b = offset(40, 30)
    items = [
        item(22, z=10.0),
        item(178, frame=2, p1=1.0, p2=8.0, p3=-1.0),
        item(16, lat=a[0], lon=a[1], z=10.0),
        item(19, p1=2.0, lat=b[0], lon=b[1], z=12.0),
        item(20, frame=2),
    ]
    if with_home:
        items = [item(16, frame=0, lat=1.0, lon=2.0, z=3.0)] + items
    return items


def assert_items_equal(stored, sent, skip_first=False):
    assert len(stored) == len(sent)
    for i, (s, e) in enumerate(zip(stored, sent)):
        if skip_first and i == 0:
            continue
        assert s["seq"] == i
        for k in ("frame", "command", "x", "y"):
            assert s[k] == e[k], (i, k, s, e)
        for k in ("param1", "param2", "param3", "param4", "z"):
            if e[k] is None or (isinstance(e[k], float) and math.isnan(e[k])):
                assert s[k] is None, (i, k, s)
            else:
                assert s[k] == pytest.approx(e[k], abs=1e-5), (i, k, s, e)
        assert s["mission_type"] == 0


# --------------------------------------------------------------------------
# basics

@pytest.mark.parametrize("flavor,autopilot", [("ardupilot", mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA),
                                              ("px4", mavlink.MAV_AUTOPILOT_PX4)])
def test_heartbeat_identity(spawn, gcs_factory, flavor, autopilot):
    ap = spawn("--flavor", flavor)
    g = gcs_factory(ap.port)
    hb = g.connect()
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR
    assert hb.autopilot == autopilot
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.get_header().incompat_flags == 0  # MAVLink 2 frame, unsigned
    assert hb.get_msgbuf()[0] == 0xFD
    store = ap.store()
    assert store["flavor"] == flavor
    assert store["count"] == (1 if flavor == "ardupilot" else 0)
    assert store["uploads_completed"] == 0


def test_sigterm_exits_cleanly_and_exit_after(spawn):
    ap = spawn()
    assert ap.stop() == 0
    ap2 = spawn("--exit-after", "0.5")
    ap2.proc.wait(5)
    assert ap2.proc.returncode == 0
    assert "--exit-after" in ap2.log()


def test_udpout_mode(tmp_path):
    gsock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gsock.bind(("127.0.0.1", 0))
    gport = gsock.getsockname()[1]
    proc = subprocess.Popen([sys.executable, SCRIPT, "--listen", "udpout:127.0.0.1:%d" % gport,
                             "--exit-after", "20"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    try:
        line = proc.stdout.readline().decode()
        assert line.startswith("READY ")
        gsock.settimeout(3.0)
        data, _ = gsock.recvfrom(65535)
        m = mavlink.MAVLink(None).parse_char(data)
        assert m.get_type() == "HEARTBEAT"
    finally:
        proc.terminate()
        proc.wait(5)
        gsock.close()


def test_unknown_command_unsupported(spawn, gcs_factory):
    ap = spawn()
    g = gcs_factory(ap.port)
    g.connect()
    assert g.command(31999) == mavlink.MAV_RESULT_UNSUPPORTED
    assert g.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION) == \
        mavlink.MAV_RESULT_ACCEPTED
    home = next((m for m in g.received if m.get_type() == "HOME_POSITION"), None) or g.wait("HOME_POSITION", 2.0)
    assert home is not None and home.latitude == 495730000 and home.altitude == 280000


# --------------------------------------------------------------------------
# mission protocol

@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_upload_download_roundtrip(spawn, gcs_factory, flavor):
    ap = spawn("--flavor", flavor)
    g = gcs_factory(ap.port)
    g.connect()
    is_ap = flavor == "ardupilot"
    items = sample_mission(with_home=is_ap)
    items[2]["param4"] = float("nan") if not is_ap else 0.0
    res, requested = g.upload(items, expect_requests="MISSION_REQUEST_INT")
    assert res == mavlink.MAV_MISSION_ACCEPTED
    assert requested == list(range(len(items)))
    st = ap.store()
    assert st["count"] == len(items) and st["uploads_completed"] == 1 and st["flavor"] == flavor
    assert_items_equal(st["items"], items, skip_first=is_ap)
    if is_ap:  # item 0 is the vehicle's own home, not the uploaded one
        h = st["items"][0]
        assert (h["x"], h["y"], h["z"]) == (495730000, 110270000, 280.0)
    got = g.download()
    assert len(got) == len(items)
    for i, m in enumerate(got):
        assert m.seq == i and m.mission_type == 0
        assert m.get_srcSystem() == 1 and m.get_srcComponent() == 1
        s = st["items"][i]
        assert (m.frame, m.command, m.x, m.y) == (s["frame"], s["command"], s["x"], s["y"])
    if not is_ap:
        assert math.isnan(got[2].param4)
        assert st["items"][2]["param4"] is None


def test_legacy_requests_and_float_items(spawn, gcs_factory):
    ap = spawn("--legacy")
    g = gcs_factory(ap.port)
    g.connect()
    items = sample_mission(with_home=True)
    res, _ = g.upload(items, legacy_items=True, expect_requests="MISSION_REQUEST")
    assert res == mavlink.MAV_MISSION_ACCEPTED
    st = ap.store()
    for i in range(1, len(items)):
        assert abs(st["items"][i]["x"] - items[i]["x"]) <= 40  # float32 degrees: ~4e-6 deg resolution
        assert abs(st["items"][i]["y"] - items[i]["y"]) <= 40
    got = g.download(legacy=True)
    assert [m.command for m in got] == [16, 22, 178, 16, 19, 20]
    assert got[3].x == pytest.approx(items[3]["x"] / 1e7, abs=1e-5)


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_clear(spawn, gcs_factory, flavor):
    ap = spawn("--flavor", flavor)
    g = gcs_factory(ap.port)
    g.connect()
    res, _ = g.upload(sample_mission(flavor == "ardupilot"))
    assert res == mavlink.MAV_MISSION_ACCEPTED
    g.send(g.mav.mission_clear_all_encode(1, 1, 0))
    ack = g.wait("MISSION_ACK", 2.0)
    assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED and ack.mission_type == 0
    st = ap.store()
    if flavor == "ardupilot":
        assert st["count"] == 1 and st["items"][0]["x"] == 495730000
    else:
        assert st["count"] == 0 and st["items"] == []
    assert st["clears"] == 1
    assert len(g.download()) == st["count"]


NAN = float("nan")


@pytest.mark.parametrize("flavor,bad,expected", [
    ("ardupilot", item(183, frame=2), mavlink.MAV_MISSION_UNSUPPORTED),
    ("px4", item(183, frame=2), mavlink.MAV_MISSION_UNSUPPORTED),
    ("ardupilot", item(16, frame=1, z=10.0), mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
    ("px4", item(16, frame=10, z=10.0), mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
    ("ardupilot", item(16, lat=90.5, lon=11.0, z=10.0), mavlink.MAV_MISSION_INVALID_PARAM5_X),
    ("px4", item(16, lat=-91.0, lon=11.0, z=10.0), mavlink.MAV_MISSION_INVALID_PARAM5_X),
    ("ardupilot", item(16, lat=49.0, lon=180.5, z=10.0), mavlink.MAV_MISSION_INVALID_PARAM6_Y),
    ("ardupilot", item(16, p1=NAN, lat=49.5, lon=11.0, z=10.0), mavlink.MAV_MISSION_INVALID_PARAM1),
    ("ardupilot", item(22, p3=NAN, z=10.0), mavlink.MAV_MISSION_INVALID_PARAM3),
    ("ardupilot", item(178, frame=2, p1=1.0, p2=5.0, p3=-1.0, p4=NAN), mavlink.MAV_MISSION_INVALID_PARAM4),
    ("ardupilot", item(177, frame=2, p1=NAN, p2=1.0), mavlink.MAV_MISSION_INVALID_PARAM1),
    ("ardupilot", item(16, p4=NAN, lat=49.5, lon=11.0, z=10.0), mavlink.MAV_MISSION_ACCEPTED),
    ("px4", item(16, p1=NAN, p4=NAN, lat=49.5, lon=11.0, z=10.0), mavlink.MAV_MISSION_ACCEPTED),
])
def test_item_rejections(spawn, gcs_factory, flavor, bad, expected):
    ap = spawn("--flavor", flavor)
    g = gcs_factory(ap.port)
    g.connect()
    good = item(16, lat=49.5, lon=11.0, z=10.0)
    items = [good, bad, good] if flavor == "ardupilot" else [bad, good]
    res, requested = g.upload(items)
    assert res == expected
    bad_seq = 1 if flavor == "ardupilot" else 0
    if expected != mavlink.MAV_MISSION_ACCEPTED:
        assert requested == list(range(bad_seq + 1))  # the rejection ended the transfer
        assert g.wait(("MISSION_REQUEST_INT", "MISSION_ACK"), 0.25) is None
        assert ap.store()["uploads_completed"] == 0
    else:
        assert ap.store()["uploads_completed"] == 1


def test_no_space_and_unsupported_mission_type(spawn, gcs_factory):
    ap = spawn("--max-items", "3")
    g = gcs_factory(ap.port)
    g.connect()
    g.send(g.mav.mission_count_encode(1, 1, 4, 0))
    ack = g.wait(("MISSION_ACK", "MISSION_REQUEST_INT"), 2.0)
    assert ack.get_type() == "MISSION_ACK" and ack.type == mavlink.MAV_MISSION_NO_SPACE
    res, _ = g.upload([item(16, lat=49.5, lon=11.0, z=5.0)] * 3)
    assert res == mavlink.MAV_MISSION_ACCEPTED
    for msg in (g.mav.mission_count_encode(1, 1, 2, 1), g.mav.mission_request_list_encode(1, 1, 2),
                g.mav.mission_clear_all_encode(1, 1, 1)):
        g.send(msg)
        ack = g.wait("MISSION_ACK", 2.0)
        assert ack is not None and ack.type == mavlink.MAV_MISSION_UNSUPPORTED
    assert ap.store()["count"] == 3


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_out_of_sequence_and_duplicate_items(spawn, gcs_factory, flavor):
    ap = spawn("--flavor", flavor)
    g = gcs_factory(ap.port)
    g.connect()
    items = [item(16, lat=49.5, lon=11.0 + i * 1e-4, z=10.0) for i in range(3)]
    g.send(g.mav.mission_count_encode(1, 1, 3, 0))
    r = g.wait("MISSION_REQUEST_INT", 2.0)
    assert r.seq == 0
    g.send(g.item_msg(2, items[2]))  # wrong item
    got = g.collect(0.4)
    acks = [m for m in got if m.get_type() == "MISSION_ACK"]
    reqs = [m.seq for m in got if m.get_type() == "MISSION_REQUEST_INT"]
    if flavor == "ardupilot":
        assert [a.type for a in acks] == [mavlink.MAV_MISSION_INVALID_SEQUENCE]
    else:
        assert acks == []
    assert reqs == [0]
    g.send(g.item_msg(0, items[0]))
    assert g.wait("MISSION_REQUEST_INT", 2.0).seq == 1
    g.send(g.item_msg(0, items[0]))  # duplicate: ignored, no answer
    assert [m for m in g.collect(0.4) if m.get_type() in ("MISSION_ACK", "MISSION_REQUEST_INT")] == []
    g.send(g.item_msg(1, items[1]))
    assert g.wait("MISSION_REQUEST_INT", 2.0).seq == 2
    g.send(g.item_msg(2, items[2]))
    ack = g.wait("MISSION_ACK", 2.0)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    # the final ACK got lost? sending the last item again gets it again
    g.send(g.item_msg(2, items[2]))
    ack = g.wait("MISSION_ACK", 2.0)
    assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert ap.store()["uploads_completed"] == 1


def test_rerequest_then_abort(spawn, gcs_factory):
    ap = spawn("--request-timeout", "0.3", "--request-retries", "3")
    g = gcs_factory(ap.port)
    g.connect()
    g.send(g.mav.mission_count_encode(1, 1, 4, 0))
    t0 = time.monotonic()
    reqs = []
    ack = None
    while time.monotonic() - t0 < 4.0 and ack is None:
        for m in g.poll(0.05):
            if m.get_type() == "MISSION_REQUEST_INT":
                reqs.append((round(time.monotonic() - t0, 2), m.seq))
            elif m.get_type() == "MISSION_ACK":
                ack = (round(time.monotonic() - t0, 2), m.type)
    assert [s for _, s in reqs] == [0, 0, 0, 0], reqs
    assert 0.2 <= reqs[1][0] - reqs[0][0] <= 0.6
    assert ack is not None and ack[1] == mavlink.MAV_MISSION_OPERATION_CANCELLED
    assert 1.0 <= ack[0] <= 2.5


def test_cancel_at_injects_cancels(spawn, gcs_factory):
    ap = spawn("--flavor", "px4", "--cancel-at", "2", "--cancel-times", "2")
    g = gcs_factory(ap.port)
    g.connect()
    a = [item(16, lat=49.5, lon=11.0, z=10.0 + i) for i in range(4)]
    for attempt in range(2):
        g.send(g.mav.mission_count_encode(1, 1, 4, 0))
        for seq in range(2):
            assert g.wait("MISSION_REQUEST_INT", 2.0).seq == seq
            g.send(g.item_msg(seq, a[seq]))
        ack = g.wait("MISSION_ACK", 2.0)
        assert ack is not None and ack.type == mavlink.MAV_MISSION_OPERATION_CANCELLED, attempt
    res, requested = g.upload(a)
    assert res == mavlink.MAV_MISSION_ACCEPTED and requested == [0, 1, 2, 3]
    assert ap.store()["uploads_completed"] == 1


def test_new_count_restarts_transfer(spawn, gcs_factory):
    ap = spawn("--flavor", "px4")
    g = gcs_factory(ap.port)
    g.connect()
    a = [item(16, lat=49.5, lon=11.0, z=10.0)] * 3
    g.send(g.mav.mission_count_encode(1, 1, 3, 0))
    assert g.wait("MISSION_REQUEST_INT", 2.0).seq == 0
    g.send(g.item_msg(0, a[0]))
    assert g.wait("MISSION_REQUEST_INT", 2.0).seq == 1
    b = [item(16, lat=49.6, lon=11.1, z=20.0)] * 2
    res, requested = g.upload(b)
    assert res == mavlink.MAV_MISSION_ACCEPTED and requested == [0, 1]
    st = ap.store()
    assert st["count"] == 2 and st["items"][1]["z"] == 20.0


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_interrupted_upload_atomicity(spawn, gcs_factory, flavor):
    ap = spawn("--flavor", flavor, "--request-timeout", "0.2", "--request-retries", "1")
    g = gcs_factory(ap.port)
    g.connect()
    old = [item(16, lat=49.5, lon=11.0, z=10.0 + i) for i in range(5)]
    assert g.upload(old)[0] == mavlink.MAV_MISSION_ACCEPTED
    new = [item(16, lat=49.6, lon=11.1, z=50.0 + i) for i in range(4)]
    g.send(g.mav.mission_count_encode(1, 1, 4, 0))
    for seq in range(3):  # send items 0..2, then go silent
        r = g.wait("MISSION_REQUEST_INT", 2.0, lambda m: m.seq == seq)
        assert r is not None
        g.send(g.item_msg(seq, new[seq]))
    ack = g.wait("MISSION_ACK", 3.0)
    assert ack is not None and ack.type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    st = ap.store()
    zs = [it["z"] for it in st["items"]]
    if flavor == "ardupilot":
        # non-atomic: truncated to the new count, items 1..2 replaced, 3 still the old one; 0 is home
        assert st["count"] == 4 and zs == [280.0, 51.0, 52.0, 13.0]
    else:
        assert st["count"] == 5 and zs == [10.0, 11.0, 12.0, 13.0, 14.0]
    assert st["uploads_completed"] == 1


# --------------------------------------------------------------------------
# signing

def test_signing(spawn, gcs_factory, tmp_path):
    keyfile = tmp_path / "key.bin"
    keyfile.write_bytes(KEY)
    ap = spawn("--require-signing", str(keyfile))
    good = gcs_factory(ap.port, key=KEY, link_id=7)
    hb = good.connect()
    assert hb.get_signed() and hb.get_link_id() == 0
    res, _ = good.upload([item(16, lat=49.5, lon=11.0, z=10.0)] * 2)
    assert res == mavlink.MAV_MISSION_ACCEPTED
    assert good.mav.signing.goodsig_count > 0 and good.mav.signing.badsig_count == 0
    # unsigned GCS: ignored (the autopilot keeps answering the signed one only)
    plain = gcs_factory(ap.port)
    plain.send(plain.mav.mission_request_list_encode(1, 1, 0))
    plain.send(plain.mav.command_long_encode(1, 1, 31999, 0, 0, 0, 0, 0, 0, 0, 0))
    assert plain.wait(("MISSION_COUNT", "COMMAND_ACK"), 0.8) is None
    # wrongly keyed GCS: ignored too
    wrong = gcs_factory(ap.port, key=bytes(32), reject_unsigned=False)
    wrong.send(wrong.mav.mission_request_list_encode(1, 1, 0))
    assert wrong.wait("MISSION_COUNT", 0.8) is None
    # the good one still works; everything it got was signed
    items = good.download()
    assert len(items) == 2 and all(m.get_signed() for m in items)
    assert all(m.get_signed() for m in good.received)
    log = ap.log()
    assert "signing: REJECTED" in log


# --------------------------------------------------------------------------
# faults

def test_faulty_link_upload_still_succeeds(spawn, gcs_factory):
    ap = spawn("--flavor", "px4", "--drop", "0.2", "--duplicate", "0.2", "--reorder", "0.2",
               "--corrupt", "0.1", "--delay-ms", "20", "--seed", "3", "--request-timeout", "0.3", "--reorder-hold-ms", "100",
               "--request-retries", "10")
    g = gcs_factory(ap.port)
    g.connect(timeout=5.0)
    items = [item(16, lat=49.5, lon=11.0 + i * 1e-4, z=10.0 + i) for i in range(8)]
    res = None
    for _ in range(5):  # a GCS retries whole transfers that got cancelled
        res, _ = g.upload(items, resend=0.25, timeout=10.0)
        if res == mavlink.MAV_MISSION_ACCEPTED:
            break
    assert res == mavlink.MAV_MISSION_ACCEPTED
    st = ap.store()
    assert_items_equal(st["items"], items)
    log = ap.log()
    assert "FAULT tx drop" in log or "FAULT rx drop" in log
    got = g.download(resend=0.2, timeout=15.0)
    assert [m.z for m in got] == [it["z"] for it in items]


def _probe_pattern(spawn, gcs_factory, seed):
    """Send 30 distinct unknown commands; which ones got a COMMAND_ACK back?  Only the
    position of each datagram in its fault stream matters, not the timing."""
    ap = spawn("--drop", "0.3", "--seed", str(seed))
    g = gcs_factory(ap.port)
    for i in range(30):
        g.send(g.mav.command_long_encode(1, 1, 31000 + i, 0, 0, 0, 0, 0, 0, 0, 0))
        g.poll(0.01)
    g.collect(0.5)
    acked = {m.command for m in g.received if m.get_type() == "COMMAND_ACK"}
    ap.stop()
    return [31000 + i in acked for i in range(30)]


def test_faults_reproducible_with_seed(spawn, gcs_factory):
    a = _probe_pattern(spawn, gcs_factory, 11)
    b = _probe_pattern(spawn, gcs_factory, 11)
    c = _probe_pattern(spawn, gcs_factory, 12)
    assert a == b
    assert a != c
    assert 0 < sum(a) < len(a)


def test_corrupt_incoming_discarded(spawn, gcs_factory):
    ap = spawn("--corrupt", "1.0")
    g = gcs_factory(ap.port)
    for _ in range(3):
        g.heartbeat()  # every datagram is corrupted on receipt: the autopilot never hears us
        g.poll(0.3)
    assert g.received == []
    assert "RX discarded bad data" in ap.log()


def test_corrupt_outgoing_fails_crc(spawn, gcs_factory):
    ap = spawn("--corrupt", "0.5", "--seed", "5", "--speedup", "5")
    g = gcs_factory(ap.port)
    g.connect(timeout=5.0)
    g.collect(1.0)
    assert g.bad > 0 and len(g.received) > 0  # some arrive intact, the others fail the CRC


def test_corrupt_datagram_flips_byte_after_header():
    sys.path.insert(0, HERE)
    from fakeap.net import corrupt_datagram
    mav = mavlink.MAVLink(_Sink(), 1, 1)
    for r in (0.0, 0.3, 0.7, 0.999):
        data = mav.heartbeat_encode(2, 3, 0, 0, 0).pack(mav)
        bad = corrupt_datagram(data, r)
        assert bad != data and bad[:10] == data[:10] and len(bad) == len(data)
        p = mavlink.MAVLink(None)
        p.robust_parsing = True
        m = p.parse_char(bad)
        assert m is not None and m.get_type() == "BAD_DATA"


# --------------------------------------------------------------------------
# flight

def test_flight_ardupilot(spawn, gcs_factory):
    ap = spawn("--speedup", "30")
    g = gcs_factory(ap.port)
    g.connect()
    a = offset(40, 0)
    b = offset(40, 30)
    items = [
        item(16, frame=0, lat=HOME[0], lon=HOME[1], z=HOME[2]),
        item(22, z=10.0),
        item(16, lat=a[0], lon=a[1], z=10.0),
        item(178, frame=2, p1=1.0, p2=8.0, p3=-1.0),
        item(19, p1=2.0, lat=b[0], lon=b[1], z=12.0),
        item(21, lat=b[0], lon=b[1], z=0.0),
    ]
    assert g.upload(items)[0] == mavlink.MAV_MISSION_ACCEPTED
    assert g.command(mavlink.MAV_CMD_MISSION_START) == mavlink.MAV_RESULT_DENIED  # not armed
    assert g.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert g.command(mavlink.MAV_CMD_MISSION_START) == mavlink.MAV_RESULT_DENIED  # not AUTO
    mk = g.mark()
    g.send(g.mav.set_mode_encode(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3))
    ack = g.wait("COMMAND_ACK", 2.0, lambda m: m.command == 11)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    hb = g.wait("HEARTBEAT", 2.0, lambda m: m.custom_mode == 3, since=mk)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    mk = g.mark()
    assert g.command(mavlink.MAV_CMD_MISSION_START) == mavlink.MAV_RESULT_ACCEPTED
    t0 = time.monotonic()
    done = g.wait("STATUSTEXT", 20.0, lambda m: "Mission complete" in m.text, since=mk) is not None
    reached = [m.seq for m in g.received[mk:] if m.get_type() == "MISSION_ITEM_REACHED"]
    positions = [m for m in g.received[mk:] if m.get_type() == "GLOBAL_POSITION_INT"]
    assert done, "mission did not complete"
    assert time.monotonic() - t0 < 10.0
    assert reached == [1, 2, 3, 4, 5]
    hb = g.wait("HEARTBEAT", 2.0, lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, since=mk)
    assert hb is not None  # disarmed after landing
    # telemetry: 10 Hz of simulated time
    ts = [p.time_boot_ms for p in positions]
    steps = [b2 - a2 for a2, b2 in zip(ts, ts[1:])]
    assert sorted(steps)[len(steps) // 2] == pytest.approx(100, abs=25)
    max_rel = max(p.relative_alt for p in positions) / 1000.0
    assert 11.0 <= max_rel <= 13.5
    last = positions[-1]
    assert last.relative_alt < 300
    assert abs(last.lat - b[0] * 1e7) < 30 and abs(last.lon - b[1] * 1e7) < 45  # within ~3 m
    assert abs(last.alt - (280000 + last.relative_alt)) <= 1
    # speeds plausible: never beyond the commanded 8 m/s (+ small margin)
    vmax = max(math.hypot(p.vx, p.vy) for p in positions) / 100.0
    assert 6.0 < vmax <= 8.3


def test_flight_px4_and_rtl(spawn, gcs_factory):
    ap = spawn("--flavor", "px4", "--speedup", "30")
    g = gcs_factory(ap.port)
    g.connect()
    a = offset(30, -20)
    items = [item(22, z=8.0), item(16, lat=a[0], lon=a[1], z=8.0), item(20, frame=2)]
    assert g.upload(items)[0] == mavlink.MAV_MISSION_ACCEPTED
    assert g.command(mavlink.MAV_CMD_MISSION_START) == mavlink.MAV_RESULT_DENIED
    mk = g.mark()
    assert g.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 4, 4) == mavlink.MAV_RESULT_ACCEPTED
    mission_mode = (4 << 16) | (4 << 24)
    assert g.wait("HEARTBEAT", 2.0, lambda m: m.custom_mode == mission_mode, since=mk) is not None
    assert g.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    mk = g.mark()
    assert g.command(mavlink.MAV_CMD_MISSION_START) == mavlink.MAV_RESULT_ACCEPTED
    cur = g.wait("MISSION_CURRENT", 2.0, lambda m: m.seq == 1, since=mk)
    assert cur is not None and cur.mission_state == mavlink.MISSION_STATE_ACTIVE
    t0 = time.monotonic()
    done = g.wait("STATUSTEXT", 20.0, lambda m: "Mission complete" in m.text, since=mk) is not None
    reached = [m.seq for m in g.received[mk:] if m.get_type() == "MISSION_ITEM_REACHED"]
    locals_ = [m for m in g.received[mk:] if m.get_type() == "LOCAL_POSITION_NED"]
    assert done and reached == [0, 1, 2]
    assert time.monotonic() - t0 < 10.0
    # RTL climbed to the RTL altitude (15 m) and landed at home
    assert min(p.z for p in locals_) == pytest.approx(-15.0, abs=0.6)
    assert abs(locals_[-1].x) < 1.5 and abs(locals_[-1].y) < 1.5 and locals_[-1].z > -0.3
    assert g.wait("HEARTBEAT", 2.0, lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, since=mk)


def test_leg_into_a_hover_brakes_ahead_without_overshoot(spawn, gcs_factory):
    # The pattern of a plan's mission: 10 m/s, then a 5 m leg at 5 m/s ending at
    # a hover point, a waypoint there and a LOITER_TIME at the same point. The
    # fake looks one leg ahead (arrives at the 5 m/s leg no faster than 5 m/s,
    # and brakes for the stop), decelerating at most at a_max = 5 m/s^2, and
    # stops within the acceptance radius instead of overshooting.
    ap = spawn("--flavor", "px4", "--speedup", "20")
    g = gcs_factory(ap.port)
    g.connect()
    a = offset(40, 0)
    b = offset(45, 0)
    items = [
        item(22, z=10.0),
        item(178, frame=2, p1=1.0, p2=10.0, p3=-1.0),
        item(16, p2=1.0, lat=a[0], lon=a[1], z=10.0),
        item(178, frame=2, p1=1.0, p2=5.0, p3=-1.0),
        item(16, p2=1.0, lat=b[0], lon=b[1], z=10.0),
        item(19, p1=1.0, lat=b[0], lon=b[1], z=10.0),
    ]
    assert g.upload(items)[0] == mavlink.MAV_MISSION_ACCEPTED
    assert g.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    mk = g.mark()
    assert g.command(mavlink.MAV_CMD_MISSION_START) == mavlink.MAV_RESULT_ACCEPTED
    done = g.wait("STATUSTEXT", 20.0, lambda m: "Mission complete" in m.text, since=mk) is not None
    assert done, "mission did not complete"
    locals_ = [m for m in g.received[mk:] if m.get_type() == "LOCAL_POSITION_NED"]
    # no overshoot past the hover point (45 m north) beyond the 1 m radius
    assert max(p.x for p in locals_) <= 46.0
    # braked for the 5 m/s leg ahead: about 5 m/s when waypoint A (40 m north)
    # is accepted 1 m before it, not the 10 m/s of the leg to A
    near_a = [math.hypot(p.vx, p.vy) for p in locals_ if 38.5 <= p.x <= 41.0]
    assert near_a and max(near_a) <= 6.5
    # horizontal acceleration never beyond a_max (10 Hz samples of simulated time)
    acc = [math.hypot(q.vx - p.vx, q.vy - p.vy) / ((q.time_boot_ms - p.time_boot_ms) / 1000.0)
           for p, q in zip(locals_, locals_[1:]) if q.time_boot_ms > p.time_boot_ms]
    assert max(acc) <= 5.0 * 1.05
