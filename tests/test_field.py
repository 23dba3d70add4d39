"""Field-ready pieces: flight-time estimate, gimbal aiming, optimal battery sorties."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from missionplan.verify.check import check_mission
from missionplan.sorties.split import DEPOT, SortieError, split_sorties
from missionplan.mission.estimate import (STOP_OVERHEAD, estimate_flight_time, path_flight_time, path_headings,
                                          rest_to_rest_time)
from missionplan.mission.camera import apply_camera, gimbal_pitch_for
from missionplan.mission import Mission
from missionplan.scene import Camera, parse_scene


def line_scene(k=8, **vehicle):
    """k points on a row 4 m apart, 10 m east of start, no obstacles."""
    pts = [[10.0 + 4.0 * i, (i % 2) * 3.0, 2.0] for i in range(k)]
    return parse_scene({"missionplan": 1, "start": [0, 0, 0], "ground": 0.0,
                        "origin": {"lat": 45.0, "lon": 9.0, "alt": 100.0},
                        "vehicle": {"max_speed": 2.0, "hold_time": 3.0, **vehicle},
                        "inspection_points": pts})


def straight_leg(scene):
    calls = []

    def leg(a, b):
        calls.append((a, b))
        pa = scene.depot if a == DEPOT else scene.points[a]
        pb = scene.depot if b == DEPOT else scene.points[b]
        return np.array([pa, (np.asarray(pa) + pb) / 2, pb])  # a transit vertex in the middle

    leg.calls = calls
    return leg


def tour_path(scene, order):
    pts = [scene.depot] + [scene.points[i] for i in order] + [scene.depot]
    return np.array(pts), np.array([-1, *order, -1])


def sortie_polyline(scene, s):
    return np.vstack([scene.start, s.path, scene.start]), np.concatenate([[False], s.path_point >= 0, [False]])


def test_rest_to_rest_profile():
    """Trapezoid when long enough to reach speed, triangle otherwise."""
    assert float(rest_to_rest_time(10.0, 2.0, 1.0)) == pytest.approx(10 / 2 + 2)
    assert float(rest_to_rest_time(1.0, 2.0, 1.0)) == pytest.approx(2.0)  # 2 * sqrt(1 / 1)


def test_estimate_counts_climb_legs_holds_descent():
    """Climb, two stops with holds and settling, pass-through vertex, descent: each term adds up."""
    s = line_scene(hold_time=5.0)
    v = s.vehicle
    line = [[0, 0, 0], [0, 0, 1], [5, 0, 1], [10, 0, 1], [10, 4, 1], [0, 0, 1], [0, 0, 0]]
    stops = [0, 0, 0, 1, 1, 0, 0]
    # paper model: flown at its 1.1 m/s bound; climb and descent h / v + 0.81 s and + 0.32 s (measured),
    # each horizontal stop leg L / v + 1.06 s, the last stretch (to the top of the descent) L / v
    v11 = 1.1
    expect = (1 / v11 + 0.81) + (10 / v11 + STOP_OVERHEAD) + (4 / v11 + STOP_OVERHEAD) + np.hypot(10, 4) / v11 \
        + 2 * 5.0 + (1 / v11 + 0.32)
    assert estimate_flight_time(line, stops, v) == pytest.approx(float(expect))


def test_gimbal_auto_aims_at_nearest_obstacle_point():
    """auto: pitch down toward a box below and beside; fixed: the number; transit: NaN."""
    # start 1 m below the box: without `ground` the ground is the start's plane, and (2, 0, 0.5) is above it
    scene = parse_scene({"missionplan": 1, "start": [0, 0, -1], "camera": {"gimbal_pitch": "auto"},
                         "obstacles": [{"box": {"min": [3, -1, 0], "max": [4, 1, 1]}}],
                         "inspection_points": [[0, 0, 4], [2, 0, 0.5]]})
    m = type("M", (), {"positions": np.array([[0, 0, 4.0], [1, 5, 3], [2, 0, 0.5]]),
                       "stop": np.array([True, False, True])})
    pitch = gimbal_pitch_for(m, scene)
    assert pitch[0] == pytest.approx(-45.0)  # nearest point (3, 0, 1): 3 m out, 3 m down
    assert np.isnan(pitch[1])
    assert pitch[2] == pytest.approx(0.0)  # level with the face 1 m away
    fixed = dataclasses.replace(scene, camera=Camera(gimbal_pitch=-30.0))
    assert gimbal_pitch_for(m, fixed)[[0, 2]].tolist() == [-30.0, -30.0]


def test_apply_camera_sets_items(tiny_scene):
    """With a camera, the exported mission has a gimbal item before and a photo after each stop."""
    from missionplan.export.items import DO_GIMBAL_MANAGER_PITCHYAW, IMAGE_START_CAPTURE, NAV_WAYPOINT, mission_items

    from test_check import hand_mission

    s = dataclasses.replace(tiny_scene, camera=Camera(trigger=True))
    m = apply_camera(hand_mission(tiny_scene), s)
    cmds = [it.command for it in mission_items(m)]
    n_stop = int(m.stop.sum())
    assert cmds.count(DO_GIMBAL_MANAGER_PITCHYAW) == n_stop and cmds.count(IMAGE_START_CAPTURE) == n_stop
    for k, c in enumerate(cmds):
        if c == DO_GIMBAL_MANAGER_PITCHYAW:
            assert cmds[k + 1] == NAV_WAYPOINT and cmds[k + 2] == IMAGE_START_CAPTURE
    assert apply_camera(m, tiny_scene) is m  # no camera section: unchanged


def test_tour_that_fits_is_one_sortie_without_leg_calls():
    """Unlimited battery: the tour itself comes back, and no leg is planned."""
    s = line_scene()
    path, pp = tour_path(s, list(range(8)))
    leg = straight_leg(s)
    (only,) = split_sorties(path, pp, s, leg)
    assert np.array_equal(only.path, path) and only.reason == "last" and not leg.calls
    assert only.time == pytest.approx(path_flight_time(s, only.path, only.path_point))


def _brute_force(scene, order, leg):
    """Least total time over all 2^(k-1) splits of the order, by the estimate on assembled polylines."""
    k = len(order)
    best = (np.inf, None)
    for mask in itertools.product([0, 1], repeat=k - 1):
        cuts = [0] + [i + 1 for i in range(k - 1) if mask[i]] + [k]
        total, ok = 0.0, True
        for a, b in zip(cuts, cuts[1:]):
            run = order[a:b]
            pieces = [leg(DEPOT, run[0])[:-1]]
            for x, y in zip(run, run[1:]):
                pieces.append(np.array([scene.points[x]]))
            pieces.append(np.array([scene.points[run[-1]]]))
            pieces.append(leg(run[-1], DEPOT)[1:])
            sp = np.vstack(pieces)
            label = np.array([next((i for i in run if np.allclose(p, scene.points[i])), -1) for p in sp])
            t = path_flight_time(scene, sp, label)
            ok &= t <= scene.vehicle.max_flight_time
            total += t
        if ok and total < best[0]:
            best = (total, cuts)
    return best


def test_split_is_optimal_feasible_and_covers_every_point_once():
    """Against brute force over every split: same total time; each sortie within the battery."""
    s = line_scene(k=8, max_flight_time=100.0)
    order = [0, 2, 4, 6, 7, 5, 3, 1]
    # The tour's own legs are straight here, so the brute force (straight legs) sees the same costs.
    pts = [s.depot]
    pp = [-1]
    for a, b in zip([DEPOT] + order, order + [DEPOT]):
        seg = straight_leg(s)(a, b)
        pts.extend(seg[1:])
        pp.extend([-1] * (len(seg) - 2) + [b])
    path, pp = np.array(pts), np.array(pp)
    sorties = split_sorties(path, pp, s, straight_leg(s))
    assert len(sorties) >= 2
    got = sorted(np.concatenate([x.order for x in sorties]).tolist())
    assert got == list(range(8))
    assert np.concatenate([x.order for x in sorties]).tolist() == order  # route first: the order kept
    for x in sorties:
        assert x.time == pytest.approx(path_flight_time(s, x.path, x.path_point))
        assert x.time <= 100.0
        assert np.allclose(x.path[0], s.depot) and np.allclose(x.path[-1], s.depot)
    assert [x.reason for x in sorties][-1] == "last"
    assert all(x.reason in ("max_flight_time", "shorter total") for x in sorties[:-1])
    best, _ = _brute_force(s, order, straight_leg(s))
    assert sum(x.time for x in sorties) == pytest.approx(best)


@pytest.mark.parametrize("model", ["paper", "px4"])
def test_sortie_mission_passes_check_with_the_same_time(model):
    """A sortie turned into a Mission passes check, whose time estimate is the sortie's (either vehicle.model)."""
    s = line_scene(k=8, max_flight_time=100.0 if model == "paper" else 60.0, model=model)
    path, pp = tour_path(s, list(range(8)))
    sorties = split_sorties(path, pp, s, straight_leg(s))
    assert len(sorties) >= 2
    for x in sorties:
        n = len(x.path) - 1
        m = Mission(name="s", origin=s.origin, start=np.array(s.start), takeoff_height=s.takeoff_height,
                    speed=2.0, positions=x.path[1:], yaw=path_headings(s, x.path, x.path_point)[1:],
                    stop=x.path_point[1:] >= 0,
                    hold=np.where(x.path_point[1:] >= 0, 3.0, 0.0), acceptance=np.full(n, 0.3),
                    point=x.path_point[1:], point_names=("",) * n)
        report = check_mission(m, s)
        assert report.passed, report.rows
        assert report.flight_time == pytest.approx(x.time)
        assert report.items == x.items


def test_max_items_splits_too():
    """An item limit alone splits the tour, and each sortie's mission fits it."""
    s = line_scene(k=8, max_items=9)
    path, pp = tour_path(s, list(range(8)))
    sorties = split_sorties(path, pp, s, straight_leg(s))
    assert len(sorties) >= 2 and all(x.items <= 9 for x in sorties)
    assert any("max_items" in x.reason for x in sorties[:-1])


def test_point_out_of_range_is_named():
    """A point too far for one battery: SortieError naming it and the limit."""
    s = line_scene(k=3, max_flight_time=30.0)  # p0 alone: 25 s, p1 alone: 33 s (the estimate)
    path, pp = tour_path(s, [0, 1, 2])
    with pytest.raises(SortieError, match=r"'p1'.*max_flight_time 30 s"):
        split_sorties(path, pp, s, straight_leg(s))


def test_planned_tiny_tour_split_in_sorties_passes_check(tiny_scene):
    """The planned tiny tour on a battery of 90 % of its time: several sorties, each a
    Mission that check passes (legs clear, within the battery, by the same estimate)."""
    from missionplan.mission import from_plan
    from missionplan.planning.planner import plan
    from missionplan.geometry.obstacles import segments_clearance_ok

    p = plan(tiny_scene)
    path, pp = np.asarray(p.path), np.asarray(p.path_point)
    T = path_flight_time(tiny_scene, path, pp)
    s = dataclasses.replace(tiny_scene, vehicle=dataclasses.replace(tiny_scene.vehicle, max_flight_time=0.9 * T))
    where = {int(k): i for i, k in enumerate(pp) if k >= 0}

    def leg(a, b):  # stand-in for the roadmap: straight when clear, else along the tour
        pa = s.depot if a == DEPOT else s.points[a]
        pb = s.depot if b == DEPOT else s.points[b]
        if segments_clearance_ok(s.obstacle_set, pa[None], pb[None], s.vehicle.clearance)[0]:
            return np.array([pa, pb])
        return path[: where[b] + 1] if a == DEPOT else path[where[a]:]

    sorties = split_sorties(path, pp, s, leg)
    assert len(sorties) >= 2
    assert sorted(np.concatenate([x.order for x in sorties]).tolist()) == list(range(len(s.points)))
    for x in sorties:
        sub = dataclasses.replace(p, scene=s, path=x.path, path_point=x.path_point, order=x.order)
        report = check_mission(from_plan(sub), s)
        assert report.passed, report.rows
        assert report.flight_time == pytest.approx(x.time)
