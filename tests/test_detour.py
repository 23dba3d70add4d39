"""Clearance detours (geometry/detour.py): never longer than a path that keeps the clearance, checked by python-fcl.

The bound claims that no path keeping ``clearance`` from the obstacles is
shorter. Here the paths are built without the planner: a roadmap of random
points whose every edge python-fcl (GJK, sharing no code with
geometry/detour.py) measures at least ``clearance`` from every obstacle;
its shortest paths keep the clearance, so none may be shorter than the
bound between its ends.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from missionplan.geometry.detour import TOLERANCE, ClearanceDetours, clearance_detours
from missionplan.geometry.polytope import box, from_vertices
from missionplan.verify.certify import CERTIFY_TOLERANCE
from missionplan.verify.legs import fcl_leg_distances


def _free(points, polys, clearance):
    """Which points python-fcl finds at least ``clearance`` from every polytope (a zero-length leg)."""
    legs = np.repeat(points, 2, axis=0)
    d = fcl_leg_distances(legs, polys)[::2]  # legs 0-1, 2-3, ...: each point to itself
    return d.min(axis=1) >= clearance


def _roadmap_paths(polys, clearance, lo, hi, rng, nodes=700, k=12):
    """(points, shortest clearance-keeping path lengths between them) over an fcl-checked roadmap."""
    pts = rng.uniform(lo, hi, size=(nodes * 3, 3))
    pts = pts[_free(pts, polys, clearance)][:nodes]
    _, near = cKDTree(pts).query(pts, k + 1)
    i = np.repeat(np.arange(len(pts)), k)
    j = near[:, 1:].ravel()
    poly = np.empty((2 * len(i), 3))
    poly[0::2], poly[1::2] = pts[i], pts[j]
    d = fcl_leg_distances(poly, polys)[0::2].min(axis=1)  # leg 2m is pts[i[m]] -> pts[j[m]]
    ok = d >= clearance
    w = np.linalg.norm(pts[i] - pts[j], axis=1)
    graph = csr_matrix((w[ok], (i[ok], j[ok])), shape=(len(pts), len(pts)))
    return pts, dijkstra(graph, directed=False)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_clearance_keeping_path_is_shorter(seed):
    rng = np.random.default_rng(seed)
    polys = [box([-1.0, -1.0, 0.0], [1.0, 1.0, 8.0]),
             from_vertices(rng.normal(size=(12, 3)) * [1.5, 1.0, 1.0] + [5.0, 2.0, 3.0])]
    clearance = float(rng.uniform(0.5, 1.5))
    pts, dist = _roadmap_paths(polys, clearance, [-6.0, -6.0, -1.0], [10.0, 8.0, 10.0], rng)
    det = ClearanceDetours(pts, polys, clearance)
    reach = np.isfinite(dist)
    np.fill_diagonal(reach, False)
    a, b = np.nonzero(np.triu(reach))
    bound = det.lengths(a, b)
    straight = np.linalg.norm(pts[a] - pts[b], axis=1)
    assert np.all(bound >= straight - 1e-12)
    assert np.all(bound <= dist[a, b] + 1e-9), float((bound - dist[a, b]).max())
    lifted = bound > straight + 1e-6
    assert lifted.mean() > 0.05  # it does something: pairs round the obstacles get longer


def test_head_on_detour_is_most_of_the_true_one():
    """Round a tall pylon, head on, at mid-height: the bound against the exact shortest path.

    A 2 m square pylon 20 m tall, clearance 1 m, ends 5 m either side of its
    axis at 10 m: the shortest path keeping 1 m stays in the plane z = 10
    and runs round the square grown by a 1 m radius: a 4 m tangent, a
    0.49 rad arc of radius 1, the 2 m side, and back (10.98 m; the straight
    line is 10 m; over the top is far longer). The plane square to the
    segment at the axis alone gives 2 sqrt(5^2 + 2^2) (the grown side is 2 m
    out); a plane 0.6 m off the axis gives more, sqrt(5.6^2 + 4) + sqrt(4.4^2 + 4).
    """
    pylon = box([-1.0, -1.0, 0.0], [1.0, 1.0, 20.0])
    ends = np.array([[-5.0, 0.0, 10.0], [5.0, 0.0, 10.0]])
    tangent = np.sqrt(17.0 - 1.0)
    arc = 2.0 * np.arcsin(1.0 / np.sqrt(17.0))
    exact = 2.0 * (tangent + arc) + 2.0
    bound = float(ClearanceDetours(ends, [pylon], 1.0).lengths([0], [1])[0])
    assert bound == pytest.approx(np.hypot(5.6, 2.0) + np.hypot(4.4, 2.0), abs=1e-9)
    assert 10.0 + 0.75 * (exact - 10.0) < bound < exact


def test_what_is_skipped_keeps_the_straight_line():
    """Mesh parts (None) and zero clearance: the straight line, exactly."""
    pts = np.array([[-5.0, 0.0, 1.0], [5.0, 0.0, 1.0]])
    pylon = box([-1.0, -1.0, 0.0], [1.0, 1.0, 2.0])
    for det in (ClearanceDetours(pts, [None], 1.0), ClearanceDetours(pts, [pylon], 0.0)):
        assert det.lengths([0], [1])[0] == 10.0
    assert ClearanceDetours(pts, [pylon], 1.0).lengths([0], [1])[0] > 10.0


def test_the_bound_gives_up_the_certifiers_slack():
    assert TOLERANCE >= CERTIFY_TOLERANCE


def test_scene_detours_skip_mesh_parts():
    from missionplan.scene import load_scene
    import os

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    scene = load_scene(os.path.join(root, "missions", "arch_bridge.yaml"))
    assert all(o.mesh is not None for o in scene.obstacles)
    assert clearance_detours(scene).hulls == []
