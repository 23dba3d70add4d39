"""zones.partition: labels, edge_radius clustering, nearest-obstacle points."""

from __future__ import annotations

import numpy as np

from missionplan.geometry.polytope import box, point_distance
from missionplan.scene import parse_scene
from missionplan.planning.zones import obstacle_clusters, partition


def _scene(obstacles, points, edge_radius=3.0):
    return parse_scene({
        "missionplan": 1, "start": [-10.0, -10.0, 0.0], "ground": 0.0,
        "vehicle": {"clearance": 0.5},
        "obstacles": obstacles, "inspection_points": points,
        "planner": {"intermediate_points": 50, "edge_radius": edge_radius,
                    "global_intermediate_points": 50, "global_edge_radius": 8.0},
    })


def _box(name, x0, y0=0.0, size=1.0, zone=None, h=3.0):
    o = {"name": name, "box": {"min": [x0, y0, 0.0], "max": [x0 + size, y0 + size, h]}}
    if zone is not None:
        o["zone"] = zone
    return o


def test_labels_group_however_far_apart():
    obs = [_box("a", 0, zone="north"), _box("b", 50, zone="south"), _box("c", 100, zone="north")]
    pts = [[-1.0, 0.5, 1.0], [52.0, 0.5, 1.0], [102.0, 0.5, 1.0]]
    zones = partition(_scene(obs, pts))
    assert [z.label for z in zones] == ["north", "south"]
    assert zones[0].obstacles.tolist() == [0, 2] and zones[0].points.tolist() == [0, 2]
    assert zones[1].obstacles.tolist() == [1] and zones[1].points.tolist() == [1]


def test_unlabelled_obstacles_cluster_within_edge_radius_only():
    # gaps: a-b 2.0 m (< 3), b-c 2.9 m (< 3, chained), c-d 3.1 m (> 3)
    xs = [0.0, 3.0, 6.9, 11.0]
    obs = [_box(n, x) for n, x in zip("abcd", xs)]
    pts = [[x + 0.5, -1.0, 1.0] for x in xs]
    sc = _scene(obs, pts, edge_radius=3.0)
    cl = obstacle_clusters(sc)
    assert cl.tolist() == [0, 0, 0, 1]
    zones = partition(sc)
    assert [z.label for z in zones] == ["a", "d"]
    assert zones[0].obstacles.tolist() == [0, 1, 2] and zones[0].points.tolist() == [0, 1, 2]
    assert zones[1].points.tolist() == [3]
    # a slightly larger radius joins d as well
    assert obstacle_clusters(_scene(obs, pts, edge_radius=3.2)).tolist() == [0, 0, 0, 0]


def test_cluster_uses_exact_distance_not_bounding_boxes():
    # two diagonal boxes: bounding-box gap per axis 2 m, but exact gap 2*sqrt(2) = 2.83 m
    obs = [_box("a", 0.0, 0.0), _box("b", 3.0, 3.0)]
    pts = [[-1.0, 0.5, 1.0], [5.0, 3.5, 1.0]]
    assert obstacle_clusters(_scene(obs, pts, edge_radius=2.9)).tolist() == [0, 0]
    assert obstacle_clusters(_scene(obs, pts, edge_radius=2.7)).tolist() == [0, 1]


def test_points_go_to_nearest_obstacles_zone():
    obs = [_box("a", 0.0), _box("b", 10.0), _box("c", 20.0, zone="far")]
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(-2, 23, 60), rng.uniform(-3, 4, 60), rng.uniform(0.6, 3.5, 60)]
    boxes = [box(o["box"]["min"], o["box"]["max"]) for o in obs]
    keep = np.min([point_distance(pts, b) for b in boxes], axis=0) > 0.6
    pts = pts[keep]
    sc = _scene(obs, pts.tolist(), edge_radius=1.0)
    nearest = np.argmin([point_distance(pts, o.polytope) for o in sc.obstacles], axis=0)
    zones = partition(sc)
    owner = np.full(len(pts), -1)
    for z in zones:
        assert len(z.obstacles) == 1
        owner[z.points] = z.obstacles[0]
        # the region box holds its points and obstacles
        assert np.all(pts[z.points] >= z.lower) and np.all(pts[z.points] <= z.upper)
        v = sc.obstacles[z.obstacles[0]].polytope.vertices
        assert np.all(v[:, :2] >= z.lower[:2]) and np.all(v[:, :2] <= z.upper[:2])
        assert z.lower[2] >= sc.ground + sc.vehicle.clearance - 1e-12
    np.testing.assert_array_equal(owner, nearest)
    assert sorted(np.concatenate([z.points for z in zones]).tolist()) == list(range(len(pts)))


def test_zone_without_points_is_dropped():
    obs = [_box("a", 0.0), _box("b", 30.0)]
    zones = partition(_scene(obs, [[-1.0, 0.5, 1.0]]))
    assert [z.label for z in zones] == ["a"]
