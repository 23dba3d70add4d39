"""The reported lower bound is a bound: Held-Karp against exact tours and planned tours."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from missionplan.planning.bound import held_karp_bound
from missionplan.tsp import brute_force, lkh_euclidean


def _length(p, tour):
    return float(np.linalg.norm(np.diff(p[np.asarray(tour)], axis=0), axis=1).sum())


@pytest.mark.parametrize("n", [3, 5, 7, 9])
def test_never_above_the_optimal_tour(n):
    rng = np.random.default_rng(n)
    for _ in range(15):
        p = rng.uniform(0, 20, (n, 3)) * rng.uniform(0.01, 1, 3)  # flat and thin point sets too
        D = np.linalg.norm(p[:, None] - p[None], axis=2)
        opt = _length(p, brute_force(np.rint(D * 1e6)))  # exact on micrometre weights
        b = held_karp_bound(p, opt * 1.2)
        assert b.value <= opt + 1e-6, (b, opt)
        assert b.value >= 0.9 * opt, (b, opt)  # and it is not a trivial bound


def test_close_to_the_straight_line_tour_on_many_points():
    p = np.random.default_rng(1).uniform(0, 100, (300, 3))
    L = _length(p, lkh_euclidean(p))
    b = held_karp_bound(p, L)
    assert 0.98 * L <= b.value <= L, (b, L)


def test_collinear_points_are_exact():
    p = np.c_[np.arange(6.0), np.zeros(6), np.zeros(6)]
    assert held_karp_bound(p, 10.0).value == pytest.approx(10.0)


def test_any_multipliers_certify_a_bound_by_weak_duality():
    """The certificate alone (no LP): random node values and non-negative cut values never exceed the optimum."""
    from missionplan.planning.subtour import certificate

    rng = np.random.default_rng(7)
    for n in (5, 7, 9):
        for _ in range(20):
            p = rng.uniform(0, 20, (n, 3))
            D = np.linalg.norm(p[:, None] - p[None], axis=2)
            opt = _length(p, brute_force(np.rint(D * 1e6)))
            cuts = [rng.random(n) < 0.5 for _ in range(3)]
            u, y = rng.normal(0, 5, n), rng.uniform(0, 3, 3)
            assert certificate(D, u, cuts, y) <= opt + 1e-6


@pytest.mark.parametrize("n", [12, 30, 60])
def test_the_subtour_lp_is_at_least_the_subgradient_ascent(n, monkeypatch):
    """The LP is the best of all 1-tree bounds: never below what the old numba ascent reaches (LP_LIMIT 0)."""
    import missionplan.planning.bound as bound

    rng = np.random.default_rng(n)
    for k in range(3):
        p = rng.uniform(0, 50, (n, 3)) * ([1, 1, 0.1] if k == 1 else 1)
        if k == 2:  # ties: a grid
            p = np.c_[np.arange(n) % 6, np.arange(n) // 6, np.zeros(n)].astype(float) * 3.0
        L = _length(p, lkh_euclidean(p))
        lp = held_karp_bound(p, L, lkh_euclidean(p))
        with monkeypatch.context() as m:
            m.setattr(bound, "LP_LIMIT", 0)
            ascent = held_karp_bound(p, L)
        assert lp.method in ("held-karp (subtour LP)", "held-karp (optimal)") and ascent.method.startswith("held-karp")
        assert ascent.value - 1e-6 <= lp.value <= L + 1e-9, (lp, ascent, L)


def test_the_bridge_bound_is_tight():
    from missionplan import load_scene

    sc = load_scene(Path(__file__).resolve().parents[1] / "missions" / "bridge.yaml")
    p = np.vstack([sc.depot[None], sc.points])
    t = lkh_euclidean(p)
    L = _length(p, t)
    b = held_karp_bound(p, L, t)
    assert 0.995 * L <= b.value <= L, (b, L)  # the 3000-step ascent reached 0.994


def test_duplicate_points_keep_a_valid_bound():
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 1, 0]], float)
    assert held_karp_bound(p, 4.0).value == pytest.approx(4.0, abs=1e-6)


def test_a_failed_lp_falls_back_to_the_ascent(monkeypatch):
    import missionplan.planning.subtour as subtour

    def fail(self):
        raise RuntimeError("subtour LP: kNotset")

    monkeypatch.setattr(subtour._LP, "solve", fail)
    p = np.random.default_rng(3).uniform(0, 20, (8, 3))
    D = np.linalg.norm(p[:, None] - p[None], axis=2)
    opt = _length(p, brute_force(np.rint(D * 1e6)))
    b = held_karp_bound(p, opt * 1.2)
    assert b.method in ("held-karp", "held-karp (optimal)") and 0.9 * opt <= b.value <= opt + 1e-6


def _random_layers(rng, n, count):
    from missionplan.planning.layers import Layers

    layers = Layers(n)
    for _ in range(count):
        k = int(rng.integers(1, 6))
        lab = rng.integers(-1, k, n)
        layers.add(lab, k)
    return layers


@pytest.mark.parametrize("seed", range(6))
def test_the_sparse_certificate_is_the_dense_one(seed):
    """The k-d tree finds every pair with a positive r_e: the same value as summing over the full matrix."""
    from missionplan.planning.layers import sparse_certificate
    from missionplan.planning.subtour import certificate

    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 160))
    p = rng.uniform(0, 30, (n, 3)) * ([1, 1, 0.05] if seed % 2 else 1)
    p[-3:] = p[:3]  # duplicate points: pairs at distance 0
    D = np.linalg.norm(p[:, None] - p[None], axis=2)
    layers = _random_layers(rng, n, int(rng.integers(0, 5)))
    u = rng.normal(1.0, 2.0, n)
    y = rng.uniform(0, 3, layers.count) * (rng.random(layers.count) < 0.7)
    dense = certificate(D, u, layers.masks(), y)
    assert sparse_certificate(p, u, layers, y) == pytest.approx(dense, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("n", [5, 7, 9])
def test_the_sparse_lp_is_below_the_optimal_tour(n):
    from missionplan.planning.sparse_subtour import sparse_subtour_bound

    rng = np.random.default_rng(100 + n)
    for _ in range(10):
        p = rng.uniform(0, 20, (n, 3)) * rng.uniform(0.01, 1, 3)
        D = np.linalg.norm(p[:, None] - p[None], axis=2)
        opt = _length(p, brute_force(np.rint(D * 1e6)))
        value, _ = sparse_subtour_bound(p, lkh_euclidean(p))
        assert 0.9 * opt <= value <= opt + 1e-6, (value, opt)


@pytest.mark.parametrize("flat", [False, True])
def test_the_sparse_lp_on_many_points(flat):
    """Above the dense LP's limit (450 points): below the LKH tour, and as tight as the dense LP on them."""
    from missionplan.planning.subtour import subtour_bound

    rng = np.random.default_rng(5)
    p = rng.uniform(0, 100, (450, 3)) * ([1, 1, 0.02] if flat else 1)
    t = lkh_euclidean(p)
    L = _length(p, t)
    b = held_karp_bound(p, L, t)
    assert b.method == "held-karp (sparse subtour LP)"
    assert 0.985 * L <= b.value <= L, (b, L)
    D = np.linalg.norm(p[:, None] - p[None], axis=2)
    dense, _, _ = subtour_bound(D, t)
    assert b.value >= dense - 1e-3 * L, (b.value, dense)


def test_a_failed_sparse_lp_falls_back_to_the_ascent(monkeypatch):
    import missionplan.planning.sparse_subtour as sparse

    def fail(self):
        raise RuntimeError("sparse subtour LP: kNotset")

    monkeypatch.setattr(sparse._SparseLP, "solve", fail)
    p = np.random.default_rng(4).uniform(0, 50, (450, 3))
    t = lkh_euclidean(p)
    L = _length(p, t)
    b = held_karp_bound(p, L, t)
    assert b.method.startswith("held-karp") and "LP" not in b.method and 0.95 * L <= b.value <= L


def test_the_compiled_phase_cuts_are_the_numpy_ones():
    from missionplan.planning._hk_kernel import phase_cuts
    from missionplan.planning.subtour import _phase_cuts

    rng = np.random.default_rng(11)
    for k in (2, 5, 12, 30):
        for _ in range(5):
            W = rng.uniform(0, 1.5, (k, k)) * (rng.random((k, k)) < 0.3)
            W = np.triu(W, 1)
            W = W + W.T
            ours = phase_cuts(W)
            ref = _phase_cuts(W)
            assert len(ours) == len(ref) and all((a == b).all() for a, b in zip(ours, ref))


@pytest.mark.parametrize("layout", ["grid", "line"])
def test_clustered_scenes_get_a_tight_bound(layout):
    """8 x 5 pylons (1,200 points; the old ascent: about 0.95 of the tour) and 24 pylons in a line (721 points,
    whose violated cuts are halves of the line, found on the whole shrunk support; stretch cuts alone left 48
    pylons at 0.958): both within 1 % of the LKH tour."""
    from missionplan import examples
    from missionplan.scene import parse_scene

    sc = parse_scene(examples.pylon_grid(8, 5) if layout == "grid" else examples.bridge(24, 30))
    p = np.vstack([sc.depot[None], sc.points])
    t = lkh_euclidean(p)
    L = _length(p, t)
    b = held_karp_bound(p, L, t)
    assert 0.99 * L <= b.value <= L, (b, L)
