#!/usr/bin/env python3
"""Fake MAVLink 2 autopilot (ArduPilot or PX4 flavour) for integration tests.

It speaks the MAVLink mission protocol (upload / download / clear) over UDP,
with seeded fault injection on whole datagrams, optional MAVLink 2 signing,
a JSON "store" of the accepted mission, and a copter-like kinematic flight
simulation that can fly the stored mission at an adjustable speed-up.

This file is the entry point (command line and main); the autopilot itself is
the ``fakeap`` package next to it (one job per module, see
``fakeap/__init__.py`` and sitl/README.md).

Run ``fake_autopilot.py --help`` for the command line.  Once the socket is
bound the script prints ``READY <port>`` on stdout.  Everything else (the
protocol log) goes to stderr, or to ``--log FILE``.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from typing import Tuple

_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:  # fakeap/ lives next to this script
    sys.path.insert(0, _HERE)

from fakeap.defs import FLAVOR_ARDUPILOT, FLAVOR_PX4  # noqa: E402
from fakeap.log import Log  # noqa: E402
from fakeap.vehicle import Vehicle  # noqa: E402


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
    p.add_argument("--refuse-arming", action="store_true",
                   help="answer every arm command MAV_RESULT_DENIED (pre-arm checks failing)")
    p.add_argument("--cancel-at", type=int, default=None, metavar="ITEM",
                   help="upload: end the transfer with MISSION_ACK(OPERATION_CANCELLED) when item ITEM "
                        "is due, as the vehicle's own timeouts would (the first --cancel-times uploads)")
    p.add_argument("--cancel-times", type=int, default=1, metavar="K",
                   help="with --cancel-at: how many upload attempts are cancelled")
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
    ap = Vehicle(args, log)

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
