"""missionplan.tsp: dummy-node Hamiltonian paths and forced-edge tours against enumeration."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from missionplan.tsp import brute_force, closed_tour, hamiltonian_path, integer_weights, lkh, lkh_reorder, tour_length


def _sym(n, seed, integer=True):
    rng = np.random.default_rng(seed)
    if integer:  # integer weights: integer_weights scaling cannot reorder ties away
        D = rng.integers(1, 100, size=(n, n)).astype(float)
    else:
        x = rng.uniform(0, 100, size=(n, 2))
        D = np.linalg.norm(x[:, None] - x[None], axis=2)
    D = np.triu(D, 1)
    D = D + D.T
    return D


def _path_len(D, p):
    return float(sum(D[a, b] for a, b in zip(p, p[1:])))


def _best_open_path(D):
    return min(_path_len(D, p) for p in itertools.permutations(range(len(D))))


def _best_tour_with(D, forced):
    n = len(D)
    best = np.inf
    for perm in itertools.permutations(range(1, n)):
        t = (0, *perm, 0)
        edges = {frozenset(e) for e in zip(t, t[1:])}
        if all(frozenset(e) in edges for e in forced):
            best = min(best, tour_length(D, t))
    return best


@pytest.mark.parametrize("n", [6, 7])
@pytest.mark.parametrize("seed", range(4))
def test_hamiltonian_path_is_optimal_open_path(n, seed):
    D = _sym(n, seed, integer=seed % 2 == 0)
    p = hamiltonian_path(D, solver=brute_force)
    assert sorted(p) == list(range(n))
    assert _path_len(D, p) == pytest.approx(_best_open_path(D), rel=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_hamiltonian_path_lkh_matches_enumeration(seed):
    D = _sym(7, 10 + seed, integer=False)
    p = hamiltonian_path(D)
    assert _path_len(D, p) == pytest.approx(_best_open_path(D), rel=1e-6)


@pytest.mark.parametrize("forced", [[(1, 2)], [(1, 4), (2, 3)], [(0, 5), (2, 6), (1, 3)], [(3, 6)]])
@pytest.mark.parametrize("seed", range(3))
def test_closed_tour_keeps_forced_edges_and_is_optimal_among_them(forced, seed):
    D = _sym(7, 100 + seed, integer=seed != 1)
    t = closed_tour(D, forced=forced, solver=brute_force)
    assert t[0] == t[-1] == 0 and sorted(t[:-1]) == list(range(7))
    edges = {frozenset(e) for e in zip(t, t[1:])}
    assert all(frozenset(e) in edges for e in forced)
    assert tour_length(D, t) == pytest.approx(_best_tour_with(D, forced), rel=1e-6)
    # forcing costs something: never shorter than the free optimum
    free = closed_tour(D, solver=brute_force)
    assert tour_length(D, free) <= tour_length(D, t) + 1e-9


def test_forced_edge_is_kept_even_when_very_long():
    D = _sym(6, 7, integer=True)
    D[1, 4] = D[4, 1] = 1e4
    t = closed_tour(D, forced=[(1, 4)], solver=brute_force)
    assert frozenset((1, 4)) in {frozenset(e) for e in zip(t, t[1:])}


@pytest.mark.parametrize("seed", range(5))
def test_lkh_agrees_with_brute_force_on_8_nodes(seed):
    D = _sym(8, 200 + seed, integer=seed % 2 == 1)
    W = integer_weights(D)
    a, b = lkh(W), brute_force(W)
    assert a[0] == a[-1] == 0 and sorted(a[:-1]) == list(range(8))
    assert tour_length(W, a) == tour_length(W, b)
    ta = closed_tour(D, forced=[(2, 5)])
    tb = closed_tour(D, forced=[(2, 5)], solver=brute_force)
    assert tour_length(D, ta) == pytest.approx(tour_length(D, tb), rel=1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_lkh_without_ascent_agrees_with_brute_force_on_9_nodes(seed):
    D = _sym(9, 300 + seed, integer=seed % 2 == 1)
    W = integer_weights(D)
    a = lkh_reorder(W)
    assert a[0] == a[-1] == 0 and sorted(a[:-1]) == list(range(9))
    assert tour_length(W, a) == tour_length(W, brute_force(W))


def test_integer_weights_scale_to_cap():
    W = integer_weights(np.array([[0.0, 2.5], [2.5, 0.0]]), cap=1000)
    assert W.dtype.kind == "i" and W.max() == 1000 and W[0, 0] == 0


def test_trivial_sizes():
    assert closed_tour(np.zeros((1, 1))) == [0, 0]
    assert hamiltonian_path(np.zeros((1, 1))) == [0]
    assert sorted(hamiltonian_path(np.array([[0.0, 1.0], [1.0, 0.0]]), solver=brute_force)) == [0, 1]
