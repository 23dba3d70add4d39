"""What the views draw, before any plotting library: grouping, order, yaw, decimation, mission checks."""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.errors import MissionFileError
from missionplan.view import HOME_TOLERANCE, check_mission, view_data
from missionplan.view.layers import box_edges, decimate_edges, segments_with_gaps
from viewkit import make_mission


def test_meshes_one_per_zone_with_every_triangle(small):
    """Each zone's obstacles become one mesh holding all their triangles, indices in range."""
    scene, plan, mission = small
    d = view_data(scene, plan, mission)
    assert [m.label for m in d.meshes] == [z.label for z in plan.zones]
    for m, z in zip(d.meshes, plan.zones):
        expect = sum(len(scene.obstacles[i].polytope.triangles) for i in z.obstacles)
        assert len(m.triangles) == expect
        assert m.triangles.max() < len(m.vertices)


def test_triangles_face_outward(small):
    """Triangles are wound so their normals point away from the obstacle (consistent shading)."""
    scene, plan, mission = small
    m = view_data(scene, plan, mission).meshes[0]
    v, t = m.vertices, m.triangles
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    centre = v.mean(axis=0)
    assert (np.einsum("ij,ij->i", n, v[t].mean(axis=1) - centre) > 0).all()


def test_without_plan_obstacles_group_by_scene_label(small):
    """Without a plan, the scene's zone labels group the obstacles."""
    scene, _, _ = small
    d = view_data(scene)
    assert [m.label for m in d.meshes] == ["pier-1", "pier-2"]
    assert d.tour is None and d.roadmaps == () and (d.tour_index == -1).all()


def test_order_and_yaw_come_from_the_mission(small):
    """Tour index follows the mission's stops; yaw is the mission's at each stop."""
    scene, plan, mission = small
    d = view_data(scene, plan, mission)
    k = len(scene.points)
    assert sorted(d.tour_index.tolist()) == list(range(k))
    np.testing.assert_array_equal(np.argsort(d.tour_index), plan.order)
    stops = np.flatnonzero(mission.stop)
    np.testing.assert_allclose(d.yaw[mission.point[stops]], mission.yaw[stops])
    np.testing.assert_allclose(d.tour, mission.polyline)


def test_mission_without_indices_matches_stops_to_points(small):
    """A Mission lacking point indices still gets its order, by matching stops to scene points."""
    scene, plan, _ = small
    m = make_mission(scene, plan, with_indices=False)
    d = view_data(scene, plan, m)
    np.testing.assert_array_equal(np.argsort(d.tour_index), plan.order)


def test_plan_alone_gives_tour_and_order(small):
    """Without a mission the plan's path (with climb and landing) and order are drawn; scene yaw kept."""
    scene, plan, _ = small
    d = view_data(scene, plan)
    assert d.tour.shape == (len(plan.path) + 2, 3)
    np.testing.assert_allclose(d.tour[0], scene.start)
    np.testing.assert_array_equal(d.tour_index[plan.order], np.arange(len(plan.order)))
    np.testing.assert_array_equal(np.isnan(d.yaw), np.isnan(scene.yaw))


def test_roadmap_decimated_to_budget_proportionally(small):
    """Above the budget every roadmap keeps a share proportional to its size; below, all edges."""
    scene, plan, mission = small
    total = sum(len(r.edges) for r in plan.roadmaps)
    full = view_data(scene, plan, mission)
    assert [len(r.edges) for r in full.roadmaps] == [len(r.edges) for r in plan.roadmaps]
    budget = total // 4
    d = view_data(scene, plan, mission, edge_budget=budget)
    shown = [len(r.edges) for r in d.roadmaps]
    assert sum(shown) <= budget
    for r, orig in zip(d.roadmaps, plan.roadmaps):
        assert r.total_edges == len(orig.edges)
        assert abs(len(r.edges) - budget * len(orig.edges) / total) <= 1
        rows = {tuple(e) for e in orig.edges.tolist()}
        assert all(tuple(e) in rows for e in r.edges.tolist())  # a subset, not new edges


def test_decimation_is_deterministic_and_unbiased():
    """The same edges decimate the same way; the subset spreads over the whole list."""
    e = np.arange(20000).reshape(10000, 2)
    a, b = decimate_edges(e, 1000), decimate_edges(e, 1000)
    np.testing.assert_array_equal(a, b)
    assert len(np.unique(a[:, 0])) == 1000
    assert a[:, 0].min() < 1000 and a[:, 0].max() > 19000


def test_segments_with_gaps_and_box_edges():
    """Segments become one NaN-separated polyline; a box has 12 unit-axis edges."""
    line = segments_with_gaps([[0, 0, 0], [1, 1, 1]], [[1, 0, 0], [2, 1, 1]])
    assert np.isnan(line[2]).all() and np.isnan(line[5]).all()
    np.testing.assert_allclose(line[[0, 1, 3, 4]], [[0, 0, 0], [1, 0, 0], [1, 1, 1], [2, 1, 1]])
    a, b = box_edges([0, 0, 0], [1, 2, 3])
    assert len(a) == 12
    assert sorted(np.round(np.linalg.norm(b - a, axis=1), 6).tolist()) == [1.0] * 4 + [2.0] * 4 + [3.0] * 4


def test_mission_of_this_scene_accepted(small):
    """The scene's own mission passes the check."""
    scene, _, mission = small
    check_mission(scene, mission)


def test_mission_home_far_from_start_refused(small):
    """A mission whose home is more than HOME_TOLERANCE from start is refused, naming both."""
    scene, plan, _ = small
    far = make_mission(scene, plan, shift=(HOME_TOLERANCE + 10.0, 0.0, 0.0))
    with pytest.raises(MissionFileError, match=r"home \[70\.0, -1\.0, 0\.0\] is 60\.0 m from the scene's start"):
        view_data(scene, plan, far)


def test_mission_waypoint_outside_scene_refused(small):
    """Home at start but a waypoint far outside the scene: refused too."""
    scene, plan, mission = small
    pos = mission.positions.copy()
    pos[3] += [0.0, 400.0, 0.0]
    from dataclasses import replace

    with pytest.raises(MissionFileError, match="outside scene 'test-pylons'"):
        check_mission(scene, replace(mission, positions=pos))
