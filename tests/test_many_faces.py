"""Many-faced polytopes (issue 15, D7): shells, near-surface distances and the clearance decisions.

Every fast path is compared with the dense exact queries of
:mod:`missionplan.geometry.polytope` (all edges and faces) and, for the
decisions, with python-fcl away from ties.
"""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.geometry import kernels as K
from missionplan.geometry import obstacles as O
from missionplan.geometry import polytope as P
from missionplan.verify.legs import fcl_leg_distances


def _ball(n: int, seed: int, centre=(1.0, 1.0, 3.0), radii=(2.0, 2.0, 2.0)) -> P.Polytope:
    u = np.random.default_rng(seed).normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return P.from_vertices(np.asarray(centre) + u * np.asarray(radii))


@pytest.fixture(scope="module")
def ball():
    return _ball(700, 1)


@pytest.fixture(scope="module")
def slab():
    return _ball(700, 2, centre=(-6.0, 0.0, 2.0), radii=(3.0, 1.0, 0.4))


def test_shells_bracket_the_polytope(ball, slab):
    for poly in (ball, slab):
        assert len(poly.triangles) > P.MANY_FACES
        inner, outer = P.shells(poly)
        assert len(inner.triangles) < len(poly.triangles) and len(outer.triangles) < len(poly.triangles)
        # inner's vertices are poly's own: inside; poly's vertices satisfy outer's planes: contained
        assert np.all(poly.contains(inner.vertices, tol=1e-9))
        assert np.all(outer.contains(poly.vertices))
        assert P.shells(poly) is P.shells(poly)  # built once
    assert P.shells(P.box([0, 0, 0], [1, 1, 1])) is None
    assert P.shells(_ball(40, 3)) is None


def test_near_distances_are_exact_below_the_upper_bound(ball):
    rng = np.random.default_rng(4)
    x = 1.0 + rng.normal(size=(600, 3)) * 2.2 + [0, 0, 2.0]
    exact = P.closest_points(x, ball)[1]  # dense: every edge and face
    np.testing.assert_allclose(P.point_distance(x, ball), exact, atol=1e-12)  # the inner shell bounds the search
    for upper in (0.3, 1.0):
        got = P.near_point_distance(x, ball, upper)
        below = exact <= upper
        assert below.sum() > 50 and (~below).sum() > 50
        np.testing.assert_allclose(got[below], exact[below], atol=1e-12)
        assert np.all(got[~below] > upper)
    a = x[:300]
    b = a + rng.normal(size=(300, 3)) * 1.5
    exact_s = P.segment_distance(a, b, ball)
    got_s = P.near_segment_distance(a, b, ball, 0.6)
    below = exact_s <= 0.6
    assert (exact_s == 0).sum() > 20 and (below & (exact_s > 0)).sum() > 20 and (~below).sum() > 20
    np.testing.assert_allclose(got_s[below], exact_s[below], atol=1e-12)
    assert np.all(got_s[~below] > 0.6)


def test_clearance_decisions_on_many_faces_match_dense_and_fcl(ball, slab):
    rng = np.random.default_rng(5)
    polys = [ball, slab, P.box([4, 4, 0], [5, 5, 3])]
    obs = O.ObstacleSet.of(polys)
    c = 0.6
    x = rng.uniform([-10, -4, -1], [6, 6, 7], size=(2500, 3))
    exact = np.min([P.closest_points(x, q)[1] for q in polys], axis=0)
    ok = O.points_clearance_ok(obs, x, c)
    np.testing.assert_array_equal(ok, exact >= c)
    near = np.abs(exact - c) < 0.05  # the band between the shells is exercised
    assert near.sum() > 20 and ok.sum() > 100 and (~ok).sum() > 100
    a = rng.uniform([-10, -4, -1], [6, 6, 7], size=(1500, 3))
    b = a + rng.normal(size=(1500, 3)) * 2.0
    exact_s = np.min([P.segment_distance(a, b, q) for q in polys], axis=0)
    ok_s = O.segments_clearance_ok(obs, a, b, c)
    np.testing.assert_array_equal(ok_s, exact_s >= c)
    assert (np.abs(exact_s - c) < 0.05).sum() > 10 and ok_s.sum() > 100 and (~ok_s).sum() > 100
    line = np.empty((2 * len(a), 3))
    line[0::2], line[1::2] = a, b
    f = fcl_leg_distances(line, polys)[0::2].min(axis=1)
    sure = np.abs(f - c) > 1e-5
    np.testing.assert_array_equal(ok_s[sure], f[sure] >= c)


def test_polytopes_within_matches_the_exact_distance(monkeypatch):
    monkeypatch.setattr(P, "MANY_FACES", 200)  # smaller bodies keep the dense reference quick
    ball, slab = _ball(300, 11), _ball(300, 12, centre=(-6.0, 0.0, 2.0), radii=(3.0, 1.0, 0.4))
    assert P.shells(ball) is not None and P.shells(slab) is not None
    d = P.polytope_distance(ball, slab)
    assert d > 1.0
    assert abs(d - P._dense_polytope_distance(ball, slab)) < 1e-12  # the slab of features holds the nearest pair
    near = _ball(300, 8, centre=(1.0, 1.0, 7.9))  # a second ball about 0.9 m above
    assert abs(P.polytope_distance(ball, near) - P._dense_polytope_distance(ball, near)) < 1e-12
    for r in (d - 0.01, d + 0.01, d * 2, d / 2):
        assert P.polytopes_within(ball, slab, r) == (d < r)
    touching = _ball(300, 6, centre=(4.9, 1.0, 3.0))
    assert P.polytopes_within(ball, touching, 0.05)
    assert P.polytope_distance(ball, touching) == 0.0


def test_blocks_do_not_change_results(ball, monkeypatch):
    rng = np.random.default_rng(7)
    x = rng.normal(size=(200, 3)) * 3 + [1, 1, 3]
    y = x + rng.normal(size=(200, 3))
    c0, d0 = P.closest_points(x, ball)
    s0 = P.segment_distance(x, y, ball)
    n0 = P.near_segment_distance(x, y, ball, 0.8)
    monkeypatch.setattr(K, "PAIR_BUDGET", 5000)
    assert K.step_for(len(ball.edges)) < len(x)  # the queries really are cut into blocks
    c1, d1 = P.closest_points(x, ball)
    np.testing.assert_array_equal(d0, d1)
    np.testing.assert_array_equal(c0, c1)
    np.testing.assert_array_equal(s0, P.segment_distance(x, y, ball))
    np.testing.assert_array_equal(n0, P.near_segment_distance(x, y, ball, 0.8))


_LIMITED_CLI = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (1 << 31, 1 << 31)); "
                "from missionplan.cli import main; sys.argv[0] = 'missionplan'; main()")


def test_the_d7_reproducer_plans_within_2_gib_of_address_space(tmp_path):
    """D7's 1,000-vertex hull (../shared/repro) under a 2 GiB address-space cap: it took 2.1 GB resident before.

    The written mission passes the independent check (python-fcl).
    """
    import subprocess
    import sys
    from pathlib import Path

    scene = Path(__file__).parent / "data" / "hostile" / "D7_1000_vertices.yaml"
    out = tmp_path / "d7.plan"
    run = subprocess.run([sys.executable, "-c", _LIMITED_CLI, "build", str(scene), "-o", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    check = subprocess.run([sys.executable, "-m", "missionplan", "check", str(out), "--scene", str(scene)],
                           capture_output=True, text=True, timeout=600)
    assert check.returncode == 0 and "all checks pass" in check.stdout, check.stdout[-2000:]


def test_cross3_is_numpy_cross_bit_for_bit():
    from missionplan.geometry.kernels import cross3

    rng = np.random.default_rng(5)
    for sa, sb in [((7, 3), (7, 3)), ((4, 1, 3), (1, 6, 3)), ((3,), (5, 3)), ((2, 5, 3), (3,))]:
        a = rng.normal(size=sa) * 10.0 ** rng.integers(-8, 8, sa)
        b = rng.normal(size=sb) * 10.0 ** rng.integers(-8, 8, sb)
        want, got = np.cross(a, b), cross3(a, b)
        assert got.shape == want.shape and got.dtype == want.dtype
        assert np.array_equal(got.view(np.int64), want.view(np.int64))  # the same bits, signed zeros included


def test_norm3_is_numpy_norm_bit_for_bit():
    from missionplan.geometry.kernels import norm3

    rng = np.random.default_rng(6)
    for shape in [(9, 3), (4, 5, 3), (3,)]:
        x = rng.normal(size=shape) * 10.0 ** rng.integers(-150, 150, shape)
        for keep in (False, True):
            want, got = np.linalg.norm(x, axis=-1, keepdims=keep), norm3(x, keepdims=keep)
            assert got.shape == want.shape and np.array_equal(got.view(np.int64), want.view(np.int64))
