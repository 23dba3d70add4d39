"""The bridge mission uploaded over MAVLink by a client that truncates coordinates (as MAVProxy's
``int(deg * 1e7)`` does) instead of rounding them: the vehicle flies the same 180 stops, in the same
time (issue 15). Stops come from the items (a hold in param 1), never from distances to the scene.
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from tests.mavlink.common import start_vehicle_thread
from tests.mavlink.test_protocol import Client

pytestmark = pytest.mark.timeout(180)


def _wire(items, truncate: bool) -> list:
    q = (lambda d: math.trunc(d * 1e7)) if truncate else (lambda d: round(d * 1e7))
    out = []
    for it in items:
        x, y = (q(it.x), q(it.y)) if it.positional else (int(it.x), int(it.y))
        out.append((it.frame, it.command, int(it.autocontinue), *it.params, x, y, it.z))
    return out


def test_truncating_client_same_stops_and_flight_time(bridge_scene):
    import sitl

    from missionplan.export.items import mission_items
    from missionplan.mission import from_plan
    from missionplan.planning import plan

    items = mission_items(from_plan(plan(bridge_scene)))
    c = Client(wait=False)  # bound before the vehicle starts sending to it
    v, stop = start_vehicle_thread(outs=[f"udpout://127.0.0.1:{c.port}"], scene=bridge_scene, sim=sitl, speedup=1)
    times = {}
    try:
        c.wait_heartbeat()
        for name, trunc in (("rounded", False), ("truncated", True)):
            assert c.send_items(_wire(items, trunc)).type == mavlink.MAV_MISSION_ACCEPTED
            onboard = v._build_plan(list(v.mission))  # what the vehicle flies from what it stored
            stops = [w for w in onboard.waypoints if w.kind == "waypoint" and w.stop]
            assert len(stops) == 180, f"{name}: {len(stops)} stops"
            times[name] = sitl.fly(v.params, v.start, onboard.waypoints, onboard.speed).total_time
        c.close()
    finally:
        stop.set()
        v._thread.join(5)
    print(f"vehicle flight time: rounded {times['rounded']:.2f} s, truncated {times['truncated']:.2f} s")
    assert times["truncated"] == pytest.approx(times["rounded"], abs=0.25)
