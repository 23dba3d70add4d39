"""Generated viewpoints: they reach the goal, keep clear, obey the gimbal, and are the same every time."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from missionplan.coverage import generate_viewpoints, measure, with_viewpoints
from missionplan.geometry.fclshapes import fcl_convex


def _fcl_distance(poly, points):
    """Distance of each point to a polytope by python-fcl (a tiny sphere against the convex hull)."""
    import fcl

    body = fcl_convex(poly)
    out = []
    for p in points:
        ball = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform(np.asarray(p, float)))
        out.append(fcl.distance(body, ball, fcl.DistanceRequest(), fcl.DistanceResult()) + 1e-6)
    return np.array(out)


def test_goal_reached_and_viewpoints_clear(make_scene):
    """99 % of the coverable area seen; every viewpoint clearance from the box (fcl) and above the ground."""
    s = make_scene(coverage={"resolution": 0.2})
    vp = generate_viewpoints(s)
    assert vp.coverage.fraction >= 0.99
    assert vp.coverage.coverable_m2 == pytest.approx(68.0)
    assert len(vp.positions) >= 4  # a 68 m^2 box needs several 12 m^2 footprints
    assert _fcl_distance(s.obstacles[0].polytope, vp.positions).min() >= s.vehicle.clearance
    assert vp.positions[:, 2].min() >= s.ground + s.vehicle.clearance
    assert np.all((vp.pitch >= -90.0) & (vp.pitch <= 30.0))
    # Measuring the chosen stops again gives the same coverage.
    again = measure(s, vp.positions, vp.yaw, vp.pitch)
    assert again.covered_m2 == pytest.approx(vp.coverage.covered_m2)


def test_two_views_everywhere(make_scene):
    """min_views 2: the goal share of the coverable area is seen by two viewpoints or more."""
    s = make_scene(coverage={"resolution": 0.25, "min_views": 2})
    vp = generate_viewpoints(s)
    r = vp.coverage
    prep = r.prepared
    twice = prep.samples.area[prep.coverable & (r.views >= 2)].sum()
    assert twice >= 0.99 * r.coverable_m2 and r.fraction >= 0.99
    one = generate_viewpoints(make_scene(coverage={"resolution": 0.25}))
    assert len(vp.positions) > len(one.positions)


def test_fixed_gimbal_and_ceiling(make_scene):
    """A fixed gimbal pitch is every viewpoint's pitch; geofence.max_altitude caps their height."""
    s = make_scene(camera={"gimbal_pitch": -20.0}, geofence={"max_altitude": 6.0},
                   coverage={"resolution": 0.25, "goal": 0.9})
    vp = generate_viewpoints(s)
    assert np.all(vp.pitch == -20.0)
    assert vp.positions[:, 2].max() <= 6.0
    assert vp.coverage.fraction >= 0.9


def test_deterministic(make_scene):
    """Two generations of one scene give identical viewpoints."""
    a = generate_viewpoints(make_scene())
    b = generate_viewpoints(make_scene())
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.yaw, b.yaw)
    assert np.array_equal(a.pitch, b.pitch)


def test_viewpoints_join_the_points(make_scene):
    """Given points stay first; generated ones follow as cov-<k> with their yaw and pitch."""
    s = make_scene({"inspection_points": [{"position": [0.0, -4.0, 2.0], "name": "door", "yaw": 0.0}]})
    vp = generate_viewpoints(s)
    t = with_viewpoints(s, vp)
    assert t.point_names[0] == "door" and t.point_names[1:] == tuple(f"cov-{k}" for k in range(len(vp.positions)))
    assert np.isnan(t.pitch[0]) and np.array_equal(t.pitch[1:], vp.pitch) and np.array_equal(t.yaw[1:], vp.yaw)


def test_build_then_measure_the_file(tmp_path, box_mapping):
    """build writes the cov stops with yaw and gimbal; `missionplan coverage` on the file finds the same coverage."""
    scene = tmp_path / "box.yaml"
    scene.write_text(yaml.safe_dump(box_mapping))
    plan = tmp_path / "box.plan"
    run = [sys.executable, "-m", "missionplan"]
    built = subprocess.run(run + ["build", str(scene), "-o", str(plan), "--json"], capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    rep = json.loads(built.stdout)["coverage"]
    assert set(rep) == {"targets_m2", "coverable_m2", "covered_m2", "fraction", "min_views", "viewpoints", "uncovered"}
    assert rep["fraction"] >= 0.99
    measured = subprocess.run(run + ["coverage", str(plan), "--scene", str(scene), "--json",
                                     "--view", str(tmp_path / "heat.png")], capture_output=True, text=True)
    assert measured.returncode == 0, measured.stderr
    got = json.loads(measured.stdout)["coverage"]
    assert got["viewpoints"] == rep["viewpoints"]
    assert got["covered_m2"] == pytest.approx(rep["covered_m2"], abs=0.2)  # positions rounded in the file
    assert (tmp_path / "heat.png").stat().st_size > 10_000


def test_measure_a_hand_made_mission_and_refuse_a_scene_without_coverage(tmp_path, box_mapping):
    """Stops come from holds and gimbal items of any file; a scene without coverage is bad input (exit 2)."""
    from missionplan.export import write_qgc_plan
    from missionplan.mission import Mission
    from missionplan.scene import parse_scene

    s = parse_scene(box_mapping)
    pos = np.array([[0.0, -4.0, 2.5], [0.0, 4.0, 2.5], [0.0, -6.0, 1.0]])
    stop = np.array([True, True, False])
    m = Mission(name="hand", origin=s.origin, start=s.start, takeoff_height=1.0, speed=1.0, positions=pos,
                yaw=np.array([0.0, 180.0, 0.0]), stop=stop, hold=np.where(stop, 1.0, 0.0),
                acceptance=np.full(3, 0.3), point=np.array([-1, -1, -1]), point_names=("", "", ""),
                gimbal_pitch=np.array([0.0, 0.0, np.nan]), camera=s.camera)
    plan = tmp_path / "hand.plan"
    write_qgc_plan(m, plan)
    scene = tmp_path / "box.yaml"
    scene.write_text(yaml.safe_dump(box_mapping))
    run = [sys.executable, "-m", "missionplan", "coverage", str(plan)]
    got = subprocess.run(run + ["--scene", str(scene), "--json"], capture_output=True, text=True)
    assert got.returncode == 0, got.stderr
    cov = json.loads(got.stdout)["coverage"]
    expected = measure(s, pos[:2], [0.0, 180.0], [0.0, 0.0])
    assert cov["viewpoints"] == 2 and cov["covered_m2"] == pytest.approx(expected.covered_m2, abs=0.1)
    assert 0.1 < cov["fraction"] < 0.6  # two level views of the long faces: much is left
    plain = dict(box_mapping)
    del plain["coverage"]
    plain["inspection_points"] = [[0.0, -4.0, 2.5]]
    scene.write_text(yaml.safe_dump(plain))
    bad = subprocess.run(run + ["--scene", str(scene)], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "coverage" in bad.stderr


def test_unreachable_goal_names_the_surfaces(monkeypatch, tmp_path, box_mapping):
    """When the candidates cannot give min_views to enough area, build exits 1 naming the short surfaces.

    The witness search is switched off (as if the lattice cameras were all
    there is), and min_views 3 with goal 1 asks for more than they give.
    """
    from typer.testing import CliRunner

    import missionplan.coverage.generate as G
    from missionplan.cli import app
    from missionplan.errors import CoverageError

    real = G.probe
    monkeypatch.setattr(G, "probe", lambda model, samples, index=None, want=1: real(model, samples, index[:0], want))
    data = dict(box_mapping, coverage={"min_views": 16, "goal": 1.0, "resolution": 0.25})
    scene = tmp_path / "box.yaml"
    scene.write_text(yaml.safe_dump(data))
    with pytest.raises(CoverageError) as err:
        generate_viewpoints(__import__("missionplan.scene", fromlist=["load_scene"]).load_scene(scene))
    assert err.value.surfaces and all(s.startswith("block:") for s in err.value.surfaces)
    out = tmp_path / "box.plan"
    res = CliRunner().invoke(app, ["build", str(scene), "-o", str(out)])
    assert res.exit_code == 1 and "coverage.goal 1 cannot be reached" in res.output and "short: block:" in res.output
    assert not out.exists()


def test_relocation_shortens_the_straight_tour_and_keeps_the_goal(monkeypatch, make_scene):
    """The tour-aware step never lengthens the straight-line tour through the viewpoints, and the goal holds."""
    import missionplan.coverage.generate as G
    from missionplan.tsp import lkh_euclidean

    s = make_scene(obstacles=[{"name": "a", "box": {"min": [-2, -1, 0], "max": [2, 1, 5]}},
                              {"name": "b", "box": {"min": [6, -1, 0], "max": [8, 3, 4]}}])

    def tour(vp):
        pts = np.vstack([s.depot, vp.positions])
        ring = lkh_euclidean(pts)
        return float(np.linalg.norm(np.diff(pts[ring], axis=0), axis=1).sum())

    moved = generate_viewpoints(s)
    monkeypatch.setattr(G, "relocate", lambda M, sel, *a, **k: sel)
    still = generate_viewpoints(s)
    assert len(moved.positions) == len(still.positions)
    assert tour(moved) <= tour(still) + 1e-6
    assert moved.coverage.fraction >= 0.99
    assert measure(s, moved.positions, moved.yaw, moved.pitch).fraction >= 0.99
