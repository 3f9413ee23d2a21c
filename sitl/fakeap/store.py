"""The JSON mirror of the stored mission (--store FILE, --load-store).

Written atomically (temporary file in the same directory, then rename).  NaN
params / z are written as null and read back as NaN.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time
from typing import Any, Callable, Dict, List, Tuple

FLOAT_FIELDS = ("param1", "param2", "param3", "param4", "z")


def _fmt_float(v: float) -> Any:
    return None if (v is None or not math.isfinite(v)) else float(v)


def make_doc(flavor: str, mission: List[Dict[str, Any]], uploads_completed: int, clears: int,
             home: Tuple[float, float, float]) -> Dict[str, Any]:
    """The store document (see sitl/README.md) of a mission."""
    items = []
    for it in mission:
        d = dict(it)
        for k in FLOAT_FIELDS:
            d[k] = _fmt_float(d[k])
        items.append(d)
    return {
        "flavor": flavor,
        "count": len(mission),
        "items": items,
        "uploads_completed": uploads_completed,
        "clears": clears,
        "home": {"lat": home[0], "lon": home[1], "alt": home[2]},
    }


def write_atomic(path: str, doc: Dict[str, Any]) -> None:
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".store-", suffix=".tmp", dir=d)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(doc, f, indent=1, allow_nan=False)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def read(path: str) -> Tuple[List[Dict[str, Any]], Dict[str, Any]]:
    """(items with NaN restored, the whole document) of a store file.  Raises
    OSError, ValueError, KeyError or TypeError on a missing or malformed file."""
    with open(path) as f:
        doc = json.load(f)
    items = []
    for it in doc.get("items", []):
        d = dict(it)
        for k in FLOAT_FIELDS:
            d[k] = float("nan") if d.get(k) is None else float(d[k])
        items.append(d)
    return items, doc


class Store:
    """Writes make_doc() to path (nothing without a path).  write_soon() is
    the throttled per-item write of an ArduPilot upload: done at once unless
    writes are piling up (large missions), then at most every
    max(0.1 s, 5 x write time); flush() writes what is pending."""

    def __init__(self, path, make_doc: Callable[[], Dict[str, Any]]):
        self.path = path
        self.make_doc = make_doc
        self.dirty = False
        self.next_write = 0.0

    def write_soon(self) -> None:
        self.dirty = True
        if time.monotonic() >= self.next_write:
            self.write()

    def flush(self) -> None:
        if self.dirty:
            self.write()

    def write(self) -> None:
        self.dirty = False
        if not self.path:
            return
        t_start = time.monotonic()
        write_atomic(self.path, self.make_doc())
        took = time.monotonic() - t_start
        self.next_write = time.monotonic() + (0.0 if took < 0.002 else max(0.1, 5 * took))
