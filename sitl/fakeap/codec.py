"""Encoding and decoding MAVLink messages, one whole datagram at a time.

A pymavlink ``MAVLink`` object (with our signature check) is used only to
encode and decode; socket I/O is ``net.Link``'s, so faults act on whole
datagrams.
"""

from __future__ import annotations

from typing import Dict, Iterator, List, Optional

from .defs import mavlink
from .signing import SigningMAVLink, bump_timestamp, enable_signing, read_key


class _Sink:
    """The file pymavlink's encoder writes to."""

    def __init__(self):
        self.chunks: List[bytes] = []

    def write(self, data):
        self.chunks.append(bytes(data))

    def take(self) -> bytes:
        data = b"".join(self.chunks)
        self.chunks = []
        return data


class Codec:
    def __init__(self, sysid: int, compid: int, stats: Dict[str, int], log,
                 keyfile: Optional[str] = None, link_id: int = 0):
        self.stats = stats
        self.log = log
        self.sink = _Sink()
        self.mav = SigningMAVLink(self.sink, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.signing = False
        if keyfile:
            enable_signing(self.mav, read_key(keyfile), link_id, self._rejected)
            self.signing = True

    def _rejected(self, msgid: int) -> None:
        self.stats["rx_sig_reject"] += 1
        self.log("signing: REJECTED incoming msgid=%d (unsigned or bad signature)" % msgid)

    def encode(self, msg) -> bytes:
        if self.signing:
            bump_timestamp(self.mav)
        self.mav.send(msg)
        return self.sink.take()

    def _reset_parser(self) -> None:
        self.mav.buf = bytearray()
        self.mav.buf_index = 0
        self.mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        self.mav.have_prefix_error = False

    def decode(self, data: bytes) -> Iterator:
        """The valid messages of one datagram, in order (bad data and, with
        signing, unsigned messages are logged and skipped)."""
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
            yield m
