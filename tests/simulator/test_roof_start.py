"""A start above the scene's `ground` (on a roof): planner, `check` and the simulators agree (issue 15, D2 follow-up).

The simulator's ground is the scene's ground; the vehicle stands on a
platform at the start (sitl.Ground) and lands back on it. Before, the
simulator's ground was always the start's plane, so a waypoint below the
roof (which the planner and `check` accept) was never reached: "did not
finish".
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

import sitl
from missionplan.export.read import load_flight_plan
from missionplan.scene import load_scene
from missionplan.simulate import sim_ground

from tests.mavlink.common import cli

pytestmark = pytest.mark.timeout(240)

ROOF = {
    "missionplan": 1,
    "name": "roof",
    "origin": {"lat": 47.0, "lon": 8.0, "alt": 400.0},
    "start": [5.0, 5.0, 8.7],  # on a platform 0.7 m above the building's top (8 m)
    "ground": 0.0,
    "vehicle": {"clearance": 0.6, "max_speed": 1.1},
    "obstacles": [{"name": "building", "box": {"min": [0.0, 0.0, 0.0], "max": [10.0, 10.0, 8.0]}}],
    "inspection_points": [[12.0, 5.0, 4.0], [12.0, 8.0, 9.5]],  # one below the roof, above the ground
    "planner": {"intermediate_points": 300, "edge_radius": 3.0, "global_intermediate_points": 300,
                "global_edge_radius": 8.0, "seed": 0},
}


@pytest.fixture(scope="module")
def roof(tmp_path_factory):
    d = tmp_path_factory.mktemp("roof")
    scene = d / "roof.yaml"
    scene.write_text(yaml.safe_dump(ROOF))
    plan = d / "roof.plan"
    r = cli("build", scene, "-o", plan, "--quiet", timeout=120)
    assert r.returncode == 0, r.stderr
    return scene, plan


def test_the_mission_goes_below_the_roof_and_check_passes(roof):
    scene, plan = roof
    fp = load_flight_plan(plan, origin=load_scene(scene).origin)
    low = float(np.min(fp.positions[:, 2]))
    assert ROOF["ground"] + 0.6 <= low < ROOF["start"][2] - 4.0  # the point at z 4 is visited
    r = cli("check", plan, "--scene", scene, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_fly_sitl_finishes_and_lands_on_the_platform(roof, tmp_path):
    scene, plan = roof
    traj = tmp_path / "t.csv"
    r = cli("fly", plan, "--sitl", "--scene", scene, "--json", "--trajectory", traj, timeout=180)
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.loads(r.stdout.strip().splitlines()[-1])
    assert rep["finished"] is True and rep["waypoints_reached"] == rep["waypoints"]
    rows = np.loadtxt(traj, delimiter=",", skiprows=1)
    z = rows[:, 3]
    assert z.min() < 4.5  # it flew down to the point below the roof
    assert abs(z[-1] - ROOF["start"][2]) < 0.02 and np.hypot(rows[-1, 1] - 5.0, rows[-1, 2] - 5.0) < 0.5


def test_fly_sitl_mavlink_flies_it_to_landing(roof):
    """The MAVLink vehicle (`missionplan sitl`'s) has the scene's ground too."""
    scene, _ = roof
    r = cli("fly", "--sitl", "--mavlink", scene, "--speedup", 20, "--json", "--timeout", 5, timeout=200)
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.loads(r.stdout.strip().splitlines()[-1])
    assert rep["outcome"] == "landed" and rep["in_order"] and rep["reached"] == list(range(rep["total"]))
    assert rep["landing_offset_m"] < 0.5


def test_without_a_scene_the_ground_is_home_and_the_reason_is_given(roof):
    _, plan = roof
    r = cli("fly", plan, "--sitl", timeout=120)
    assert r.returncode == 2
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("error: waypoint ") and "below home's plane" in last and "--scene" in last


def test_sim_ground_of_scenes():
    s = load_scene_dict(ROOF)
    g = sim_ground(s)
    assert g.z == 0.0 and g.pad == (5.0, 5.0, 8.7) and g.pad_radius == 1.0
    flat = load_scene_dict({**ROOF, "start": [-3.0, -3.0, 0.0]})
    assert sim_ground(flat) == sitl.Ground(0.0)


def load_scene_dict(d):
    from missionplan.scene import parse_scene

    return parse_scene(d)


def _fly(waypoints, ground, start=(0.0, 0.0, 5.0)):
    return sitl.fly(sitl.QuadrotorParams(), np.array(start), waypoints, 1.1, ground=ground)


def test_the_platform_holds_from_above_only():
    """Take off from a platform at z 5, fly under it at z 3 (it is not there from below), land back on it."""
    W = sitl.Waypoint
    ground = sitl.Ground(0.0, pad=(0.0, 0.0, 5.0), pad_radius=1.0)
    wps = [W("takeoff", [0.0, 0.0, 6.0], stop=True), W("waypoint", [4.0, 0.0, 3.0], stop=True),
           W("waypoint", [0.0, 0.0, 3.0], stop=True), W("waypoint", [-4.0, 0.0, 3.0], stop=True),
           W("waypoint", [0.0, 0.0, 6.5]), W("land", [0.0, 0.0, 0.0])]
    r = _fly(wps, ground)
    assert r.finished and r.landed and [k for k, _ in r.reached] == list(range(len(wps)))
    end = r.trajectory[-1]
    assert abs(end[3] - 5.0) < 1e-9 and math.hypot(end[1], end[2]) < 0.3
    # the same landing away from the platform touches down on the ground plane
    away = [W("takeoff", [0.0, 0.0, 6.0], stop=True), W("waypoint", [4.0, 0.0, 3.0], stop=True),
            W("land", [4.0, 0.0, 0.0])]
    r = _fly(away, ground)
    assert r.finished and r.landed and abs(r.trajectory[-1, 3]) < 1e-9


def test_default_ground_is_the_plane_through_start():
    """Without a Ground the flight is the one it always was (the start's plane): a point below is never reached."""
    W = sitl.Waypoint
    wps = [W("takeoff", [0.0, 0.0, 6.0], stop=True), W("waypoint", [4.0, 0.0, 3.0], stop=True),
           W("land", [0.0, 0.0, 0.0])]
    r = sitl.fly(sitl.QuadrotorParams(), np.array([0.0, 0.0, 5.0]), wps, 1.1, max_time=60.0)
    assert not r.finished
    same = sitl.fly(sitl.QuadrotorParams(), np.array([0.0, 0.0, 5.0]), wps[:1] + wps[2:], 1.1)
    again = sitl.fly(sitl.QuadrotorParams(), np.array([0.0, 0.0, 5.0]), wps[:1] + wps[2:], 1.1,
                     ground=sitl.Ground(5.0))
    assert np.array_equal(same.trajectory, again.trajectory)
