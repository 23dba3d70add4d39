"""A proven lower bound on the tour: Held and Karp's bound, by the subtour LP.

Every mission visits the depot and every inspection point on a closed
path, and no path between two points is shorter than the straight line, so
the optimal obstacle-free (Euclidean) tour through them bounds every plan
from below. Nor is a leg shorter than the detour its clearance forces round
a convex obstacle the straight line would pass too near
(:mod:`missionplan.geometry.detour`, a closed-form bound on every path that
keeps the clearance), so the LP prices its near pairs with that length
instead (the bridge: 1.009 of the plan instead of 1.012; the gas station
1.054 instead of 1.099; pylon fields of 3,600 points 1.014 instead of
1.019); the certificate below holds for any pair lengths no leg undercuts.

The optimal tour's value is not known (that is a TSP); a *bound* on it is.
For penalties ``pi`` on the nodes, a tour's length equals its length under
``d(i, j) + pi[i] + pi[j]`` minus ``2 sum(pi)``, and a tour is a 1-tree
(a spanning tree of nodes 1..n-1 plus two edges of node 0), so

    L(pi) = (minimum 1-tree weight under d + pi) - 2 sum(pi)

is at most the optimal tour for **any** ``pi`` (Held and Karp 1970, 1971).
The best ``L`` over all ``pi`` is the value of the subtour LP, and that LP
is what is solved, its value proven by weak duality over every pair (any
node values and non-negative cut values certify a bound, whatever the LP
missed):

* up to :data:`LP_LIMIT` points on the full distance matrix
  (:mod:`missionplan.planning.subtour`; bridge: 0.995 of the straight-line
  tour in about 0.05 s, without numba);
* beyond, on sparse candidate pairs (nearest neighbours, nearest outside
  the point's cluster, the tour's edges) with cuts in layers: components of
  the support (the clusters' nested moats) and exact minimum cuts inside
  stretches of the tour; the certificate finds every pair that can lower it
  with a k-d tree (:mod:`missionplan.planning.sparse_subtour`,
  :mod:`missionplan.planning.layers`). Pylon grids: 0.993 of the
  straight-line tour at 3,600 points.

If HiGHS ever fails, subgradient ascent on exact 1-trees (``pi += t (degree
- 2)``, Polyak steps towards the LKH straight-line tour, halved after
``iterations / 30`` iterations without a gain, O(n^2) Prim per 1-tree, cut
to about :data:`WORK` pair evaluations) proves a bound instead, and beyond
:data:`DENSE_LIMIT` points a cheaper one: each node of a tour has two
edges, at least as long as its two nearest neighbours, so the tour is at
least half the sum of those two distances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .sparse_subtour import sparse_subtour_bound
from .subtour import subtour_bound

__all__ = ["TourBound", "held_karp_bound", "DENSE_LIMIT", "LP_LIMIT", "WORK", "MAX_ITERATIONS"]

#: Nodes up to which the bound is the subtour LP's certificate (its dense pair matrices are O(n^2)).
LP_LIMIT = 400

#: Most subgradient iterations.
MAX_ITERATIONS = 3000
#: Pair distances evaluated at most (all iterations together), which cuts the iterations on large scenes.
WORK = 2.0e8
#: Nodes beyond which the 1-tree is replaced by the nearest-neighbour degree bound.
DENSE_LIMIT = 20000


@dataclass(frozen=True)
class TourBound:
    """``value`` (metres, a proven lower bound), the ``method`` and the ascent's ``iterations``."""

    value: float
    method: str
    iterations: int


def held_karp_bound(points, upper: float, tour=None, lengths=None) -> TourBound:
    """Lower bound on every closed tour through ``points`` (k, 3), metres.

    Parameters
    ----------
    points : (k, 3)
        Depot first, then the inspection points.
    upper : float
        Length of some tour through them (the LKH straight-line tour): the
        ascent's target; the bound never exceeds it.
    tour : sequence of int, optional
        That tour, closed (``[0, ..., 0]``): its edges seed the LP's
        candidate pairs (default: the points in their order).
    lengths : callable, optional
        ``lengths(i, j)`` for index arrays: for each pair a length no leg
        between the two points undercuts, at least the straight line
        (:class:`missionplan.geometry.detour.ClearanceDetours`: the detour
        round an obstacle the straight line would pass too near). The LP
        prices its pairs with it (the near ones; every other pair keeps the
        straight line, which no leg undercuts either), and the bound is
        then not capped at ``upper``: a straight-line tour may not be
        flyable.
    """
    pts = np.ascontiguousarray(points, dtype=float)
    n = len(pts)
    if n < 3:
        two = 2.0 * float(np.linalg.norm(pts[1] - pts[0])) if n == 2 else 0.0
        return TourBound(two, "exact", 0)
    closed = list(range(n)) + [0] if tour is None else tour
    try:  # HiGHS did not reach an optimum (never seen): the older bounds below still hold
        return _subtour_lp(pts, upper, closed, lengths)
    except RuntimeError:
        pass
    if n > DENSE_LIMIT:
        return _nearest_neighbour_bound(pts)
    return _ascent(pts, upper)


def _subtour_lp(pts, upper: float, closed, lengths=None) -> TourBound:
    """The subtour LP's certificate: dense up to :data:`LP_LIMIT` points, on sparse candidate pairs beyond."""
    cap = upper if lengths is None else np.inf
    more = "" if lengths is None else ", clearance detours"
    if len(pts) > LP_LIMIT:
        value, rounds = sparse_subtour_bound(pts, closed, lengths)
        return TourBound(float(min(value, cap)), f"held-karp (sparse subtour LP{more})", rounds)
    D = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    if lengths is not None:
        e = _near_pairs(pts, closed)
        D[e[:, 0], e[:, 1]] = D[e[:, 1], e[:, 0]] = lengths(e[:, 0], e[:, 1])
    value, rounds, integral = subtour_bound(D, closed)
    name = "held-karp (optimal" if integral else "held-karp (subtour LP"
    return TourBound(float(min(value, cap)), f"{name}{more})", rounds)


#: Nearest neighbours per point whose pair lengths the dense LP takes with their detours (the bridge:
#: 10 already give the value of all pairs, 1.0089 of the plan; 6 give 1.0095).
DETOUR_NEIGHBOURS = 12


def _near_pairs(pts, closed) -> np.ndarray:
    """Pairs ``i < j``: each point's :data:`DETOUR_NEIGHBOURS` nearest and the tour's edges."""
    n = len(pts)
    k = min(DETOUR_NEIGHBOURS, n - 1)
    _, near = cKDTree(pts).query(pts, k + 1)
    t = np.asarray(closed, np.int64)
    e = np.c_[np.r_[np.repeat(np.arange(n), k), t[:-1]], np.r_[near[:, 1:].ravel(), t[1:]]]
    e = np.unique(np.sort(e, axis=1), axis=0)
    return e[e[:, 0] != e[:, 1]]


def _ascent(pts, upper: float) -> TourBound:
    """Held and Karp's subgradient ascent on exact 1-trees (the fallback if HiGHS fails)."""
    from ._hk_kernel import one_tree  # numba code: compiled on first use, cached

    n = len(pts)
    iters = int(min(MAX_ITERATIONS, max(1, WORK // (n * n))))
    patience = max(3, iters // 30)  # a slow step decay: fast halving stalls the ascent (bridge: 0.952 vs 0.994)
    pi = np.zeros(n)
    best = -np.inf
    lam, stale = 2.0, 0
    for it in range(iters):
        if lam < 1e-7:
            return TourBound(float(min(best, upper)), "held-karp", it)
        w, deg = one_tree(pts, pi)
        value = w - 2.0 * pi.sum()
        if value > best + 1e-9:
            best, stale = value, 0
        else:
            stale += 1
            if stale >= patience:
                lam, stale = lam / 2.0, 0
        g = (deg - 2).astype(float)
        norm = float(g @ g)
        if norm == 0.0:  # the 1-tree is a tour: the bound is the optimum
            return TourBound(float(min(best, upper)), "held-karp (optimal)", it + 1)
        step = lam * max(upper - value, 1e-9 * upper) / norm
        pi = pi + step * g
    return TourBound(float(min(best, upper)), "held-karp", iters)


def _nearest_neighbour_bound(pts: np.ndarray) -> TourBound:
    from scipy.spatial import cKDTree

    d, _ = cKDTree(pts).query(pts, k=3)
    return TourBound(float(0.5 * (d[:, 1] + d[:, 2]).sum()), "two nearest neighbours", 0)
