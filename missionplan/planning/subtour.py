"""The Held-Karp bound as the subtour LP, certified by weak duality on every pair of points.

Every closed tour through the points is an ``x`` with ``x_e`` in {0, 1},
two edges at each node and at least two across every cut, so the linear
programme

    min  sum d_e x_e   s.t.  x(delta(v)) = 2,  x(delta(S)) >= 2,  0 <= x_e <= 1

is at most the optimal tour (its value is Held and Karp's bound). Weak
duality makes *any* multipliers a certificate: for node values ``u``
(free), cut values ``y_S >= 0`` and

    r_e = u_i + u_j + sum(y_S : e crosses S) - d_e

over **all** pairs ``e = (i, j)``,

    2 sum(u) + 2 sum(y) - sum(max(r_e, 0))

is at most the LP's value, hence at most every tour (the ``max(r_e, 0)``
are the duals of ``x_e <= 1``, which make the multipliers feasible on every
pair). :func:`subtour_bound` solves the LP on a sparse candidate set (the
nearest neighbours and the given tour's edges) with HiGHS, adds violated
cuts (connected components, then the phase cuts of Stoer and Wagner's
minimum cut on the support graph with its whole edges contracted) and the
pairs whose ``r_e`` is positive, and returns the certificate of the last
LP's duals over all pairs: a proven bound whatever the LP missed.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ..lp import OPTIMAL, Highs

__all__ = ["subtour_bound", "certificate", "NEIGHBOURS", "MAX_ROUNDS"]

#: Nearest neighbours per point in the first candidate set.
NEIGHBOURS = 6
#: Most LP solves.
MAX_ROUNDS = 60
_EPS = 1e-7


def certificate(D: np.ndarray, u: np.ndarray, cuts: list, y: np.ndarray) -> float:
    """``2 sum(u) + 2 sum(y) - sum(max(r_e, 0))`` over every pair of the full matrix ``D``: a proven bound."""
    y = np.maximum(np.asarray(y, float), 0.0)
    r = _reduced(D, u, cuts, y)
    iu = np.triu_indices(len(D), 1)
    return float(2.0 * u.sum() + 2.0 * y.sum() - np.maximum(r[iu], 0.0).sum())


def _reduced(D, u, cuts, y) -> np.ndarray:
    """``r_e`` of every pair (n, n): ``u_i + u_j + sum(y_S : e crosses S) - d_e``, for ``y >= 0``.

    ``e`` crosses ``S`` when ``S_i + S_j - 2 S_i S_j`` is 1, so the cut sum is ``a_i + a_j - 2 (S^T Y S)_ij``.
    """
    r = u[:, None] + u[None, :] - D
    on = np.flatnonzero(y > 0)
    if len(on):
        S = np.array([cuts[c] for c in on], float)
        a = S.T @ y[on]
        r += a[:, None] + a[None, :] - 2.0 * np.einsum("ci,cj->ij", S * y[on, None], S)  # no BLAS threads
    return r


def subtour_bound(D: np.ndarray, tour) -> tuple[float, int, bool]:
    """(proven lower bound on every closed tour under ``D``, LP solves, whether the LP's optimum is a tour).

    ``tour`` is a closed tour ``[0, ..., 0]``. When the last LP's solution
    is all zeros and ones and passes every cut it is a tour, so the bound is
    the optimal tour's length.
    """
    n = len(D)
    k = min(NEIGHBOURS, n - 1)
    nearest = np.argsort(D + np.diag(np.full(n, np.inf)), axis=1)[:, :k]
    t = np.asarray(tour)
    a = np.r_[np.repeat(np.arange(n), k), t[:-1]]
    b = np.r_[nearest.ravel(), t[1:]]
    edges = np.unique(np.sort(np.c_[a, b], axis=1), axis=0)
    lp = _LP(D, edges[edges[:, 0] != edges[:, 1]])
    rounds, done = 0, False
    while not done and rounds < MAX_ROUNDS:
        rounds += 1
        u, y = lp.solve()
        new = _violated(n, lp.edges, lp.x)
        priced = _priced(D, u, lp.cuts, y, lp.edges)
        done = not new and not len(priced)
        lp.add_edges(priced)
        lp.add_cuts(new)
    integral = done and bool(np.all((lp.x < _EPS) | (lp.x > 1.0 - _EPS)))
    return certificate(D, u, lp.cuts, y), rounds, integral


class _LP:
    """The subtour LP in HiGHS, grown by columns (pairs) and rows (cuts) and re-solved from its last basis."""

    def __init__(self, D, edges):
        self.D, self.n = D, len(D)
        self.edges = np.zeros((0, 2), int)
        self.cuts: list = []
        self.h = Highs()  # silent; the LP grows and re-solves from its last basis
        self.h.addRows(self.n, np.full(self.n, 2.0), np.full(self.n, 2.0), 0, np.zeros(self.n, np.int32),
                       np.zeros(0, np.int32), np.zeros(0))
        self.add_edges(edges)

    def add_edges(self, edges) -> None:
        """Columns for ``edges`` (k, 2): their two degree rows and every cut row they cross."""
        if not len(edges):
            return
        rows = [[int(i), int(j)] + [self.n + c for c, S in enumerate(self.cuts) if S[i] != S[j]] for i, j in edges]
        starts = np.cumsum([0] + [len(r) for r in rows[:-1]]).astype(np.int32)
        index = np.array([v for r in rows for v in r], np.int32)
        k = len(edges)
        self.h.addCols(k, self.D[edges[:, 0], edges[:, 1]], np.zeros(k), np.ones(k), len(index), starts, index,
                       np.ones(len(index)))
        self.edges = np.r_[self.edges, edges]

    def add_cuts(self, cuts) -> None:
        """Rows ``x(delta(S)) >= 2``, one per bool mask."""
        if not cuts:
            return
        cols = [np.flatnonzero(S[self.edges[:, 0]] != S[self.edges[:, 1]]).astype(np.int32) for S in cuts]
        starts = np.cumsum([0] + [len(c) for c in cols[:-1]]).astype(np.int32)
        index = np.concatenate(cols)
        k = len(cuts)
        self.h.addRows(k, np.full(k, 2.0), np.full(k, np.inf), len(index), starts, index, np.ones(len(index)))
        self.cuts.extend(cuts)

    def solve(self):
        """Solve from the last basis: (node duals u, cut duals y); ``self.x`` the pairs' values."""
        self.x, u, y = solve_highs(self.h, self.n, "subtour LP")
        return u, y


def solve_highs(h, n: int, what: str):
    """Run HiGHS from its last basis: (column values, first ``n`` row duals, the other row duals)."""
    h.run()
    if h.getModelStatus() != OPTIMAL:  # the tour's edges keep it feasible
        raise RuntimeError(f"{what}: {h.getModelStatus()}")
    sol = h.getSolution()
    dual = np.asarray(sol.row_dual)
    return np.asarray(sol.col_value), dual[:n], dual[n:]


def _violated(n, edges, x) -> list:
    """Node sets S (bool masks) with ``x(delta(S)) < 2``: components of the support, else minimum-cut phases."""
    on = x > _EPS
    g = csr_matrix((x[on], (edges[on, 0], edges[on, 1])), shape=(n, n))
    k, label = connected_components(g, directed=False)
    if k > 1:
        return [label == c for c in range(k)]
    whole = x > 1.0 - _EPS  # contract the edges every tour of the support uses: paths become single nodes
    _, group = connected_components(csr_matrix((np.ones(whole.sum()), (edges[whole, 0], edges[whole, 1])),
                                               shape=(n, n)), directed=False)
    k = group.max() + 1
    W = np.zeros((k, k))
    ga, gb = group[edges[on, 0]], group[edges[on, 1]]
    np.add.at(W, (ga, gb), x[on])
    np.add.at(W, (gb, ga), x[on])
    np.fill_diagonal(W, 0.0)
    return [np.isin(group, np.flatnonzero(side)) for side in _phase_cuts(W) if 1 <= side.sum() < k]


def _phase_cuts(W: np.ndarray) -> list:
    """Stoer and Wagner's phases on the weighted graph ``W``: every cut of a phase lighter than 2 (bool masks)."""
    k = len(W)
    W = W.copy()
    members = np.eye(k, dtype=bool)  # members[v]: the original (contracted) nodes merged into v
    alive = np.ones(k, bool)
    out = []
    while alive.sum() > 1:
        inside = ~alive.copy()
        key = np.where(alive, 0.0, -np.inf)
        order = []
        for _ in range(int(alive.sum())):
            v = int(np.argmax(np.where(inside, -np.inf, key)))
            order.append(v)
            inside[v] = True
            key += W[v]
        s, t = order[-2], order[-1]
        if W[t].sum() < 2.0 - 1e-6:  # the cut of the phase: t's members against the rest
            out.append(members[t].copy())
        W[s] += W[t]
        W[:, s] += W[:, t]
        W[s, s] = 0.0
        W[t] = W[:, t] = 0.0
        members[s] |= members[t]
        alive[t] = False
    return out


def _priced(D, u, cuts, y, edges) -> np.ndarray:
    """Pairs outside ``edges`` with a positive ``r_e``: the LP would use them."""
    n = len(D)
    r = _reduced(D, u, cuts, np.maximum(y, 0.0))
    r[edges[:, 0], edges[:, 1]] = r[edges[:, 1], edges[:, 0]] = -np.inf
    i, j = np.triu_indices(n, 1)
    keep = np.flatnonzero(r[i, j] > 1e-9)
    return np.c_[i[keep], j[keep]]
