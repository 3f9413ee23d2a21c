"""The mission protocol, vehicle side: upload (MISSION_COUNT, requests with
timeouts and retries, --legacy, --max-items), download, clear, and the stored
mission itself (ArduPilot keeps home as item 0 and writes uploads in place;
PX4 swaps the mission in at the final ACK)."""

from __future__ import annotations

import math
import os
import time
from typing import Any, Dict, List, Optional, Tuple

from . import store
from .defs import (GLOBAL_FRAMES, NAN_PARAM4_OK, NAV_COMMANDS, POSITION_COMMANDS, SUPPORTED_COMMANDS,
                   SUPPORTED_FRAMES, mavlink)

# how long after the final ACK a repeated last item gets the ACCEPTED ACK again
REACK_WINDOW = 10.0


def home_item(lat: float, lon: float, alt: float) -> Dict[str, Any]:
    """ArduPilot's item 0."""
    return {
        "seq": 0, "frame": 0, "command": 16, "current": 0, "autocontinue": 1,
        "param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0,
        "x": int(round(lat * 1e7)), "y": int(round(lon * 1e7)),
        "z": float(alt), "mission_type": 0,
    }


def item_from_int(m) -> Dict[str, Any]:
    """A stored item from a MISSION_ITEM_INT."""
    return {
        "seq": m.seq, "frame": m.frame, "command": m.command, "current": m.current,
        "autocontinue": m.autocontinue, "param1": m.param1, "param2": m.param2,
        "param3": m.param3, "param4": m.param4, "x": int(m.x), "y": int(m.y),
        "z": m.z, "mission_type": getattr(m, "mission_type", 0),
    }


def item_from_float(m) -> Tuple[Dict[str, Any], Optional[int]]:
    """A stored item from a float MISSION_ITEM (lat/lon x 1e7, rounded, in the
    global frames) and the MAV_MISSION_RESULT of a non-finite position, if any."""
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
    return item, err


def validate(it: Dict[str, Any], is_ap: bool) -> Optional[int]:
    """The MAV_MISSION_RESULT rejecting an uploaded item, or None (checks in README order)."""
    if it["frame"] not in SUPPORTED_FRAMES:
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    cmd = it["command"]
    if cmd not in SUPPORTED_COMMANDS:
        return mavlink.MAV_MISSION_UNSUPPORTED
    if is_ap:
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


class MissionServer:
    """Owns the stored mission (``mission``, a list of item dicts) and the
    transfer state.  ``v`` is the vehicle: log, send, args, store, runner."""

    def __init__(self, v):
        self.v = v
        self.log = v.log
        self.args = v.args
        self.is_ap = v.is_ap
        self.mission: List[Dict[str, Any]] = []
        if self.is_ap:
            self.mission = [self.home_item()]
        self.uploads_completed = 0
        self.clears = 0
        self.cancels_injected = 0
        a = v.args
        if a.load_store and a.store and os.path.exists(a.store):
            self._load_store(a.store)
        self.upload: Optional[Dict[str, Any]] = None
        self.last_upload_done: Optional[Tuple[int, float]] = None  # (count, wall)
        self.download_gcs: Optional[Tuple[int, int]] = None

    def handlers(self):
        return {
            "MISSION_COUNT": self.on_MISSION_COUNT,
            "MISSION_ITEM_INT": self.on_MISSION_ITEM_INT,
            "MISSION_ITEM": self.on_MISSION_ITEM,
            "MISSION_REQUEST_LIST": self.on_MISSION_REQUEST_LIST,
            "MISSION_REQUEST_INT": self.on_MISSION_REQUEST_INT,
            "MISSION_REQUEST": self.on_MISSION_REQUEST,
            "MISSION_ACK": self.on_MISSION_ACK,
            "MISSION_CLEAR_ALL": self.on_MISSION_CLEAR_ALL,
            "MISSION_SET_CURRENT": self.on_MISSION_SET_CURRENT,
        }

    # ------------------------------------------------------------------ stored mission
    def home_item(self) -> Dict[str, Any]:
        return home_item(*self.v.home)

    def store_doc(self) -> Dict[str, Any]:
        return store.make_doc(self.v.flavor, self.mission, self.uploads_completed, self.clears, self.v.home)

    def _load_store(self, path: str) -> None:
        try:
            items, doc = store.read(path)
            if self.is_ap:
                items = [self.home_item()] + items[1:]
            self.mission = items
            self.uploads_completed = int(doc.get("uploads_completed", 0))
            self.log("loaded %d items from store %s" % (len(items), path))
        except (OSError, ValueError, KeyError, TypeError) as e:
            self.log("could not load store %s: %s" % (path, e))

    def mission_count(self) -> int:
        return len(self.mission)

    def set_mission(self, items: List[Dict[str, Any]]) -> None:
        self.mission = items
        self.v.runner.mission_changed()

    def _empty_mission(self) -> List[Dict[str, Any]]:
        return [self.home_item()] if self.is_ap else []

    def ack(self, src, result: int, mission_type: int = 0) -> None:
        self.v.send(self.v.mav.mission_ack_encode(src[0], src[1], result, mission_type))

    # ------------------------------------------------------------------ upload
    def on_MISSION_COUNT(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.log("upload of mission_type %d unsupported" % mt)
            self.ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        if self.upload is not None:
            self.log("new MISSION_COUNT during upload: restarting transfer")
            self._end_upload()
        count = m.count
        if count > self.args.max_items:
            self.log("upload rejected: count %d > max-items %d" % (count, self.args.max_items))
            self.ack(src, mavlink.MAV_MISSION_NO_SPACE)
            return
        if count == 0:
            self.log("upload of 0 items: mission cleared")
            self.set_mission(self._empty_mission())
            self.uploads_completed += 1
            self.v.store.write()
            self.last_upload_done = (0, time.monotonic())
            self.ack(src, mavlink.MAV_MISSION_ACCEPTED)
            return
        self.upload = {"count": count, "expected": 0, "gcs": src, "items": [],
                       "last_req": 0.0, "retries": 0}
        self.last_upload_done = None
        if self.is_ap:
            # ArduPilot truncates at MISSION_COUNT and then writes items in place.
            keep = max(1, min(len(self.mission), count))
            if keep < len(self.mission):
                self.mission = self.mission[:keep]
                self.v.runner.mission_changed()
                self.v.store.write()
        self.log("upload started: %d items from %d/%d" % (count, src[0], src[1]))
        self._request_item()

    def _end_upload(self) -> None:
        self.upload = None
        self.v.store.flush()

    def _request_item(self, retry: bool = False) -> None:
        up = self.upload
        if up is None:
            return
        gcs = up["gcs"]
        seq = up["expected"]
        mav = self.v.mav
        if self.args.legacy:
            msg = mav.mission_request_encode(gcs[0], gcs[1], seq, 0)
        else:
            msg = mav.mission_request_int_encode(gcs[0], gcs[1], seq, 0)
        if retry:
            self.log("upload: re-request %d (retry %d/%d)" % (seq, up["retries"], self.args.request_retries))
        self.v.send(msg)
        up["last_req"] = time.monotonic()

    def on_MISSION_ITEM_INT(self, m, src) -> None:
        self._on_item(item_from_int(m), src, None)

    def on_MISSION_ITEM(self, m, src) -> None:
        item, err = item_from_float(m)
        self._on_item(item, src, err)

    def _on_item(self, it: Dict[str, Any], src, pre_err: Optional[int]) -> None:
        mt = it["mission_type"]
        if mt != 0:
            self.log("item for mission_type %d unsupported" % mt)
            self.ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        up = self.upload
        if up is None:
            done = self.last_upload_done
            if done is not None and done[0] > 0 and it["seq"] == done[0] - 1 \
                    and time.monotonic() - done[1] < REACK_WINDOW:
                self.log("last item %d received again after completion: re-sending ACCEPTED" % it["seq"])
                self.ack(src, mavlink.MAV_MISSION_ACCEPTED)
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
                self.ack(src, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            else:
                self.log("upload: item %d out of sequence (expecting %d): ignored, re-request" % (seq, exp))
            self._request_item()
            return
        err = pre_err if pre_err is not None else validate(it, self.is_ap)
        if err is not None:
            name = mavlink.enums["MAV_MISSION_RESULT"][err].name
            self.log("upload: item %d rejected: %s (cmd %d frame %d); transfer ended" % (
                seq, name, it["command"], it["frame"]))
            self._end_upload()
            self.ack(src, err)
            return
        self._accept_item(up, it, src)

    def _accept_item(self, up: Dict[str, Any], it: Dict[str, Any], src) -> None:
        seq = it["seq"]
        up["retries"] = 0
        if self.is_ap:
            if seq == 0:
                pass  # accepted but the vehicle keeps its own home as item 0
            elif seq < len(self.mission):
                self.mission[seq] = it
            else:
                self.mission.append(it)
            self.v.runner.mission_changed()
            self.v.store.write_soon()
        else:
            up["items"].append(it)
        up["expected"] = seq + 1
        a = self.args
        if a.cancel_at is not None and up["expected"] == a.cancel_at < up["count"] \
                and self.cancels_injected < a.cancel_times:
            self.cancels_injected += 1
            self.log("upload: --cancel-at %d: transfer cancelled (%d/%d)" % (
                a.cancel_at, self.cancels_injected, a.cancel_times))
            self._end_upload()
            self.ack(src, mavlink.MAV_MISSION_OPERATION_CANCELLED)
            return
        if up["expected"] >= up["count"]:
            if not self.is_ap:
                self.set_mission(up["items"])
            self.uploads_completed += 1
            self.v.store.write()
            self._end_upload()
            self.last_upload_done = (up["count"], time.monotonic())
            self.log("upload complete: %d items (uploads_completed=%d)" % (up["count"], self.uploads_completed))
            self.ack(src, mavlink.MAV_MISSION_ACCEPTED)
        else:
            self._request_item()

    def timer(self, now: float) -> None:
        """Re-request an unanswered item after --request-timeout; give up after --request-retries."""
        up = self.upload
        if up is None or now - up["last_req"] < self.args.request_timeout:
            return
        if up["retries"] >= self.args.request_retries:
            self.log("upload: no answer for item %d after %d retries: transfer aborted" % (
                up["expected"], up["retries"]))
            self._end_upload()
            self.ack(up["gcs"], mavlink.MAV_MISSION_OPERATION_CANCELLED)
            return
        up["retries"] += 1
        self._request_item(retry=True)

    def next_wake(self) -> Optional[float]:
        if self.upload is None:
            return None
        return self.upload["last_req"] + self.args.request_timeout

    # ------------------------------------------------------------------ download / clear
    def on_MISSION_REQUEST_LIST(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        if self.upload is not None:
            self.log("download requested during upload: upload cancelled")
            self._end_upload()
        self.download_gcs = src
        self.log("download: sending count %d" % self.mission_count())
        self.v.send(self.v.mav.mission_count_encode(src[0], src[1], self.mission_count(), 0))

    def _send_item(self, seq: int, src, as_int: bool) -> None:
        mt = 0
        if seq >= len(self.mission):
            self.log("download: item %d requested but count is %d" % (seq, len(self.mission)))
            self.ack(src, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        it = self.mission[seq]
        mav = self.v.mav
        if as_int:
            msg = mav.mission_item_int_encode(
                src[0], src[1], seq, it["frame"], it["command"], it["current"], it["autocontinue"],
                it["param1"], it["param2"], it["param3"], it["param4"], it["x"], it["y"], it["z"], mt)
        else:
            if it["frame"] in GLOBAL_FRAMES:
                x, y = it["x"] / 1e7, it["y"] / 1e7
            else:
                x, y = float(it["x"]), float(it["y"])
            msg = mav.mission_item_encode(
                src[0], src[1], seq, it["frame"], it["command"], it["current"], it["autocontinue"],
                it["param1"], it["param2"], it["param3"], it["param4"], x, y, it["z"], mt)
        self.v.send(msg)

    def on_MISSION_REQUEST_INT(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        self._send_item(m.seq, src, True)

    def on_MISSION_REQUEST(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt != 0:
            self.ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        self._send_item(m.seq, src, False)

    def on_MISSION_ACK(self, m, src) -> None:
        if self.download_gcs is not None:
            self.log("download finished, GCS ack type %d" % m.type)
            self.download_gcs = None

    def on_MISSION_CLEAR_ALL(self, m, src) -> None:
        mt = getattr(m, "mission_type", 0)
        if mt not in (0, mavlink.MAV_MISSION_TYPE_ALL):
            self.ack(src, mavlink.MAV_MISSION_UNSUPPORTED, mt)
            return
        if self.upload is not None:
            self.log("clear during upload: upload cancelled")
            self._end_upload()
        self.set_mission(self._empty_mission())
        self.clears += 1
        self.v.store.write()
        self.log("mission cleared")
        self.ack(src, mavlink.MAV_MISSION_ACCEPTED, mt)

    def on_MISSION_SET_CURRENT(self, m, src) -> None:
        self.v.runner.set_current_cmd(m.seq)
