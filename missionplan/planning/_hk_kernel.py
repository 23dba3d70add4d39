"""Compiled core of :mod:`missionplan.planning.bound`: one minimum 1-tree (numba, ``cache=True``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def one_tree(pts, pi):  # pragma: no cover - compiled
    """Weight and degrees of the minimum 1-tree under ``d(i, j) + pi[i] + pi[j]``.

    A minimum spanning tree of nodes 1..n-1 (Prim, O(n^2), distances computed
    on the fly so memory stays O(n)) plus the two cheapest edges of node 0.
    """
    n = pts.shape[0]
    deg = np.zeros(n, np.int64)
    best = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    done = np.zeros(n, np.bool_)
    done[0] = True
    total = 0.0
    cur = 1
    done[cur] = True
    for _ in range(n - 2):
        nxt = -1
        low = np.inf
        for j in range(1, n):
            if done[j]:
                continue
            dx = pts[cur, 0] - pts[j, 0]
            dy = pts[cur, 1] - pts[j, 1]
            dz = pts[cur, 2] - pts[j, 2]
            w = math.sqrt(dx * dx + dy * dy + dz * dz) + pi[cur] + pi[j]
            if w < best[j]:
                best[j] = w
                parent[j] = cur
            if best[j] < low:
                low = best[j]
                nxt = j
        done[nxt] = True
        total += low
        deg[nxt] += 1
        deg[parent[nxt]] += 1
        cur = nxt
    # node 0: its two cheapest edges
    a = np.inf
    b = np.inf
    ia = -1
    ib = -1
    for j in range(1, n):
        dx = pts[0, 0] - pts[j, 0]
        dy = pts[0, 1] - pts[j, 1]
        dz = pts[0, 2] - pts[j, 2]
        w = math.sqrt(dx * dx + dy * dy + dz * dz) + pi[0] + pi[j]
        if w < a:
            b, ib = a, ia
            a, ia = w, j
        elif w < b:
            b, ib = w, j
    total += a + b
    deg[0] = 2
    deg[ia] += 1
    deg[ib] += 1
    return total, deg


@njit(cache=True)
def phase_cuts(W):  # pragma: no cover - compiled
    """Stoer and Wagner's phases on the dense weights ``W`` (k, k): every phase cut lighter than 2 (bool rows).

    The same phases as :func:`missionplan.planning.subtour._phase_cuts`, compiled.
    """
    k = W.shape[0]
    W = W.copy()
    members = np.eye(k, dtype=np.bool_)
    alive = np.ones(k, np.bool_)
    out = np.zeros((k, k), np.bool_)
    found = 0
    key = np.zeros(k)
    inside = np.zeros(k, np.bool_)
    for left in range(k, 1, -1):
        for v in range(k):
            inside[v] = not alive[v]
            key[v] = 0.0
        s = -1
        t = -1
        for _ in range(left):
            best = -np.inf
            v = -1
            for j in range(k):
                if not inside[j] and key[j] > best:
                    best = key[j]
                    v = j
            s, t = t, v
            inside[v] = True
            for j in range(k):
                key[j] += W[v, j]
        cut = 0.0
        for j in range(k):
            cut += W[t, j]
        if cut < 2.0 - 1e-6:
            out[found] = members[t]
            found += 1
        for j in range(k):
            W[s, j] += W[t, j]
            W[j, s] += W[j, t]
        W[s, s] = 0.0
        for j in range(k):
            W[t, j] = 0.0
            W[j, t] = 0.0
        for j in range(k):
            members[s, j] = members[s, j] or members[t, j]
        alive[t] = False
    return out[:found]
