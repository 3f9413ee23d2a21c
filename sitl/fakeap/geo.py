"""Small vector helpers (N, E, D tuples) and the local frame around home."""

from __future__ import annotations

import math
from typing import Tuple

EARTH_RADIUS = 6378137.0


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


class HomeFrame:
    """Flat-earth NED metres around home (lat/lon degrees, alt metres AMSL)."""

    def __init__(self, lat: float, lon: float, alt: float):
        self.lat, self.lon, self.alt = lat, lon, alt
        self.cos_lat0 = math.cos(math.radians(lat))

    def ll_to_ne(self, lat: float, lon: float) -> Tuple[float, float]:
        n = math.radians(lat - self.lat) * EARTH_RADIUS
        e = math.radians(lon - self.lon) * EARTH_RADIUS * self.cos_lat0
        return n, e

    def ne_to_ll(self, n: float, e: float) -> Tuple[float, float]:
        lat = self.lat + math.degrees(n / EARTH_RADIUS)
        lon = self.lon + math.degrees(e / (EARTH_RADIUS * self.cos_lat0))
        return lat, lon
