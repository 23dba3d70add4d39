"""Visiting orders: TSP tours, Hamiltonian paths, forced edges (eqs. 14, 18).

Every function takes a ``solver``: a callable from a square integer matrix
to a closed tour from node 0 (``[0, ..., 0]``). The default is LKH-3
through elkai (:func:`lkh`); tests pass :func:`brute_force` to check the
dummy-node and forced-edge transformations without LKH.

elkai truncates weights to integers and aborts the process above about
2.1e7, so :func:`integer_weights` scales every instance to at most
``WEIGHT_CAP``.
"""

from __future__ import annotations

import itertools
from typing import Callable

import numpy as np

__all__ = [
    "WEIGHT_CAP",
    "integer_weights",
    "lkh",
    "lkh_euclidean",
    "lkh_reorder",
    "lkh_short_path",
    "SHORT_PATH",
    "brute_force",
    "closed_tour",
    "hamiltonian_path",
    "tour_length",
]

#: Largest integer weight handed to a solver (elkai aborts near 2.1e7).
WEIGHT_CAP = 10_000_000

Solver = Callable[[np.ndarray], list]


def integer_weights(D: np.ndarray, cap: int = WEIGHT_CAP) -> np.ndarray:
    """Scale a non-negative finite matrix to integers in [0, cap], rounding."""
    D = np.asarray(D, float)
    top = float(D.max()) if D.size else 0.0
    scale = cap / top if top > 0 else 1.0
    return np.rint(D * scale).astype(np.int64)


def lkh(W: np.ndarray, runs: int = 1, max_trials: int = 20, max_candidates: int | None = None,
        subgradient: bool = True, initial_period: int | None = None) -> list:
    """LKH-3 (elkai) on an integer matrix; closed tour from node 0.

    elkai's ``DistanceMatrix.solve_tsp`` fixes LKH's MAX_TRIALS to the
    dimension; on our instances 20 trials give the same tours several times
    faster (bridge, 181 nodes: about 0.2 s instead of 0.55 s, identical
    tour), so the problem is handed to elkai's LKH entry point directly with
    that parameter, and up to 400 nodes 4 candidate edges per node instead
    of 5 (bridge: 0.12 s instead of 0.38 s, a Euclidean tour 0.02 % longer;
    at 1441 nodes 4 candidates gave a 9 % longer tour, so LKH's 5 stay there). Turning LKH's subgradient ascent off as
    well is faster still, but made the forced-edge global tour 12 % longer; ``subgradient=False``
    does it where that was measured not to cost (:func:`lkh_reorder`). LKH's
    own fixed seed keeps it deterministic.
    """
    n = len(W)
    if n <= 3:
        return brute_force(W)
    from elkai import _elkai

    W = np.asarray(W, np.int64)
    if max_candidates is None:
        max_candidates = 4 if n <= 400 else 5
    kind = "TSP" if np.array_equal(W, W.T) else "ATSP"
    body = "\n".join(" ".join(map(str, row)) for row in W.tolist())
    problem = (f"TYPE : {kind}\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
               f"EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{body}\n")
    ascent = "" if subgradient else "SUBGRADIENT = NO\n"
    if initial_period is not None:
        ascent += f"INITIAL_PERIOD = {int(initial_period)}\n"
    params = (f"RUNS = {int(runs)}\nMAX_TRIALS = {min(n, int(max_trials))}\n"
              f"MAX_CANDIDATES = {int(max_candidates)}\n{ascent}PROBLEM_FILE = :stdin:\n")
    tour = [int(v) - 1 for v in _elkai.solve_problem(params, problem)]
    return tour + [tour[0]]


def lkh_reorder(W: np.ndarray) -> list:
    """:func:`lkh` without LKH's subgradient ascent: the re-ordering of a whole ring (no forced edges).

    The ascent (Held-Karp penalties before the alpha-nearness candidates) was
    about 60 % of that LKH call on the bridge (88 -> 37 ms, the same tour).
    Over 13 more bridge scenes (seeds 1-7 of the shipped one, 2-8 pylons)
    the planned tours came out from 0.5 % shorter to 0.16 % longer, 0.06 %
    shorter on average; the plan also keeps the best of this order and
    the two it started from. Forced-edge instances (the unit tour, windows)
    keep the ascent: without it they came out 12 % longer.
    """
    return lkh(W, subgradient=False)


#: Up to this many nodes (dummy included), :func:`hamiltonian_path` runs :func:`lkh_short_path`.
SHORT_PATH = 64


def lkh_short_path(W: np.ndarray) -> list:
    """:func:`lkh` with a short ascent and 5 trials: a zone's Hamiltonian path (at most :data:`SHORT_PATH` nodes).

    LKH's ascent starts with a period of max(n / 2, 100) steps, long for a
    zone of 30 points; with 20 steps and 5 trials the six bridge zones took
    6.5 ms instead of 18 ms with the same six paths, and the planned tours
    of every golden scene and of 13 more bridge scenes (seeds 1-7, 2-8
    pylons) came out the same length.
    """
    return lkh(W, max_trials=5, initial_period=20)


#: Above this many points, :func:`lkh_euclidean` gives LKH coordinates with
#: POPMUSIC candidates instead of a full matrix.
EUCLIDEAN_MATRIX_LIMIT = 400


def lkh_euclidean(points) -> list:
    """Closed Euclidean tour from point 0 through 3-D points (metres), by LKH.

    Up to :data:`EUCLIDEAN_MATRIX_LIMIT` points: :func:`lkh` on the distance
    matrix. Beyond, LKH reads the coordinates (millimetres, EUC_3D) and
    builds POPMUSIC candidate sets with a short ascent, since on a full
    matrix its O(n^2) ascent dominates (48 pylons, 1441 points: 1.4 s
    instead of 10-14 s, a tour 0.26 % longer).
    """
    pts = np.asarray(points, float)
    n = len(pts)
    if n <= EUCLIDEAN_MATRIX_LIMIT:
        D = np.linalg.norm(pts[:, None] - pts[None], axis=2)
        return lkh(integer_weights(D)) if n > 3 else list(range(n)) + [0]
    from elkai import _elkai

    mm = np.rint((pts - pts.min(axis=0)) * 1000.0).astype(np.int64)
    body = "\n".join(f"{i + 1} {x} {y} {z}" for i, (x, y, z) in enumerate(mm.tolist()))
    problem = f"TYPE : TSP\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EUC_3D\nNODE_COORD_SECTION\n{body}\nEOF\n"
    params = ("RUNS = 1\nMAX_TRIALS = 3\nINITIAL_PERIOD = 10\nCANDIDATE_SET_TYPE = POPMUSIC\n"
              "POPMUSIC_SOLUTIONS = 10\nPROBLEM_FILE = :stdin:\n")
    tour = [int(v) - 1 for v in _elkai.solve_problem(params, problem)]
    k = tour.index(0)
    tour = tour[k:] + tour[:k]
    return tour + [0]


def brute_force(W: np.ndarray) -> list:
    """Exact closed tour from node 0 by enumeration (n <= 9); for tests and tiny cases."""
    n = len(W)
    if n == 1:
        return [0, 0]
    if n > 9:
        raise ValueError("brute force is for at most 9 nodes")
    best, best_tour = None, None
    for perm in itertools.permutations(range(1, n)):
        tour = (0, *perm, 0)
        cost = sum(int(W[a, b]) for a, b in zip(tour, tour[1:]))
        if best is None or cost < best:
            best, best_tour = cost, tour
    return list(best_tour)


def tour_length(D: np.ndarray, tour) -> float:
    """Sum of ``D`` along consecutive tour nodes."""
    t = np.asarray(tour)
    return float(np.asarray(D)[t[:-1], t[1:]].sum())


def closed_tour(D: np.ndarray, *, forced=(), solver: Solver | None = None) -> list:
    """Shortest closed tour from node 0 that uses every forced edge (eq. 18).

    Forced edges are kept by a cost transformation: every edge that is not
    forced costs ``M`` more, where ``M`` exceeds the length of a feasible
    tour that contains all forced edges. A tour with all k forced edges
    then pays ``(n - k) M``; dropping any forced edge adds at least ``M``,
    more than any saving on the lengths, so an optimal tour keeps them all.

    Parameters
    ----------
    D : (n, n) symmetric, metres (or seconds)
    forced : pairs (i, j), disjoint (each node in at most one pair)

    Returns
    -------
    list of n + 1 node indices, from 0 back to 0.
    """
    solver = solver or lkh
    D = np.asarray(D, float)
    n = len(D)
    if n == 1:
        return [0, 0]
    forced = [(int(i), int(j)) for i, j in forced]
    if not forced:
        return _validated(solver(integer_weights(D)), n)
    mask = np.zeros((n, n), bool)
    for i, j in forced:
        mask[i, j] = mask[j, i] = True
    big = _feasible_length(D, forced) + 1.0
    cost = D + np.where(mask, 0.0, big)
    np.fill_diagonal(cost, 0.0)
    tour = _validated(solver(integer_weights(cost)), n)
    edges = {frozenset(e) for e in zip(tour, tour[1:])}
    missing = [e for e in forced if frozenset(e) not in edges]
    if missing:  # never expected; guard against a solver that ignores costs
        raise RuntimeError(f"solver dropped forced edges {missing}")
    return tour


def _feasible_length(D: np.ndarray, forced) -> float:
    """Length of a simple tour that contains every forced edge (upper bound)."""
    in_pair = {v for e in forced for v in e}
    seq = [0] if 0 not in in_pair else []
    for i, j in forced:
        seq += [i, j]
    seq += [v for v in range(len(D)) if v not in in_pair and v != 0]
    if seq[0] != 0:  # 0 sits in a pair: start the walk at it
        k = seq.index(0)
        pair_start = k - (k % 2)
        seq = seq[pair_start:] + seq[:pair_start]
    walk = seq + [seq[0]]
    return float(sum(D[a, b] for a, b in zip(walk, walk[1:])))


def hamiltonian_path(D: np.ndarray, *, solver: Solver | None = None) -> list:
    """Shortest Hamiltonian path over all nodes, free at both ends (eq. 14).

    A dummy node joined to every node at zero cost turns the path into a
    closed tour; the tour from the dummy, without it, is the path.

    Returns
    -------
    list of the n node indices in path order.
    """
    D = np.asarray(D, float)
    n = len(D)
    solver = solver or (lkh_short_path if n + 1 <= SHORT_PATH else lkh)
    if n == 1:
        return [0]
    ext = np.zeros((n + 1, n + 1))
    ext[1:, 1:] = D
    tour = _validated(solver(integer_weights(ext)), n + 1)
    return [v - 1 for v in tour[1:-1]]


def _validated(tour, n: int) -> list:
    tour = [int(v) for v in tour]
    if tour[-1] != tour[0]:
        tour = tour + [tour[0]]
    if tour[0] != 0:
        k = tour.index(0)
        tour = tour[k:-1] + tour[:k] + [0]
    if sorted(tour[:-1]) != list(range(n)):
        raise RuntimeError("solver returned an invalid tour")
    return tour
