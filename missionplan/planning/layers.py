"""Cut families in layers and the weak-duality certificate over every pair, found with a k-d tree.

The subtour LP's dual gives every node a value ``u_i`` (free) and every
cut ``S`` a value ``y_S >= 0``; for **any** such values

    2 sum(u) + 2 sum(y) - sum over all pairs e of max(0, r_e),
    r_e = u_i + u_j + sum(y_S : e crosses S) - d_e,

is at most every closed tour (weak duality; :mod:`missionplan.planning.subtour`
says why). Here the cuts come in *layers*: a layer labels each node with the
index of the one set of that layer it lies in, or -1, so the sets of a layer
are disjoint (connected components of one LP solution, say). A pair crosses
set ``a`` of a layer when exactly one of its ends is labelled ``a``, so its
cut sum is, layer by layer, ``y[lab_i] + y[lab_j]`` where the labels differ.

No pair is left out and none is sampled, yet no all-pairs matrix is built:
with ``rho_i = u_i + sum(y_S : S contains i)`` every pair's cut sum is at
most ``rho_i - u_i + rho_j - u_j`` (each set it crosses holds one of its
ends), so ``r_e <= rho_i + rho_j - d_e``, and a pair with ``r_e > 0`` has
``d_e < 2 max(rho_i, rho_j)``. A ball of radius ``2 rho_i`` around each node
(k-d tree) therefore holds every partner ``j`` with ``rho_j <= rho_i`` that
can matter, and each pair is taken from its end with the larger ``rho``.
"""

from __future__ import annotations

from itertools import chain

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["Layers", "positive_pairs", "sparse_certificate"]


class Layers:
    """Disjoint sets by layer: ``labels[l][i]`` is node ``i``'s set in layer ``l`` (or -1), ``sizes[l]`` sets."""

    def __init__(self, n: int):
        self.n = n
        self.labels: list[np.ndarray] = []
        self.sizes: list[int] = []

    @property
    def count(self) -> int:
        """Sets in all layers (their cut values come in this order)."""
        return int(sum(self.sizes))

    def add(self, labels, size: int) -> None:
        """A layer: ``labels`` (n,) ints in ``-1 .. size-1``."""
        lab = np.asarray(labels, np.int64)
        if lab.shape != (self.n,) or (size and (lab.min() < -1 or lab.max() >= size)):
            raise ValueError("a layer labels every node with -1 or a set index")
        self.labels.append(lab)
        self.sizes.append(int(size))

    def split(self, y) -> list[np.ndarray]:
        """``y`` (count,) clipped at 0, cut into layers, each with a trailing 0 for the label -1."""
        y = np.maximum(np.asarray(y, float), 0.0)
        ends = np.cumsum([0] + self.sizes)
        return [np.r_[y[a:b], 0.0] for a, b in zip(ends[:-1], ends[1:])]

    def _active(self, y):
        """(labels, values) of the layers with a positive value: the others add nothing."""
        return [(lab, ys) for lab, ys in zip(self.labels, self.split(y)) if ys.any()]

    def inside(self, y) -> np.ndarray:
        """``sum(y_S : S contains i)`` for every node."""
        out = np.zeros(self.n)
        for lab, ys in self._active(y):
            out += ys[lab]
        return out

    def crossing(self, y, i, j) -> np.ndarray:
        """``sum(y_S : pair (i, j) crosses S)`` for index arrays ``i``, ``j``."""
        out = np.zeros(len(i))
        for lab, ys in self._active(y):
            a, b = lab[i], lab[j]
            out += np.where(a != b, ys[a] + ys[b], 0.0)
        return out

    def masks(self) -> list[np.ndarray]:
        """Every set as a bool mask (count of them; for dense checks)."""
        return [lab == c for lab, k in zip(self.labels, self.sizes) for c in range(k)]


def positive_pairs(pts, u, layers: Layers, y, tree=None, lengths=None):
    """Every pair ``i < j`` of ``pts`` with ``r_e > 0``: (i, j, r_e), exactly (see the module docstring).

    ``lengths(i, j)``, if given, is a pair length no tour leg undercuts, at
    least the straight line (:class:`missionplan.geometry.detour.ClearanceDetours`):
    ``d_e`` is then that length. It only lowers ``r_e``, so the balls still hold
    every pair that matters; it is evaluated on the pairs positive by the straight line.
    """
    pts = np.asarray(pts, float)
    u = np.asarray(u, float)
    rho = u + layers.inside(y)
    tree = cKDTree(pts) if tree is None else tree
    src = np.flatnonzero(rho > 0)
    none = np.zeros(0, np.int64)
    if not len(src):
        return none, none, np.zeros(0)
    radius = 2.0 * rho[src] * (1.0 + 1e-9) + 1e-9  # a hair wider: rounding never drops a pair
    balls = tree.query_ball_point(pts[src], radius, return_sorted=False)
    counts = np.fromiter(map(len, balls), np.int64, len(balls))
    i = np.repeat(src, counts)
    j = np.fromiter(chain.from_iterable(balls), np.int64, int(counts.sum()))
    first = (rho[j] < rho[i]) | ((rho[j] == rho[i]) & (j > i))  # each pair once, from its larger rho
    i, j = i[first], j[first]
    r = u[i] + u[j] + layers.crossing(y, i, j) - np.linalg.norm(pts[i] - pts[j], axis=1)
    keep = r > 0
    i, j, r = i[keep], j[keep], r[keep]
    if lengths is not None and len(i):
        r = r + np.linalg.norm(pts[i] - pts[j], axis=1) - lengths(i, j)
        keep = r > 0
        i, j, r = i[keep], j[keep], r[keep]
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    return lo, hi, r


def sparse_certificate(pts, u, layers: Layers, y, tree=None, lengths=None) -> float:
    """``2 sum(u) + 2 sum(y) - sum(max(r_e, 0))`` over every pair: a proven lower bound on every tour."""
    _, _, r = positive_pairs(pts, u, layers, y, tree, lengths)
    return float(2.0 * np.sum(u) + 2.0 * np.maximum(np.asarray(y, float), 0.0).sum() - r.sum())
