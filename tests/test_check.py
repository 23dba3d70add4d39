"""``missionplan check``: the independent leg, fence, altitude, item, time and landing checks."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from missionplan.verify.check import check_mission, leg_clearances, read_plan_fence
from missionplan.cli import app
from missionplan.export.qgc_plan import write_qgc_plan
from missionplan.export.read import load_flight_plan
from missionplan.export.fence import mission_fence
from missionplan.mission import Mission
from missionplan.geometry.polytope import segment_distance
from missionplan.scene import Camera, Geofence

from pathlib import Path

SCENES = Path(__file__).resolve().parent / "data" / "scenes"


def hand_mission(scene) -> Mission:
    """A clear tour of the tiny scene's four points around its block, by hand."""
    P = np.asarray(scene.points)
    pos = np.array([P[0], [-1, 3, 2], P[3], [3, 3, 2], P[1], [3, -1, 2], P[2], scene.depot], float)
    point = np.array([0, -1, 3, -1, 1, -1, 2, -1])
    n = len(pos)
    return Mission(
        name="hand", origin=scene.origin, start=np.array(scene.start), takeoff_height=scene.takeoff_height,
        speed=scene.vehicle.max_speed, positions=pos, yaw=np.zeros(n), stop=point >= 0, hold=np.zeros(n),
        acceptance=np.full(n, 0.3), point=point,
        point_names=tuple(scene.point_names[i] if i >= 0 else "" for i in point))


def with_vehicle(scene, **kw):
    return dataclasses.replace(scene, vehicle=dataclasses.replace(scene.vehicle, **kw))


def rows(report) -> dict:
    return {r.name: r for r in report.rows}


def test_clear_hand_mission_passes_every_check(tiny_scene):
    """A tour around the block that keeps clearance passes all seven rows."""
    report = check_mission(hand_mission(tiny_scene), tiny_scene)
    assert [r.name for r in report.rows] == ["clearance", "fence", "altitude", "items", "flight time", "landing", "no RTL"]
    assert report.passed, report.rows
    assert 0.6 <= report.min_clearance < 1.1  # legs pass 1 m from the block faces, nearer at corners


def test_fcl_leg_distances_match_exact_polytope_distances(tiny_scene):
    """python-fcl's capsule distances agree with the exact segment distances to about a millimetre."""
    rng = np.random.default_rng(3)
    line = rng.uniform(-3, 5, (60, 3))
    d, which = leg_clearances(line, tiny_scene)
    exact = segment_distance(line[:-1], line[1:], tiny_scene.obstacles[0].polytope)
    assert np.all(which == 0)
    assert np.abs(d - exact).max() < 2e-3
    assert (exact == 0).any() and (exact > 1).any()  # the sample holds both kinds


def test_waypoint_moved_into_obstacle_fails_naming_the_leg(tiny_scene):
    """Moving waypoint 4 to the block's corner fails clearance on leg 5, the leg that arrives there."""
    m = hand_mission(tiny_scene)
    pos = m.positions.copy()
    pos[3] = [2.2, 2.2, 2.0]
    r = rows(check_mission(dataclasses.replace(m, positions=pos), tiny_scene))["clearance"]
    assert not r.passed
    # polyline: start, take-off, waypoints 1..8, start: leg 5 goes waypoint 3 -> waypoint 4
    assert r.detail.startswith("leg 5 of 10 (waypoint 3 ")
    assert "waypoint 4 (2.20, 2.20, 2.00)" in r.detail and "'block'" in r.detail


def test_leg_cutting_a_corner_fails_though_both_waypoints_are_clear(tiny_scene):
    """Waypoints clear of the block, the straight leg between them through its corner: fails."""
    m = hand_mission(tiny_scene)
    keep = [i for i in range(len(m)) if i != 5]  # drop the waypoint that rounds the south-east corner
    m2 = dataclasses.replace(m, positions=m.positions[keep], yaw=m.yaw[keep], stop=m.stop[keep], hold=m.hold[keep],
                             acceptance=m.acceptance[keep], point=m.point[keep],
                             point_names=tuple(m.point_names[i] for i in keep))
    r = rows(check_mission(m2, tiny_scene))["clearance"]
    assert not r.passed and "enters obstacle 'block'" in r.detail


def test_item_and_time_limits(tiny_scene):
    """max_items and max_flight_time fail when the mission exceeds them, pass at the boundary."""
    m = hand_mission(tiny_scene)
    base = check_mission(m, tiny_scene)
    assert base.items == 3 + len(m)
    s = with_vehicle(tiny_scene, max_items=base.items, max_flight_time=base.flight_time + 0.01)
    assert check_mission(m, s).passed
    s = with_vehicle(tiny_scene, max_items=base.items - 1, max_flight_time=base.flight_time - 1)
    r = rows(check_mission(m, s))
    assert not r["items"].passed and not r["flight time"].passed
    assert f"{base.items} items" in r["items"].detail


def test_altitude_ceiling(tiny_scene):
    """A waypoint above geofence.max_altitude fails the altitude row, naming it."""
    s = dataclasses.replace(tiny_scene, geofence=Geofence(margin=3.0, max_altitude=2.2))
    r = rows(check_mission(hand_mission(tiny_scene), s))
    assert not r["altitude"].passed and "waypoint 7 is 2.50 m above start" in r["altitude"].detail
    assert r["fence"].passed  # the mission's own fence


def test_scene_fence_contains_mission_and_catches_a_wanderer(tiny_scene):
    """The fence of mission_fence contains its mission; a waypoint 20 m out leaves it."""
    s = dataclasses.replace(tiny_scene, geofence=Geofence(margin=2.0))
    m = hand_mission(tiny_scene)
    fence = mission_fence(m, s)
    assert rows(check_mission(m, s, fence=fence))["fence"].passed
    pos = m.positions.copy()
    pos[1] = [-1, 23, 2]
    r = rows(check_mission(dataclasses.replace(m, positions=pos), s, fence=fence))["fence"]
    assert not r.passed and "leg 3 (waypoint 1 -> waypoint 2)" in r.detail


def test_fence_margin_is_kept_around_the_path(tiny_scene):
    """Every point 0.99 * margin from a flown vertex is inside the fence polygon."""
    from missionplan.verify.check import _inside
    from missionplan.export.fence import fence_polygon

    m = hand_mission(tiny_scene)
    poly = fence_polygon(m.polyline, 2.0)
    ang = np.linspace(0, 2 * np.pi, 97)
    ring = 1.99 * np.c_[np.cos(ang), np.sin(ang)]
    pts = (m.polyline[:, None, :2] + ring[None]).reshape(-1, 2)
    assert _inside(poly, pts).all()
    far = m.polyline[:, :2].max(axis=0) + [2.2, 0.0]
    assert not _inside(poly, far[None])[0]


def test_plan_file_round_trip_and_cli(tiny_scene, tmp_path):
    """Written .plan with camera, gimbal and fence: check passes; a waypoint in the block fails (exit 1)."""
    from missionplan.mission.camera import apply_camera

    s = dataclasses.replace(tiny_scene, camera=Camera(trigger=True), geofence=Geofence(margin=3.0, max_altitude=10.0))
    m = apply_camera(hand_mission(tiny_scene), s)
    out = tmp_path / "tiny.plan"
    write_qgc_plan(m, out, fence=mission_fence(m, s))
    assert read_plan_fence(out)["polygons"][0][0] is True
    report = check_mission(load_flight_plan(out, s.origin), s, fence=read_plan_fence(out))
    assert report.passed, report.rows
    assert report.items == 3 + len(m) + 2 * int(m.stop.sum())  # gimbal before, photo after each stop

    scene_file = tmp_path / "scene.yaml"
    text = (SCENES / "tiny.yaml").read_text().replace("vehicle:\n", "vehicle:\n  max_items: 40\n")
    scene_file.write_text(text + "camera: {trigger: true}\ngeofence: {margin: 3.0, max_altitude: 10.0}\n")
    runner = CliRunner()
    res = runner.invoke(app, ["check", str(out), "--scene", str(scene_file)])
    assert res.exit_code == 0, res.output
    assert "all checks pass" in res.output

    doc = json.loads(out.read_text())
    wps = [it for it in doc["mission"]["items"] if it["command"] == 16]
    lat0, lon0 = doc["mission"]["plannedHomePosition"][:2]
    # waypoint 4 into the block: start (-3, -3) + (4, 4) m, about 36 / 25 micro-degrees per metre here
    from missionplan.geometry.geodesy import enu_to_geodetic
    lat, lon, _ = enu_to_geodetic([[1.0, 1.0, 0.0]], s.origin)
    wps[3]["params"][4], wps[3]["params"][5] = float(lat[0]), float(lon[0])
    bad = tmp_path / "bad.plan"
    bad.write_text(json.dumps(doc))
    res = runner.invoke(app, ["check", str(bad), "--scene", str(scene_file), "--json"])
    assert res.exit_code == 1, res.output
    got = json.loads(res.output)
    clear = next(c for c in got["checks"] if c["name"] == "clearance")
    assert not got["passed"] and not clear["passed"]
    assert clear["detail"].startswith("leg 5 of 10 (waypoint 3 ")


@pytest.mark.parametrize("case", ["missing-file", "bad-scene", "not-a-plan"])
def test_cli_bad_input_exits_2(tiny_scene, tmp_path, case):
    """Bad input: one line on stderr, exit 2."""
    out = tmp_path / "m.plan"
    write_qgc_plan(hand_mission(tiny_scene), out)
    scene = SCENES / "tiny.yaml"
    if case == "missing-file":
        out = tmp_path / "nope.plan"
    elif case == "bad-scene":
        scene = tmp_path / "s.yaml"
        scene.write_text("missionplan: 1\nstart: [0, 0]\ninspection_points: [[1, 1, 1]]\n")
    else:
        out.write_text("{}")
    res = CliRunner().invoke(app, ["check", str(out), "--scene", str(scene)])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output


def test_planned_tiny_mission_passes_and_a_moved_waypoint_fails(tiny_scene, tmp_path):
    """plan() + from_plan() on the tiny scene with camera and fence: MAVSDK imports the .plan,
    check passes; the same file with one stop moved into the block fails, naming the leg."""
    from missionplan.mission import from_plan
    from missionplan.planning.planner import plan

    s = dataclasses.replace(tiny_scene, camera=Camera(trigger=True),
                            geofence=Geofence(margin=3.0, max_altitude=10.0))
    m = from_plan(plan(s))
    out = tmp_path / "tiny.plan"
    write_qgc_plan(m, out, fence=mission_fence(m, s))
    mavsdk = pytest.importorskip("missionplan.export.mavsdk")
    cmds = [it.command for it in mavsdk.mavsdk_import_plan(out)]
    assert 1000 in cmds and 2000 in cmds  # gimbal and photo items survive MAVSDK's importer
    report = check_mission(load_flight_plan(out, s.origin), s, fence=read_plan_fence(out))
    assert report.passed, report.rows

    doc = json.loads(out.read_text())
    wps = [it for it in doc["mission"]["items"] if it["command"] == 16]
    j = next(k for k in range(2, len(m)) if m.stop[k - 1])  # a stop, 1-based, not the first waypoint
    from missionplan.geometry.geodesy import enu_to_geodetic

    lat, lon, _ = enu_to_geodetic([[1.0, 1.0, 0.0]], s.origin)  # above the block's centre
    wps[j - 1]["params"][4:6] = [float(lat[0]), float(lon[0])]
    bad = tmp_path / "bad.plan"
    bad.write_text(json.dumps(doc))
    r = rows(check_mission(load_flight_plan(bad, s.origin), s, fence=read_plan_fence(bad)))["clearance"]
    assert not r.passed
    assert r.detail.startswith(f"leg {j + 1} of {len(m) + 2} (waypoint {j - 1} ")
    assert f"waypoint {j} (1.00, 1.00, " in r.detail and "enters obstacle 'block'" in r.detail
