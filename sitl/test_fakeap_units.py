"""Unit tests of the pure pieces of the fakeap package (no subprocess, no socket).

Run with ``sitl/.venv/bin/python -m pytest sitl -q`` (together with the
end-to-end self-tests in test_fake_autopilot.py).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from fakeap import store  # noqa: E402
from fakeap.codec import Codec  # noqa: E402
from fakeap.defs import mavlink  # noqa: E402
from fakeap.geo import HomeFrame  # noqa: E402
from fakeap.mission_server import home_item, item_from_float, validate  # noqa: E402
from fakeap.net import FaultInjector, FaultStream, corrupt_datagram, incoming_class, new_stats, peek_msgid  # noqa: E402

HOME = (49.5730, 11.0270, 280.0)
KEY = bytes(range(1, 33))


class _Sink:
    def __init__(self):
        self.buf = []

    def write(self, b):
        self.buf.append(bytes(b))

    def take(self):
        data = b"".join(self.buf)
        self.buf = []
        return data


def _encode(mav, sink, msg):
    mav.send(msg)
    return sink.take()


def _gcs(key=None, link_id=0):
    sink = _Sink()
    mav = mavlink.MAVLink(sink, 255, 190)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = int((time.time() - 1420070400) * 100000)
    return mav, sink


def _item(seq, cmd=16, frame=3, x=0, y=0, z=10.0, p=(0.0, 0.0, 0.0, 0.0)):
    return {"seq": seq, "frame": frame, "command": cmd, "current": 0, "autocontinue": 1,
            "param1": p[0], "param2": p[1], "param3": p[2], "param4": p[3],
            "x": x, "y": y, "z": z, "mission_type": 0}


# --------------------------------------------------------------------------
# store

def test_store_round_trip(tmp_path):
    path = str(tmp_path / "m.json")
    mission = [home_item(*HOME), _item(1, cmd=22, p=(0.0, 0.0, 0.0, float("nan"))),
               _item(2, x=495733593, y=110270000, z=12.5, p=(2.0, 0.5, 0.0, 90.0))]
    store.write_atomic(path, store.make_doc("ardupilot", mission, 3, 1, HOME))
    with open(path) as f:
        text = f.read()
    doc = json.loads(text)
    assert text.endswith("\n") and "NaN" not in text
    assert doc["flavor"] == "ardupilot" and doc["count"] == 3
    assert doc["uploads_completed"] == 3 and doc["clears"] == 1
    assert doc["home"] == {"lat": HOME[0], "lon": HOME[1], "alt": HOME[2]}
    assert doc["items"][1]["param4"] is None
    assert doc["items"][0]["x"] == 495730000 and doc["items"][0]["z"] == 280.0
    items, doc2 = store.read(path)
    assert doc2 == doc
    assert len(items) == 3
    for got, want in zip(items, mission):
        assert set(got) == set(want)
        for k, v in want.items():
            if isinstance(v, float) and math.isnan(v):
                assert math.isnan(got[k])
            else:
                assert got[k] == v and type(got[k]) is type(v), k
    assert [n for n in os.listdir(tmp_path) if n != "m.json"] == []  # no temporary file left


def test_store_write_failure_leaves_old_file(tmp_path):
    path = str(tmp_path / "m.json")
    store.write_atomic(path, {"a": 1})
    with pytest.raises(ValueError):
        store.write_atomic(path, {"a": float("inf")})  # allow_nan=False
    with open(path) as f:
        assert json.load(f) == {"a": 1}
    assert os.listdir(tmp_path) == ["m.json"]


def test_store_object_writes_and_flushes(tmp_path):
    path = str(tmp_path / "m.json")
    docs = iter([{"n": 1}, {"n": 2}, {"n": 3}])
    s = store.Store(path, lambda: next(docs))
    s.write()
    assert json.load(open(path)) == {"n": 1} and not s.dirty
    s.next_write = float("inf")  # throttled: the change stays pending
    s.write_soon()
    assert s.dirty and json.load(open(path)) == {"n": 1}
    s.flush()
    assert not s.dirty and json.load(open(path)) == {"n": 2}
    s.flush()  # nothing pending: no write
    assert json.load(open(path)) == {"n": 2}


def test_store_without_path_writes_nothing(tmp_path):
    s = store.Store(None, lambda: pytest.fail("doc built without a path"))
    s.write_soon()
    s.flush()
    assert not s.dirty


def test_store_read_malformed(tmp_path):
    path = str(tmp_path / "bad.json")
    with open(path, "w") as f:
        f.write("{not json")
    with pytest.raises(ValueError):
        store.read(path)


# --------------------------------------------------------------------------
# fault injection

def _pattern(inj, n, cls="proto"):
    out = []
    for i in range(n):
        data = bytes([0xFD, 9, 0, 0, i & 0xFF, 1, 1, 47, 0, 0]) + bytes(11)
        out.append([d.hex() for d in inj.outgoing(data, cls, "MISSION_ACK", now=float(i))])
    return out


def _injector(seed, **kw):
    args = dict(drop=0.2, duplicate=0.2, reorder=0.2, corrupt=0.2, reorder_hold_ms=300.0)
    args.update(kw)
    return FaultInjector(seed, **args)


def test_fault_stream_takes_five_draws():
    a, b = FaultStream(42), FaultStream(42)
    a.draw()
    a.draw()
    for _ in range(10):
        b.rng.random()
    assert a.draw() == b.draw() and a.count == 3 and b.count == 1


def test_fault_injector_is_deterministic_given_seed():
    p1 = _pattern(_injector(7), 200)
    p2 = _pattern(_injector(7), 200)
    p3 = _pattern(_injector(8), 200)
    assert p1 == p2
    assert p1 != p3
    # every fault shows up at these rates
    flat = [len(x) for x in p1]
    assert 0 in flat and 2 in flat


def test_fault_injector_streams_are_independent():
    """Telemetry between protocol datagrams does not shift the protocol faults."""
    plain = _injector(3)
    mixed = _injector(3)
    want, got = [], []
    for i in range(100):
        data = bytes([0xFD, 9, 0, 0, i, 1, 1, 47, 0, 0]) + bytes(11)
        want.append(plain.outgoing(data, "proto", "X", now=0.0))
        for _ in range(i % 4):
            mixed.outgoing(b"\xfd" + bytes(20), "telemetry", "HEARTBEAT", now=0.0)
        got.append(mixed.outgoing(data, "proto", "X", now=0.0))
    assert got == want
    assert mixed.stats["tx_drop"] >= plain.stats["tx_drop"]


def test_fault_injector_seed_streams_in_and_out_separately():
    a, b = _injector(5), _injector(5)
    for i in range(20):
        b.incoming(bytes([0xFD, 9, 0, 0, i, 1, 1, 47, 0, 0]) + bytes(11), ("h", 1), now=0.0)
    assert _pattern(a, 50) == _pattern(b, 50)


def test_fault_injector_clean_link_passes_everything():
    inj = FaultInjector(0)
    data = b"\xfd\x01\x00\x00\x00\x01\x01\x00\x00\x00\x07\x00\x00"
    assert inj.outgoing(data, "proto", "X", now=0.0) == [data]
    assert inj.incoming(data, ("h", 1), now=0.0) == [(data, ("h", 1))]
    assert inj.next_due() is None
    assert all(v == 0 for v in inj.stats.values())


def test_fault_injector_drop_duplicate_corrupt():
    data = bytes([0xFD, 9, 0, 0, 0, 1, 1, 47, 0, 0]) + bytes(11)
    assert FaultInjector(1, drop=1.0).outgoing(data, "proto", "X", now=0.0) == []
    assert FaultInjector(1, duplicate=1.0).outgoing(data, "proto", "X", now=0.0) == [data, data]
    (bad,) = FaultInjector(1, corrupt=1.0).outgoing(data, "proto", "X", now=0.0)
    assert bad != data and bad[:10] == data[:10]
    stats = new_stats()
    FaultInjector(1, drop=1.0, stats=stats).incoming(data, ("h", 1), now=0.0)
    assert stats["rx_drop"] == 1


def test_fault_injector_reorder_holds_until_next_or_timeout():
    inj = FaultInjector(1, reorder=1.0, reorder_hold_ms=300.0)
    a, b = b"\xfd" + b"a" * 20, b"\xfd" + b"b" * 20
    assert inj.outgoing(a, "proto", "X", now=10.0) == []  # held back
    assert inj.next_due() == pytest.approx(10.3)
    assert inj.outgoing(b, "proto", "X", now=10.1) == [b, a]  # a goes out after the next one
    assert inj.next_due() is None
    c = b"\xfd" + b"c" * 20
    assert inj.outgoing(c, "proto", "X", now=11.0) == []
    assert inj.release_out(11.2) == []
    assert inj.release_out(11.3) == [c]  # or once --reorder-hold-ms has passed
    assert inj.stats["tx_reorder"] == 2
    # incoming: the held datagram is processed after the next one of its class
    inj = FaultInjector(1, reorder=1.0)
    first = bytes([0xFD, 9, 0, 0, 0, 1, 1, 47, 0, 0]) + bytes(11)
    second = bytes([0xFD, 9, 0, 0, 1, 1, 1, 47, 0, 0]) + bytes(11)
    assert inj.incoming(first, ("h", 1), now=0.0) == []
    assert inj.incoming(second, ("h", 2), now=0.0) == [(second, ("h", 2)), (first, ("h", 1))]
    assert inj.incoming(first, ("h", 1), now=1.0) == []
    assert inj.release_in(1.2) == []
    assert inj.release_in(1.3) == [(first, ("h", 1))]


def test_peek_msgid_and_class():
    v2 = bytes([0xFD, 9, 0, 0, 0, 1, 1, 0x2C, 0, 0])  # MISSION_COUNT (44)
    assert peek_msgid(v2) == 44 and incoming_class(v2) == "proto"
    hb = bytes([0xFD, 9, 0, 0, 0, 1, 1, 0, 0, 0])
    assert incoming_class(hb) == "background"
    assert peek_msgid(bytes([0xFE, 9, 0, 1, 1, 76])) == 76
    assert peek_msgid(b"\x00\x01") is None and incoming_class(b"") == "background"


def test_corrupt_datagram_short_and_v1():
    assert corrupt_datagram(b"\x01\x02", 0.5) == b"\xfe\xfd"
    v1 = bytes([0xFE, 2, 0, 1, 1, 0, 0xAA, 0xBB, 0xCC, 0xDD])
    bad = corrupt_datagram(v1, 0.0)
    assert bad[:6] == v1[:6] and bad[6] == 0xAA ^ 0xFF


# --------------------------------------------------------------------------
# mission items

def test_validate_order_and_flavours():
    nan = float("nan")
    assert validate(_item(1, frame=4), True) == mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    assert validate(_item(1, cmd=17), True) == mavlink.MAV_MISSION_UNSUPPORTED
    assert validate(_item(1, p=(0.0, nan, 0.0, 0.0)), True) == mavlink.MAV_MISSION_INVALID_PARAM2
    assert validate(_item(1, p=(0.0, 0.0, 0.0, nan)), True) is None  # yaw NaN is fine on a waypoint
    assert validate(_item(1, cmd=19, p=(1.0, 0.0, 0.0, nan)), True) == mavlink.MAV_MISSION_INVALID_PARAM4
    assert validate(_item(1, z=nan), True) == mavlink.MAV_MISSION_INVALID_PARAM7
    assert validate(_item(1, p=(nan, 0.0, 0.0, 0.0), z=nan), False) is None  # PX4 does not check NaN
    assert validate(_item(1, x=900000001), False) == mavlink.MAV_MISSION_INVALID_PARAM5_X
    assert validate(_item(1, y=-1800000001), True) == mavlink.MAV_MISSION_INVALID_PARAM6_Y
    assert validate(_item(1, frame=2, x=900000001), True) is None  # not a global frame
    assert validate(_item(1, cmd=178, frame=2, p=(1.0, 5.0, -1.0, 0.0)), True) is None


def test_item_from_float_rounds_and_flags_nan_position():
    class M:
        seq, frame, command, current, autocontinue = 1, 3, 16, 0, 1
        param1 = param2 = param3 = param4 = 0.0
        x, y, z, mission_type = 49.57300004, 11.02700006, 10.0, 0
    it, err = item_from_float(M)
    assert (it["x"], it["y"], err) == (495730000, 110270001, None)
    M.frame, M.x, M.y = 2, 12.6, -3.4
    it, err = item_from_float(M)
    assert (it["x"], it["y"], err) == (13, -3, None)
    M.frame, M.x, M.y = 0, float("nan"), float("nan")
    it, err = item_from_float(M)
    assert (it["x"], it["y"], err) == (0, 0, mavlink.MAV_MISSION_INVALID_PARAM5_X)


def test_home_item():
    it = home_item(*HOME)
    assert (it["seq"], it["frame"], it["command"], it["x"], it["y"], it["z"]) == \
        (0, 0, 16, 495730000, 110270000, 280.0)


def test_home_frame_round_trip():
    f = HomeFrame(*HOME)
    n, e = f.ll_to_ne(HOME[0] + 0.001, HOME[1] - 0.002)
    assert n == pytest.approx(111.32, abs=0.01) and e < 0
    lat, lon = f.ne_to_ll(n, e)
    assert lat == pytest.approx(HOME[0] + 0.001, abs=1e-12) and lon == pytest.approx(HOME[1] - 0.002, abs=1e-12)


# --------------------------------------------------------------------------
# codec and signing

def _codec(tmp_path, signed):
    stats = new_stats()
    lines = []
    keyfile = None
    if signed:
        keyfile = str(tmp_path / "key")
        with open(keyfile, "wb") as f:
            f.write(KEY)
    return Codec(1, 1, stats, lines.append, keyfile=keyfile), stats, lines


def test_codec_round_trip(tmp_path):
    c, stats, _ = _codec(tmp_path, signed=False)
    data = c.encode(c.mav.mission_count_encode(255, 190, 7, 0))
    mav, sink = _gcs()
    mav.robust_parsing = True
    m = mav.parse_char(data)
    assert m.get_type() == "MISSION_COUNT" and m.count == 7 and m.get_srcSystem() == 1
    gcs_data = _encode(mav, sink, mav.mission_request_list_encode(1, 1, 0)) * 2  # two messages, one datagram
    got = list(c.decode(gcs_data))
    assert [m.get_type() for m in got] == ["MISSION_REQUEST_LIST"] * 2


def test_codec_rejects_bad_crc(tmp_path):
    c, stats, lines = _codec(tmp_path, signed=False)
    mav, sink = _gcs()
    data = corrupt_datagram(_encode(mav, sink, mav.mission_request_list_encode(1, 1, 0)), 0.5)
    assert list(c.decode(data)) == []
    assert stats["rx_bad"] == 1 and "RX discarded bad data" in lines[-1]


def test_signing_accepts_good_rejects_unsigned_replay_and_wrong_key(tmp_path):
    c, stats, lines = _codec(tmp_path, signed=True)
    good, good_sink = _gcs(KEY, link_id=2)
    wrong, wrong_sink = _gcs(bytes(32), link_id=2)
    plain, plain_sink = _gcs()
    # a wrongly keyed packet first: it must not lock out the real GCS (same stream, later timestamp)
    wrong.signing.timestamp = good.signing.timestamp + 1000
    assert list(c.decode(_encode(wrong, wrong_sink, wrong.mission_request_list_encode(1, 1, 0)))) == []
    data = _encode(good, good_sink, good.mission_request_list_encode(1, 1, 0))
    (m,) = list(c.decode(data))
    assert m.get_signed() and m.get_link_id() == 2
    assert list(c.decode(data)) == []  # replay
    assert list(c.decode(_encode(plain, plain_sink, plain.mission_request_list_encode(1, 1, 0)))) == []
    assert stats["rx_sig_reject"] == 3
    assert sum("signing: REJECTED" in x for x in lines) == 3
    # what we send is signed with our link id
    out = c.encode(c.mav.heartbeat_encode(2, 3, 0, 0, 0))
    assert out[2] & 0x01 and len(out) == 10 + 9 + 2 + 13


def test_signing_key_must_be_32_bytes(tmp_path):
    keyfile = str(tmp_path / "short")
    with open(keyfile, "wb") as f:
        f.write(b"x" * 31)
    with pytest.raises(SystemExit, match="exactly 32 bytes, got 31"):
        Codec(1, 1, new_stats(), lambda s: None, keyfile=keyfile)
