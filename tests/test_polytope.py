"""Exact distances of missionplan.geometry.polytope against brute force, sampling and python-fcl."""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.geometry import kernels as K
from missionplan.geometry import obstacles as O
from missionplan.geometry import polytope as P
from missionplan.verify.legs import fcl_leg_distances


def _surface_samples(poly, n_per_tri=4000, rng=None):
    rng = rng or np.random.default_rng(0)
    V, T = poly.vertices, poly.triangles
    u = rng.random((len(T), n_per_tri, 2))
    flip = u.sum(axis=2) > 1
    u[flip] = 1 - u[flip]
    a, b, c = V[T[:, 0]][:, None], V[T[:, 1]][:, None], V[T[:, 2]][:, None]
    pts = a + u[..., :1] * (b - a) + u[..., 1:] * (c - a)
    return np.vstack([pts.reshape(-1, 3), V])


@pytest.fixture(scope="module")
def hull():
    rng = np.random.default_rng(42)
    return P.from_vertices(rng.normal(size=(12, 3)) * [2.0, 1.0, 1.5] + [1.0, -2.0, 3.0])


def test_box_point_distance_equals_clip_formula():
    rng = np.random.default_rng(1)
    lo, hi = np.array([0.0, -1.0, 2.0]), np.array([2.0, 3.0, 5.0])
    b = P.box(lo, hi)
    x = rng.uniform(-4, 8, size=(3000, 3))
    x[:50] = rng.uniform(lo, hi, size=(50, 3))  # some inside
    want = np.linalg.norm(x - np.clip(x, lo, hi), axis=1)
    np.testing.assert_allclose(P.point_distance(x, b), want, atol=1e-9)
    near, d = P.closest_points(x, b)
    np.testing.assert_allclose(near, np.clip(x, lo, hi), atol=1e-9)


def test_hull_point_distance_vs_sampling_and_fcl(hull):
    rng = np.random.default_rng(2)
    x = rng.uniform(-6, 8, size=(300, 3))
    d = P.point_distance(x, hull)
    out = ~hull.contains(x)
    assert out.sum() > 200 and (~out).sum() > 0
    assert np.all(d[~out] == 0)
    S = _surface_samples(hull)
    sampled = np.sqrt(((x[out, None, :] - S[None]) ** 2).sum(axis=2)).min(axis=1)
    # Sampling gives an upper bound, close to the exact value.
    assert np.all(d[out] <= sampled + 1e-12)
    assert np.all(sampled - d[out] < 0.05)
    # python-fcl (GJK), legs of zero length are points.
    f = fcl_leg_distances(np.repeat(x[out], 2, axis=0), [hull])[::2, 0]
    np.testing.assert_allclose(d[out], f, atol=1e-5)
    near, d2 = P.closest_points(x[out], hull)
    np.testing.assert_allclose(np.linalg.norm(near - x[out], axis=1), d2, atol=1e-12)
    assert np.all(hull.contains(near, tol=1e-9))


def test_segment_distance_vs_dense_sampling_and_fcl(hull):
    rng = np.random.default_rng(3)
    Pa = rng.uniform(-6, 8, size=(120, 3))
    Qa = Pa + rng.normal(size=(120, 3)) * 3
    centre = hull.vertices.mean(axis=0)
    Qa[:10] = 2 * centre - Pa[:10]  # through the hull: distance 0
    d = P.segment_distance(Pa, Qa, hull)
    t = np.linspace(0, 1, 2001)
    for i in range(len(Pa)):
        pts = Pa[i] + t[:, None] * (Qa[i] - Pa[i])
        sampled = P.point_distance(pts, hull).min()
        assert d[i] <= sampled + 1e-9
        assert sampled - d[i] < 2e-3 * np.linalg.norm(Qa[i] - Pa[i]) + 1e-9
    poly = np.empty((2 * len(Pa), 3))
    poly[0::2], poly[1::2] = Pa, Qa
    f = fcl_leg_distances(poly, [hull])[0::2, 0]
    np.testing.assert_allclose(d, f, atol=1e-5)
    assert (d == 0).sum() > 5 and (d > 0).sum() > 50


def test_segment_through_box_is_zero_and_corner_is_exact():
    b = P.box([0, 0, 0], [1, 1, 1])
    assert P.segment_distance([[-1, 0.5, 0.5]], [[2, 0.5, 0.5]], b)[0] == 0.0
    # passes the edge x=1,y=1 diagonally at distance 0.5/sqrt(2)*... exact: line x+y=2.5 at z=0.5
    d = P.segment_distance([[2.5, 0.0, 0.5]], [[0.0, 2.5, 0.5]], b)[0]
    assert d == pytest.approx(0.5 / np.sqrt(2), abs=1e-12)


def test_from_halfspaces_equals_from_vertices_for_a_box():
    lo, hi = np.array([-1.0, 2.0, 0.0]), np.array([3.0, 5.0, 1.5])
    A = np.vstack([np.eye(3), -np.eye(3)]) * 2.0  # non-unit rows get normalised
    b = np.r_[hi, -lo] * 2.0
    h = P.from_halfspaces(A, b)
    v = P.box(lo, hi)
    key = lambda V: V[np.lexsort(V.T[::-1])]
    np.testing.assert_allclose(key(h.vertices), key(v.vertices), atol=1e-9)
    hs = {tuple(np.round(np.r_[a, c], 9)) for a, c in zip(h.A, h.b)}
    vs = {tuple(np.round(np.r_[a, c], 9)) for a, c in zip(v.A, v.b)}
    assert hs == vs and len(hs) == 6
    x = np.random.default_rng(4).uniform(-3, 6, size=(500, 3))
    np.testing.assert_allclose(P.point_distance(x, h), P.point_distance(x, v), atol=1e-9)


@pytest.mark.parametrize("A,b", [
    (np.eye(3), np.ones(3)),  # unbounded
    (np.vstack([np.eye(3), -np.eye(3)]), np.r_[np.ones(3), -2 * np.ones(3)]),  # empty
])
def test_from_halfspaces_refuses_unbounded_or_empty(A, b):
    with pytest.raises(ValueError):
        P.from_halfspaces(A, b)


def test_clearance_ok_functions_match_exact_distances(hull, monkeypatch):
    monkeypatch.setattr(K, "PAIR_BUDGET", 997)  # many small blocks: the block seams must not matter
    rng = np.random.default_rng(5)
    polys = [hull, P.box([5, 5, 0], [7, 6, 4]), P.box([-5, 3, 1], [-4, 4, 2])]
    obs = O.ObstacleSet.of(polys)
    c = 0.8
    x = rng.uniform(-7, 9, size=(4000, 3))
    exact = np.min([P.point_distance(x, q) for q in polys], axis=0)
    ok = O.points_clearance_ok(obs, x, c)
    np.testing.assert_array_equal(ok, exact >= c)
    assert ok.sum() > 100 and (~ok).sum() > 100
    # points just outside the clearance near box corners (where face push-out is wrong)
    corner = np.array([7.0, 6.0, 4.0]) + (c + 1e-6) * np.ones(3) / np.sqrt(3)
    assert O.points_clearance_ok(obs, [corner], c)[0]
    Pa = rng.uniform(-7, 9, size=(1500, 3))
    Qa = Pa + rng.normal(size=(1500, 3)) * 1.5
    exact_s = np.min([P.segment_distance(Pa, Qa, q) for q in polys], axis=0)
    ok_s = O.segments_clearance_ok(obs, Pa, Qa, c)
    np.testing.assert_array_equal(ok_s, exact_s >= c)
    assert ok_s.sum() > 100 and (~ok_s).sum() > 50
    # independent: fcl on the same segments
    poly = np.empty((2 * len(Pa), 3))
    poly[0::2], poly[1::2] = Pa, Qa
    f = fcl_leg_distances(poly, polys)[0::2].min(axis=1)
    sure = np.abs(f - c) > 1e-5
    np.testing.assert_array_equal(ok_s[sure], f[sure] >= c)


def test_segment_segment_distance_vs_sampling():
    rng = np.random.default_rng(6)
    p1, q1, p2, q2 = (rng.normal(size=(150, 3)) for _ in range(4))
    q2[:10] = p2[:10]  # degenerate: point segments
    q1[10:20] = p1[10:20] + (q2[10:20] - p2[10:20])  # parallel pairs
    d = P.segment_segment_distance(p1, q1, p2, q2)
    t = np.linspace(0, 1, 201)
    for i in range(150):
        a = p1[i] + t[:, None] * (q1[i] - p1[i])
        b = p2[i] + t[:, None] * (q2[i] - p2[i])
        s = np.sqrt(((a[:, None] - b[None]) ** 2).sum(axis=2)).min()
        assert d[i] <= s + 1e-12
        assert s - d[i] <= (np.linalg.norm(q1[i] - p1[i]) + np.linalg.norm(q2[i] - p2[i])) / 400 + 1e-12


def test_polytope_distance_boxes():
    a, b = P.box([0, 0, 0], [1, 1, 1]), P.box([3, 4, 1], [5, 5, 2])
    assert P.polytope_distance(a, b) == pytest.approx(np.hypot(2, 3), abs=1e-12)
    assert P.polytope_distance(a, P.box([0.5, 0.5, 0.5], [2, 2, 2])) == 0.0
