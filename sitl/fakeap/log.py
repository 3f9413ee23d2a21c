"""The protocol log: one flushed line per event, with wall and simulated time."""

from __future__ import annotations

import time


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
