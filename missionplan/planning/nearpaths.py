"""Shortest paths on a large roadmap without an all-terminals matrix.

On a scene of thousands of points a dense terminal-to-terminal matrix (and
Dijkstra's predecessor matrix beside it, terminals x nodes) no longer fits
in memory: 14,400 points on a 30,000-node roadmap would need about 7 GB.
:func:`near_closure` runs Dijkstra from the terminals in chunks, each
search stopped at ``limit`` metres, and keeps only the terminal pairs
within it, as one sparse matrix. Pairs beyond the limit get a stand-in
length: the larger of the limit and the straight line (never more than
the roadmap length). Node chains are searched again, only for the legs a
tour actually flies (:meth:`NearClosure.chains`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ..errors import MemoryLimitError
from .paths import walk_predecessors

__all__ = ["NearClosure", "near_closure", "available_memory", "check_memory", "CHUNK_BYTES"]

#: Scratch memory of one chunk of Dijkstra searches (distances or predecessors), bytes.
CHUNK_BYTES = 64 * 2**20


@dataclass(frozen=True, eq=False)
class NearClosure:
    """Terminal-to-terminal roadmap lengths up to ``limit`` metres, sparse.

    Attributes
    ----------
    terminals : (t,) int
        Roadmap node index of each terminal.
    points : (t, 3)
        Terminal coordinates (for the stand-in length of far pairs).
    limit : float
        Search radius, metres (inf: every searched row is complete).
    near : csr_matrix (t, t)
        ``1 + length`` of each pair found within the limit (the offset keeps
        coincident terminals apart from missing entries); symmetric.
    graph : csr_matrix
        The roadmap, searched again for the chains of flown legs.
    """

    terminals: np.ndarray
    points: np.ndarray
    limit: float
    near: csr_matrix
    graph: object

    def lengths(self, a, b) -> np.ndarray:
        """Length (or stand-in) of each pair ``a[i], b[i]`` of terminal indices, metres."""
        a = np.asarray(a, int)
        b = np.asarray(b, int)
        v = np.asarray(self.near[a, b]).ravel()
        return self._fill(v, self.points[a], self.points[b], a == b)

    def block(self, idx) -> np.ndarray:
        """Dense lengths (or stand-ins) among the terminals ``idx`` (k, k), metres."""
        idx = np.asarray(idx, int)
        v = self.near[idx][:, idx].toarray()
        p = self.points[idx]
        return self._fill(v, p[:, None], p[None], np.eye(len(idx), dtype=bool))

    def _fill(self, v, pa, pb, same) -> np.ndarray:
        stand_in = np.maximum(self.limit, np.linalg.norm(pa - pb, axis=-1)) if np.isfinite(self.limit) else np.inf
        out = np.where(v > 0, v - 1.0, stand_in)
        return np.where(same, 0.0, out)

    def chains(self, pairs) -> list[list[int]]:
        """Roadmap node chains from terminal ``a`` to terminal ``b`` for each pair.

        Sources are searched in chunks, each stopped just beyond the longest
        length it needs (unlimited for pairs beyond ``limit``).
        """
        if not len(pairs):
            return []
        a = np.array([int(p[0]) for p in pairs])
        b = np.array([int(p[1]) for p in pairs])
        srcs, group = np.unique(a, return_inverse=True)
        raw = np.asarray(self.near[a, b]).ravel()
        pair_len = np.where(raw > 0, raw - 1.0, np.inf)  # beyond the limit (or not searched): unlimited
        need = np.full(len(srcs), -np.inf)
        np.maximum.at(need, group, pair_len)
        by_src: dict[int, list[int]] = {}
        for k, g in enumerate(group.tolist()):
            by_src.setdefault(int(srcs[g]), []).append(k)
        out: list = [None] * len(pairs)
        order = np.argsort(need, kind="stable")
        step = max(1, CHUNK_BYTES // (12 * self.graph.shape[0]))
        for c in range(0, len(order), step):
            part = srcs[order[c : c + step]]
            reach = float(need[order[c : c + step]].max())
            reach = reach * (1 + 1e-9) + 1e-9 if np.isfinite(reach) else np.inf
            _, pred = dijkstra(self.graph, directed=True, indices=self.terminals[part], return_predecessors=True,
                               limit=reach)
            for row, s in enumerate(part.tolist()):
                for k in by_src[s]:
                    out[k] = walk_predecessors(pred[row], int(self.terminals[s]), int(self.terminals[b[k]]))
        return out


def near_closure(graph, terminals, points, limit: float, sources=None, on_chunk=None, nodes=None) -> NearClosure:
    """Dijkstra from ``sources`` (default every terminal), ``limit`` metres, in chunks.

    ``on_chunk(done, total)`` is called after each chunk (progress). With
    ``nodes`` (every node's position; edge weights are segment lengths) and
    a finite ``limit``, each chunk searches only the nodes within ``limit``
    of its sources in a straight line: a path no longer than ``limit``
    never leaves that ball, so the distances are the same, bit for bit
    (each is the same minimum over the same neighbours), but the search
    and its output no longer span the whole roadmap (at 57,600 points the
    dense rows, sources x all nodes, were most of this step).
    """
    terminals = np.asarray(terminals, int)
    t = len(terminals)
    src = np.arange(t) if sources is None else np.unique(np.asarray(sources, int))
    n = graph.shape[0]
    step = max(1, CHUNK_BYTES // (8 * n))
    local = _Local(graph, terminals, nodes, limit) if nodes is not None and np.isfinite(limit) else None
    rows, cols, vals = [], [], []
    for c in range(0, len(src), step):
        part = src[c : c + step]
        if local is None:
            d, which = dijkstra(graph, directed=True, indices=terminals[part], limit=limit)[:, terminals], None
        else:
            d, which = local.search(part)  # columns: the terminals in the ball, ascending
        r, k = np.nonzero(np.isfinite(d))
        rows.append(part[r].astype(np.int32))
        cols.append((k if which is None else which[k]).astype(np.int32))
        vals.append(d[r, k] + 1.0)
        if on_chunk is not None:
            on_chunk(min(c + step, len(src)), len(src))
    near = csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(t, t))
    near = near.maximum(near.T).tocsr()
    return NearClosure(terminals=terminals, points=np.asarray(points, float), limit=float(limit), near=near, graph=graph)


class _Local:
    """Dijkstra from some terminals on the roadmap's nodes within ``limit`` of them (a k-d tree of the nodes)."""

    def __init__(self, graph, terminals, nodes, limit: float):
        self.graph, self.terminals, self.limit = graph, terminals, float(limit)
        self.nodes = np.asarray(nodes, float)
        self.tree = cKDTree(self.nodes)
        self.slot = np.full(graph.shape[0], -1)  # node -> terminal index (-1: not a terminal)
        self.slot[terminals] = np.arange(len(terminals))
        self.reach = self.limit * (1 + 1e-9) + 1e-9  # a hair wider: rounding never drops a node

    def search(self, part) -> tuple[np.ndarray, np.ndarray]:
        """(distances (len(part), m) to the m terminals in the ball, those terminals' indices)."""
        balls = self.tree.query_ball_point(self.nodes[self.terminals[part]], self.reach, return_sorted=False)
        idx = np.unique(np.concatenate([np.asarray(b, np.int64) for b in balls]))
        sub = self.graph[idx][:, idx]
        at = np.searchsorted(idx, self.terminals[part])
        d = dijkstra(sub, directed=True, indices=at, limit=self.limit)
        keep = np.flatnonzero(self.slot[idx] >= 0)
        return d[:, keep], self.slot[idx[keep]]


def available_memory() -> float:
    """Bytes of memory available to this process (Linux ``MemAvailable``; else free pages; inf if unknown)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def check_memory(estimate: float, what: str, knob: str, available: float | None = None) -> None:
    """Raise :class:`MemoryLimitError` when ``estimate`` bytes exceed the available memory."""
    have = available_memory() if available is None else available
    if estimate > have:
        raise MemoryLimitError(what, estimate, have, knob)
