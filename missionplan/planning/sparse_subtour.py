"""The subtour LP on a sparse candidate set, for scenes of any size, certified over every pair.

The LP of :mod:`missionplan.planning.subtour` (degree 2 at every node, every
cut crossed twice, ``0 <= x_e <= 1``) is solved here on pairs from a k-d
tree (each point's :data:`NEIGHBOURS` nearest, its :data:`FAR` nearest
outside its cluster of nearest neighbours, and the given tour's edges,
which keep every LP feasible), never on a dense matrix. Cuts are added in
layers (:class:`missionplan.planning.layers.Layers`): the connected
components of the LP's support while there is more than one. On clustered
scenes these are exactly the "moats" of the Held-Karp dual: the LP's cut
value ``y_S`` on a cluster's component is the width of a band around it
that every tour crosses twice, and later components (groups of clusters)
nest. Once the support is connected, every round also adds the exact
minimum cuts found inside stretches of :data:`REGION` points of the tour
(the rest shrunk to one node) and the pairs outside the candidate set whose
reduced value ``r_e`` is positive, and re-solves from the basis, until
nothing is added or the round budget is spent (:data:`MAX_ROUNDS`, at most
:data:`WORK` point-rounds, at least :data:`MIN_ROUNDS`; no clock, so the
value is the same on every run).

Whatever the LP missed (cuts it did not find, pairs it never saw, the round
budget), the reported value is the best weak-duality certificate of its
duals over **all** pairs (:func:`missionplan.planning.layers.sparse_certificate`),
so it is a proven lower bound on every closed tour.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..lp import Highs
from .layers import Layers, positive_pairs
from .subtour import solve_highs

__all__ = ["sparse_subtour_bound", "NEIGHBOURS", "MAX_ROUNDS"]

#: Nearest neighbours per point in the first candidate set.
NEIGHBOURS = 8
#: Nearest points searched for each point's :data:`FAR` nearest outside its cluster ...
FAR_SEARCH = 40
#: ... (pairs between clusters: without them pricing adds thousands of pairs and the LP re-converges).
FAR = 4
#: Most LP solves (3,600 pylon points converge in about 26, 14,400 in 37) ...
MAX_ROUNDS = 60
#: ... but at most about this many point-solves in all (14,400 points: 20 solves, 0.9907 of the LKH tour) ...
WORK = 300_000
#: ... and at least this many (57,600 points: 0.9916 after 16, 0.9939 converged after 38).
MIN_ROUNDS = 16
#: Points per stretch of the tour in which violated cuts are searched exactly.
REGION = 200
#: Most nodes of the whole contracted support searched for cuts when the stretches find none.
WHOLE_LIMIT = 1500
#: Most pairs priced in per round, per point.
PRICE_PER_POINT = 2
_EPS = 1e-7



def sparse_subtour_bound(pts, tour, lengths=None) -> tuple[float, int]:
    """(proven lower bound on every closed tour through ``pts`` (n, 3), LP solves).

    ``tour`` is a closed tour ``[0, ..., 0]`` through all of them;
    ``lengths(i, j)`` optional pair lengths no leg undercuts (default: the straight line).
    """
    pts = np.ascontiguousarray(pts, dtype=float)
    n = len(pts)
    tree = cKDTree(pts)
    lp = _SparseLP(pts, _candidates(pts, tree, tour), lengths)
    position = np.empty(n, np.int64)
    position[np.asarray(tour, np.int64)[:-1]] = np.arange(n)
    limit = max(MIN_ROUNDS, min(MAX_ROUNDS, int(WORK // n)))
    rounds, best = 0, -np.inf
    while rounds < limit:
        rounds += 1
        u, y = lp.solve()
        k, label = _components(n, lp.edges, lp.x)
        if k > 1 and rounds < limit:  # first join the pieces: their moats
            lp.add_layer(label, k)
            continue
        i, j, r = positive_pairs(pts, u, lp.layers, y, tree, lengths)
        best = max(best, float(2.0 * u.sum() + 2.0 * np.maximum(y, 0.0).sum() - r.sum()))
        layers = [] if k > 1 else _disjoint_layers(n, _cuts(lp.edges, lp.x, position, rounds))
        new = _fresh(n, lp, i, j, r)
        if not layers and not len(new):
            break
        for lab in layers:
            lp.add_layer(lab, int(lab.max()) + 1)
        lp.add_edges(new)
    return best, rounds


def _candidates(pts, tree, tour) -> np.ndarray:
    """Pairs (m, 2), ``i < j``: each point's nearest neighbours, its nearest outside its cluster, the tour's edges.

    A cluster is a connected component of the nearest-neighbour pairs (a
    pylon's points, say); the pairs between clusters are the ones the LP
    needs to join them, and the nearest neighbours alone miss them.
    """
    n = len(pts)
    k = min(NEIGHBOURS, n - 1)
    wide = min(FAR_SEARCH, n - 1)
    _, near = tree.query(pts, k=wide + 1)
    near = near[:, 1:]
    rows = np.repeat(np.arange(n), k)
    _, cluster = connected_components(csr_matrix((np.ones(n * k), (rows, near[:, :k].ravel())), shape=(n, n)),
                                      directed=False)
    away = cluster[near] != cluster[:, None]
    rank = np.cumsum(away, axis=1)
    far = away & (rank <= FAR)
    t = np.asarray(tour, np.int64)
    a = np.r_[rows, np.nonzero(far)[0], t[:-1]]
    b = np.r_[near[:, :k].ravel(), near[far], t[1:]]
    e = np.unique(np.sort(np.c_[a, b], axis=1), axis=0)
    return e[e[:, 0] != e[:, 1]]


def _components(n, edges, x):
    on = x > _EPS
    g = csr_matrix((x[on], (edges[on, 0], edges[on, 1])), shape=(n, n))
    return connected_components(g, directed=False)


def _cuts(edges, x, position, rounds) -> list:
    """Violated cuts of a connected support: in stretches of the tour, else over the whole shrunk support."""
    sets = _region_cuts(edges, x, position, (rounds % 2) * (REGION // 2))
    return sets if sets else _whole_cuts(edges, x, len(position))


def _whole_cuts(edges, x, n) -> list:
    """Stoer-Wagner phase cuts lighter than 2 of the whole support with its whole edges contracted, when that
    leaves at most :data:`WHOLE_LIMIT` nodes (a line of pylons: a half of it is no stretch's set); each as its
    smaller side."""
    from ._hk_kernel import phase_cuts  # numba code: compiled on first use, cached (large scenes only)

    on = x > _EPS
    e, w = edges[on], x[on]
    group, k = _contract(n, e[:, 0], e[:, 1], w)
    if k > WHOLE_LIMIT:
        return []
    W = np.zeros((k, k))
    np.add.at(W, (group[e[:, 0]], group[e[:, 1]]), w)
    np.add.at(W, (group[e[:, 1]], group[e[:, 0]]), w)
    np.fill_diagonal(W, 0.0)
    out = []
    for side in phase_cuts(W):
        S = side[group]
        S = S if 2 * S.sum() <= n else ~S
        if 0 < S.sum() < n:
            out.append(np.flatnonzero(S))
    return out


def _region_cuts(edges, x, position, shift) -> list:
    """Violated cuts inside stretches of :data:`REGION` points along the tour, the rest of the points shrunk to one.

    In a stretch's support graph (whole edges contracted, every point outside
    it one node) each phase cut of Stoer and Wagner lighter than 2 not
    holding that node is a set of the stretch whose cut in the whole graph
    weighs the same: a violated subtour constraint.
    """
    from ._hk_kernel import phase_cuts  # numba code: compiled on first use, cached (large scenes only)

    n = len(position)
    on = x > _EPS
    e, w = edges[on], x[on]
    stretch = (position + shift) // REGION
    order = np.argsort(stretch, kind="stable")
    bounds = np.searchsorted(stretch[order], np.arange(stretch.max() + 2))
    local = np.empty(n, np.int64)
    out = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        nodes = order[a:b]
        if len(nodes) < 3:
            continue
        local.fill(-1)
        local[nodes] = np.arange(len(nodes))
        la, lb = local[e[:, 0]], local[e[:, 1]]
        touch = (la >= 0) | (lb >= 0)
        group, k = _contract(len(nodes), la, lb, w)
        ga = np.where(la >= 0, group[np.maximum(la, 0)], k)[touch]
        gb = np.where(lb >= 0, group[np.maximum(lb, 0)], k)[touch]
        W = np.zeros((k + 1, k + 1))
        np.add.at(W, (ga, gb), w[touch])
        np.add.at(W, (gb, ga), w[touch])
        np.fill_diagonal(W, 0.0)
        for side in phase_cuts(W):
            side = ~side if side[k] else side
            S = nodes[side[group]]
            if 0 < len(S) < n:  # a stretch holding every point: its whole is no cut
                out.append(S)
    return out


def _contract(m, la, lb, w):
    """Groups of a stretch's ``m`` points joined by whole edges (x = 1) inside it, and their count."""
    whole = (la >= 0) & (lb >= 0) & (w > 1.0 - _EPS)
    k, group = connected_components(csr_matrix((np.ones(whole.sum()), (la[whole], lb[whole])), shape=(m, m)),
                                    directed=False)
    return group, k


def _disjoint_layers(n, sets) -> list:
    """The sets (index arrays) as few layers of disjoint sets: each goes to the first layer it fits."""
    layers: list[np.ndarray] = []
    for S in sets:
        for lab in layers:
            if not (lab[S] >= 0).any():
                lab[S] = lab.max() + 1
                break
        else:
            lab = np.full(n, -1, np.int64)
            lab[S] = 0
            layers.append(lab)
    return layers


def _fresh(n, lp, i, j, r) -> np.ndarray:
    """Of the pairs with a positive ``r_e``, those not yet in the LP (the most positive first, a few per point)."""
    fresh = ~np.isin(i * n + j, lp.keys)
    i, j, r = i[fresh], j[fresh], r[fresh]
    cap = PRICE_PER_POINT * n
    if len(r) > cap:
        top = np.argsort(-r, kind="stable")[:cap]
        i, j = i[top], j[top]
    return np.c_[i, j]


class _SparseLP:
    """The subtour LP in HiGHS on candidate pairs, grown by columns (pairs) and layers of cut rows."""

    def __init__(self, pts, edges, lengths=None):
        self.pts, self.n = pts, len(pts)
        self.lengths = lengths
        self.layers = Layers(self.n)
        self.offsets: list[int] = []
        self.edges = np.zeros((0, 2), np.int64)
        self.keys = np.zeros(0, np.int64)
        self.h = Highs()  # silent; the LP grows and re-solves from its last basis
        n = self.n
        self.h.addRows(n, np.full(n, 2.0), np.full(n, 2.0), 0, np.zeros(n, np.int32), np.zeros(0, np.int32),
                       np.zeros(0))
        self.add_edges(edges)

    def _entries(self, edges):
        """(column within ``edges``, row) of every nonzero: the two degree rows and each cut row it crosses."""
        m = len(edges)
        cols = [np.arange(m), np.arange(m)]
        rows = [edges[:, 0], edges[:, 1]]
        for off, lab in zip(self.offsets, self.layers.labels):
            a, b = lab[edges[:, 0]], lab[edges[:, 1]]
            cross = a != b
            for side in (a, b):
                k = np.flatnonzero(cross & (side >= 0))
                cols.append(k)
                rows.append(off + side[k])
        return np.concatenate(cols), np.concatenate(rows)

    def add_edges(self, edges) -> None:
        """Columns for ``edges`` (k, 2), ``i < j``."""
        edges = np.asarray(edges, np.int64).reshape(-1, 2)
        if not len(edges):
            return
        col, row = self._entries(edges)
        order = np.argsort(col, kind="stable")
        starts = np.searchsorted(col[order], np.arange(len(edges))).astype(np.int32)
        if self.lengths is None:
            cost = np.linalg.norm(self.pts[edges[:, 0]] - self.pts[edges[:, 1]], axis=1)
        else:
            cost = self.lengths(edges[:, 0], edges[:, 1])
        k = len(edges)
        self.h.addCols(k, cost, np.zeros(k), np.ones(k), len(row), starts, row[order].astype(np.int32),
                       np.ones(len(row)))
        self.edges = np.r_[self.edges, edges]
        self.keys = np.sort(np.r_[self.keys, edges[:, 0] * self.n + edges[:, 1]])

    def add_layer(self, labels, size: int) -> None:
        """Rows ``x(delta(S)) >= 2`` for the ``size`` disjoint sets of ``labels`` (n,)."""
        lab = np.asarray(labels, np.int64)
        a, b = lab[self.edges[:, 0]], lab[self.edges[:, 1]]
        cross = a != b
        rows, cols = [], []
        for side in (a, b):
            k = np.flatnonzero(cross & (side >= 0))
            rows.append(side[k])
            cols.append(k)
        row, col = np.concatenate(rows), np.concatenate(cols)
        order = np.argsort(row, kind="stable")
        starts = np.searchsorted(row[order], np.arange(size)).astype(np.int32)
        self.h.addRows(size, np.full(size, 2.0), np.full(size, np.inf), len(row), starts,
                       col[order].astype(np.int32), np.ones(len(row)))
        self.offsets.append(self.n + self.layers.count)
        self.layers.add(lab, size)

    def solve(self):
        """Solve from the last basis: (node duals u, cut duals y); ``self.x`` the pairs' values."""
        self.x, u, y = solve_highs(self.h, self.n, "sparse subtour LP")
        return u, y
