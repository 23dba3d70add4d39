"""Boxes decided together (geometry/boxclear.py) give the booleans of the one-obstacle-at-a-time exact test."""

import numpy as np
import pytest

import missionplan.geometry.obstacles as ob
from missionplan.geometry.boxclear import box_faces, plain_box
from missionplan.geometry.polytope import box, from_vertices, segment_distance


def _one_at_a_time(obstacles, P, Q, clearance):
    """The per-obstacle path every polytope takes (bounding boxes, then the exact three steps)."""
    ok = np.ones(len(P), bool)
    for i, near in ob._overlaps(obstacles, np.minimum(P, Q), np.maximum(P, Q), clearance):
        ok[near] &= ob._segments_clear(P[near], Q[near], obstacles.polytopes[i], clearance)
    return ok


def _scene(rng):
    boxes = []
    for _ in range(int(rng.integers(1, 7))):
        lo = np.round(rng.uniform(-5, 5, 3), int(rng.integers(0, 3)))
        boxes.append(box(lo, lo + np.round(rng.uniform(0.5, 4, 3), 1)))
    return boxes


@pytest.mark.parametrize("kind", ["short", "long", "on-grid"])
def test_same_booleans_as_one_at_a_time(kind):
    rng = np.random.default_rng({"short": 1, "long": 2, "on-grid": 3}[kind])
    for _ in range(40):
        boxes = _scene(rng)
        obstacles = ob.ObstacleSet.of(boxes)
        c = float(rng.choice([0.0, 0.3, 0.6, 1.0]))
        n = 2000
        if kind == "on-grid":  # segments along axes, on the boxes' grown faces: the ties
            P = np.round(rng.uniform(-8, 8, (n, 3)) * 2) / 2 + rng.choice([0.0, c, -c], (n, 3))
            Q = P.copy()
            Q[np.arange(n), rng.integers(0, 3, n)] += rng.uniform(-6, 6, n).round(1)
        else:
            P = rng.uniform(-9, 9, (n, 3))
            Q = P + rng.normal(0, 3 if kind == "short" else 12, (n, 3))
        new = ob.segments_clearance_ok(obstacles, P, Q, c)
        assert np.array_equal(new, _one_at_a_time(obstacles, P, Q, c))
        # Independently: the exact distance to every box, by the general formula.
        dist = np.min([segment_distance(P, Q, b) for b in boxes], axis=0)
        sure = np.abs(dist - c) > 1e-9
        assert np.array_equal(new[sure], (dist >= c)[sure])


def test_mixed_with_other_polytopes_and_one_axis_step():
    rng = np.random.default_rng(4)
    tetra = from_vertices([[0, 0, 0], [3, 0, 0], [0, 3, 0], [0, 0, 3]])
    boxes = [box([4, 4, 0], [6, 5, 3]), tetra, box([-4, -1, 0], [-2, 1, 8])]
    obstacles = ob.ObstacleSet.of(boxes)
    plain, faces = box_faces(obstacles.polytopes)
    assert plain.tolist() == [True, False, True] and faces is not None
    assert not plain_box(tetra)
    P = rng.uniform(-7, 8, (20000, 3))
    Q = P + rng.normal(0, 4, P.shape)
    assert np.array_equal(ob.segments_clearance_ok(obstacles, P, Q, 0.6), _one_at_a_time(obstacles, P, Q, 0.6))
    # A segment beside a face, within the clearance (the one-axis step refuses it) and just outside it.
    near = ob.segments_clearance_ok(obstacles, np.array([[6.5, 4.5, -1.0], [6.61, 4.5, -1.0]]),
                                    np.array([[6.5, 4.5, 4.0], [6.61, 4.5, 4.0]]), 0.6)
    assert near.tolist() == [False, True]
