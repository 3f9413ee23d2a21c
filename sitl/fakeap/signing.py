"""MAVLink 2 signing: the key setup (--require-signing, --signing-link-id) and
the incoming signature check."""

from __future__ import annotations

import hashlib
import struct
import time
from typing import Callable

from .defs import mavlink


def now_signing_timestamp() -> int:
    """MAVLink 2 signing timestamp: 10 us units since 2015-01-01."""
    return int(max(time.time() - 1420070400, 0) * 100_000)


class SigningMAVLink(mavlink.MAVLink):
    """pymavlink's MAVLink with one change to signature checking: a stream's
    last timestamp is only remembered once the signature verified (pymavlink
    stores it first, so a wrongly keyed sender could lock out the real GCS).
    The timestamp rules are otherwise pymavlink's: strictly increasing per
    (link id, system, component); a new stream at most 60 s behind us."""

    def check_signature(self, msgbuf, srcSystem, srcComponent):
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


def read_key(path: str) -> bytes:
    with open(path, "rb") as f:
        key = f.read()
    if len(key) != 32:
        raise SystemExit("--require-signing: key file must hold exactly 32 bytes, got %d" % len(key))
    return key


def enable_signing(mav: mavlink.MAVLink, key: bytes, link_id: int,
                   on_rejected: Callable[[int], None]) -> None:
    """Sign everything mav sends; unsigned or badly signed input is dropped
    (on_rejected(msgid) is told about each)."""
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.link_id = link_id
    mav.signing.timestamp = now_signing_timestamp()

    def _allow_unsigned(_mav, msgid: int) -> bool:
        on_rejected(msgid)
        return False
    mav.signing.allow_unsigned_callback = _allow_unsigned


def bump_timestamp(mav: mavlink.MAVLink) -> None:
    """Keep our signing timestamp at or above real time."""
    mav.signing.timestamp = max(mav.signing.timestamp, now_signing_timestamp())
