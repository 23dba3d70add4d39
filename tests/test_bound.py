"""The reported lower bound is a bound: Held-Karp against exact tours and planned tours."""

from __future__ import annotations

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
