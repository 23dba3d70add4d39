"""Stops are stated in the mission items, never guessed from the scene (issue 15).

PX4 brakes a multicopter to a waypoint only when its hold (param 1) exceeds
FLT_EPSILON; with hold 0 it flies through. Every stop is written with a hold,
and every reader (simulator bridge, ``check``, ``show``) takes stops from the
items alone, so a ground station that truncates coordinates instead of
rounding them (MAVProxy's ``int(deg * 1e7)``) changes nothing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from missionplan.export.items import STOP_HOLD, MavItem, item_stops, mission_items
from missionplan.export.read import waypoints_from_items
from missionplan.simulate import flightplan_waypoints

FLT_EPSILON = float(np.finfo(np.float32).eps)


def _f32(v: float) -> float:
    return float(np.float32(v))


def _over_mavlink(items, truncate: bool) -> list:
    """Items as MISSION_ITEM_INT carries them: lat/lon integers of 1e-7 deg, params and z float32."""
    out = []
    for it in items:
        x, y = it.x, it.y
        if it.positional:
            q = (lambda d: math.trunc(d * 1e7)) if truncate else (lambda d: round(d * 1e7))
            x, y = q(x) / 1e7, q(y) / 1e7
        out.append(MavItem(it.command, it.frame, tuple(_f32(p) for p in it.params), x, y, _f32(it.z),
                           it.autocontinue))
    return out


def test_zero_hold_stop_is_written_as_a_hold_px4_brakes_for(build_mission):
    """hold_time 0: every stop's param 1 survives float32 above FLT_EPSILON; pass-throughs stay 0."""
    m = build_mission()
    m = type(m)(**{**m.__dict__, "hold": np.zeros(len(m))})
    wps = [it for it in mission_items(m) if it.command == 16]
    p1 = np.array([_f32(w.params[0]) for w in wps])
    assert np.all(p1[m.stop] > FLT_EPSILON) and np.all(p1[~m.stop] == 0.0)
    assert np.all(p1[m.stop] == _f32(STOP_HOLD))
    stop, linger = item_stops(p1)
    assert np.array_equal(stop, m.stop)
    assert np.all(linger == 0.0), "a hold_time-0 stop must not linger"


def test_item_stops_reads_holds():
    """param 1 alone: 0 / NaN fly through, tiny holds stop without lingering, real holds linger."""
    stop, linger = item_stops([0.0, math.nan, 1e-8, _f32(STOP_HOLD), 0.5, _f32(1.5)])
    assert stop.tolist() == [False, False, False, True, True, True]
    assert linger.tolist() == [0.0, 0.0, 0.0, 0.0, 0.5, 1.5]


def test_readers_never_match_stops_by_distance(tiny_scene):
    """A hold-0 waypoint exactly on an inspection point flies through; a held one far away stops."""
    from missionplan.verify.check import _from_flight_plan

    from missionplan.geometry.geodesy import enu_to_geodetic

    on_point = np.asarray(tiny_scene.points[0], float)
    far = on_point + np.array([0.0, 0.0, 3.0])
    lat, lon, alt = enu_to_geodetic(np.vstack([tiny_scene.start, on_point, far]), tiny_scene.origin)
    rel = lambda p: float(p[2] - tiny_scene.start[2])  # noqa: E731
    items = [MavItem(22, 3, (0, 0, 0, 0), lat[0], lon[0], 3.0),
             MavItem(178, 2, (1, 1.0, -1, 0)),
             MavItem(16, 3, (0.0, 0.3, 0, 0), lat[1], lon[1], rel(on_point)),
             MavItem(16, 3, (2.0, 0.3, 0, 0), lat[2], lon[2], rel(far)),
             MavItem(21, 3, (0, 0, 0, 0), lat[0], lon[0], 0.0)]
    fp = waypoints_from_items(items, (float(lat[0]), float(lon[0]), float(alt[0])), tiny_scene.origin)
    for scene in (None, tiny_scene):
        _, wps, _ = flightplan_waypoints(fp, scene)
        assert [w.stop for w in wps if w.kind == "waypoint"] == [False, True]
        assert [w.hold for w in wps if w.kind == "waypoint"] == [0.0, 2.0]
    flown = _from_flight_plan(fp, tiny_scene)
    assert flown.stops.tolist() == [False, False, False, True, False]


@pytest.fixture(scope="module")
def bridge_items(bridge_scene):
    from missionplan.mission import from_plan
    from missionplan.planning import plan

    mission = from_plan(plan(bridge_scene))
    return mission, mission_items(mission)


def test_truncating_client_gives_the_same_180_stops_and_flight_time(bridge_scene, bridge_items):
    """The bridge mission quantised as MAVProxy does (truncation) and as MAVSDK does (rounding):
    the same 180 stops, with or without the scene, and flight times within 0.25 s of each other and of
    the mission flown in process (the tolerance argued in docs/mavlink.md)."""
    import sitl

    from missionplan.export.items import home_position
    from missionplan.simulate import fly_mission

    mission, items = bridge_items
    assert int(mission.stop.sum()) == 180
    home = home_position(mission)
    times = {}
    for name, trunc in (("rounded", False), ("truncated", True)):
        fp = waypoints_from_items(_over_mavlink(items, trunc), home, bridge_scene.origin)
        for scene in (None, bridge_scene):
            start, wps, speed = flightplan_waypoints(fp, scene)
            stops = [w for w in wps if w.kind == "waypoint" and w.stop]
            assert len(stops) == 180, f"{name}, scene={scene is not None}: {len(stops)} stops"
            assert all(w.hold == 0.0 for w in stops)
        times[name] = sitl.fly(sitl.QuadrotorParams(), start, wps, speed).total_time
    ref = fly_mission(mission).total_time
    print(f"flight time: in process {ref:.2f} s, rounded {times['rounded']:.2f} s, truncated {times['truncated']:.2f} s")
    assert times["truncated"] == pytest.approx(times["rounded"], abs=0.25)
    assert times["rounded"] == pytest.approx(ref, abs=0.25)
