"""Shortest paths between terminals, and straightened legs.

:func:`shortest_path_closure` runs Dijkstra from every terminal at once
(``scipy.sparse.csgraph``) and gives the terminal-to-terminal length matrix
and the node chain behind each entry (the paper's Section 3.2).

Roadmap chains zig-zag between random samples. :func:`smooth_chains`
replaces each chain by its shortest sub-chain of straight segments that
keep ``clearance`` (a shortest path over the chain's mutually visible
vertex pairs, which is never longer than "shortcut to the farthest visible
node and repeat"), so two points in plain sight are joined by one straight
leg. :func:`tighten` then pulls the remaining corners towards the straight
line between their neighbours while the legs stay clear, like a string
pulled taut around the obstacles.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ..geometry.polyline import polyline_length
from ..geometry.obstacles import ObstacleSet, segments_clearance_ok
from .roadmap import Roadmap

__all__ = ["Closure", "shortest_path_closure", "chain", "walk_predecessors", "smooth_chains", "tighten", "polyline_length"]


@dataclass(frozen=True, eq=False)
class Closure:
    """Terminal-to-terminal shortest paths on a roadmap.

    Attributes
    ----------
    terminals : (t,) int
        Roadmap node indices of the terminals.
    length : (t, t)
        Roadmap shortest-path lengths, metres (inf where unreachable, or
        beyond ``limit`` in a row not yet made exact).
    predecessors : (t, n) int
        Dijkstra predecessor of each node from each terminal (-9999: none).
    limit : float
        Search radius of the first Dijkstra pass (inf: every row is exact).
    graph : csr_matrix or None
        The roadmap graph, kept to make rows exact on demand.
    exact : (t,) bool
        Rows searched without a limit.
    """

    terminals: np.ndarray
    length: np.ndarray
    predecessors: np.ndarray
    limit: float = np.inf
    graph: object = None
    exact: np.ndarray | None = None

    def make_exact(self, rows) -> None:
        """Search the given terminal rows again without the limit (in place)."""
        rows = np.unique(np.asarray(rows, int))
        if self.exact is None or not len(rows):
            return
        rows = rows[~self.exact[rows]]
        if not len(rows):
            return
        dist, pred = dijkstra(self.graph, directed=False, indices=self.terminals[rows], return_predecessors=True)
        self.length[rows] = dist[:, self.terminals]
        self.length[:, rows] = np.minimum(self.length[:, rows], dist[:, self.terminals].T)
        self.predecessors[rows] = pred
        self.exact[rows] = True

    def chains(self, pairs) -> list[list[int]]:
        """Roadmap node chains of the shortest paths between terminal pairs ``(a, b)``."""
        return [chain(self, int(a), int(b)) for a, b in pairs]


def shortest_path_closure(roadmap: Roadmap, terminals=None, *, limit: float = np.inf) -> Closure:
    """Dijkstra from each terminal (default: all of the roadmap's terminals).

    With a finite ``limit`` each search stops at that path length, which is
    much cheaper on long scenes; entries beyond it are inf until
    :meth:`Closure.make_exact` (which :func:`chain` calls when it needs to).
    """
    term = np.arange(roadmap.n_terminals) if terminals is None else np.asarray(terminals)
    graph = roadmap.graph
    dist, pred = dijkstra(graph, directed=True, indices=term, return_predecessors=True, limit=limit)  # graph is symmetric
    if np.isinf(limit):
        return Closure(terminals=term, length=dist[:, term], predecessors=pred)
    return Closure(terminals=term, length=dist[:, term], predecessors=pred, limit=float(limit), graph=graph,
                   exact=np.zeros(len(term), bool))


def chain(closure: Closure, a: int, b: int) -> list[int]:
    """Roadmap node indices of the shortest path from terminal ``a`` to terminal ``b``."""
    if closure.exact is not None and not closure.exact[a] and not np.isfinite(closure.length[a, b]):
        closure.make_exact([a])
    return walk_predecessors(closure.predecessors[a], int(closure.terminals[a]), int(closure.terminals[b]))


def walk_predecessors(pred_row: np.ndarray, source: int, node: int) -> list[int]:
    """Nodes from ``source`` to ``node`` along one Dijkstra predecessor row."""
    out = [int(node)]
    while out[-1] != source:
        nxt = int(pred_row[out[-1]])
        if nxt < 0:
            raise ValueError("not connected")
        out.append(nxt)
    return out[::-1]


@functools.lru_cache(maxsize=512)
def _pairs(k: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j), j >= i + 2, of a chain of k vertices (cached, read-only)."""
    i, j = np.triu_indices(k, 2)
    i.flags.writeable = False
    j.flags.writeable = False
    return i, j


def smooth_chains(chains: list[np.ndarray], obstacles: ObstacleSet, clearance: float) -> list[np.ndarray]:
    """Shortest clear sub-chain of each polyline (vertices kept in order).

    All vertex pairs of all chains are tested in one vectorised clearance
    call; then a shortest path over the visible pairs runs from the first
    vertex to the last (a DAG: consecutive vertices are always visible,
    being roadmap edges), for all chains of one length at once.

    Parameters
    ----------
    chains : list of (k_i, 3) arrays
        Polylines whose consecutive segments are clear.

    Returns
    -------
    list of (k'_i, 3) arrays, same ends, k'_i <= k_i.
    """
    chains = [np.asarray(c, float) for c in chains]
    sizes = np.array([len(c) for c in chains], int)
    out = list(chains)
    todo = np.flatnonzero(sizes > 2)
    if not len(todo):
        return out
    # One clearance test over every non-consecutive vertex pair of every chain.
    P, Q, first = [], [], {}
    offset = 0
    for c in todo.tolist():
        i, j = _pairs(int(sizes[c]))
        P.append(chains[c][i])
        Q.append(chains[c][j])
        first[c] = offset
        offset += len(i)
    vis = segments_clearance_ok(obstacles, np.vstack(P), np.vstack(Q), clearance)
    for k in np.unique(sizes[todo]).tolist():
        group = todo[sizes[todo] == k]
        pts = np.stack([chains[c] for c in group])  # (g, k, 3)
        i, j = _pairs(k)
        ok = vis[np.array([first[c] for c in group])[:, None] + np.arange(len(i))[None]]  # (g, pairs)
        W = np.full((len(group), k, k), np.inf)
        jump = np.linalg.norm(pts[:, j] - pts[:, i], axis=2)
        W[:, i, j] = np.where(ok, jump, np.inf)
        steps = np.arange(k - 1)
        W[:, steps, steps + 1] = np.linalg.norm(np.diff(pts, axis=1), axis=2)
        dist = np.full((len(group), k), np.inf)
        dist[:, 0] = 0.0
        back = np.zeros((len(group), k), int)
        for t in range(1, k):
            cand = dist[:, :t] + W[:, :t, t]
            back[:, t] = cand.argmin(axis=1)
            dist[:, t] = cand[np.arange(len(group)), back[:, t]]
        for g, c in enumerate(group.tolist()):
            keep = [k - 1]
            while keep[-1] != 0:
                keep.append(int(back[g, keep[-1]]))
            out[c] = chains[c][keep[::-1]]
    return out


def tighten(
    polylines: list[np.ndarray],
    obstacles: ObstacleSet,
    clearance: float,
    *,
    fixed: list[np.ndarray] | None = None,
    rounds: int = 12,
    return_kept: bool = False,
):
    """Pull the free interior vertices of polylines taut, keeping every segment clear.

    Each round moves every other interior vertex part of the way to the
    nearest point of the segment joining its neighbours (all of them in one
    vectorised clearance test; the largest step of 1, 1/2, 1/4 whose two new
    segments stay clear wins), alternating odd and even vertices so that
    neighbours never move together. Lengths never increase.

    Parameters
    ----------
    fixed : list of (k_i,) bool, optional
        Vertices that must not move (inspection points); the ends never move.
    return_kept : bool
        Also return, per polyline, the indices of the input vertices kept
        (vertices left collinear with their neighbours are dropped).
    """
    lines = [np.array(p, float) for p in polylines]
    if fixed is None:
        fixed = [np.zeros(len(p), bool) for p in lines]
    sizes = np.array([len(p) for p in lines], int)
    if not len(lines) or sizes.max(initial=0) < 3:
        kept = [np.arange(k) for k in sizes]
        return (lines, kept) if return_kept else lines
    # All polylines as one array; a vertex may move if it is interior and free.
    flat = np.vstack(lines)
    starts = np.r_[0, np.cumsum(sizes)[:-1]]
    local = np.arange(len(flat)) - np.repeat(starts, sizes)
    movable = (local > 0) & (local < np.repeat(sizes, sizes) - 1) & ~np.concatenate(fixed)
    steps = (1.0, 0.5, 0.25)
    still = 0
    for r in range(rounds):
        g = np.flatnonzero(movable & (local % 2 == r % 2))
        if not len(g):
            continue
        V = flat[g]
        newV = _pull_taut(flat[g - 1], V, flat[g + 1], obstacles, clearance, steps)
        flat[g] = newV
        # Stop after two rounds in a row (one of each parity) that moved nothing.
        still = still + 1 if float(np.linalg.norm(newV - V, axis=1).sum()) < 1e-4 else 0
        if still >= 2:
            break
    lines = np.split(flat, np.cumsum(sizes)[:-1])
    # Drop repeated vertices and vertices that became collinear with their neighbours.
    kept = [_drop_collinear(p, f, obstacles, clearance) for p, f in zip(lines, fixed)]
    out = [p[k] for p, k in zip(lines, kept)]
    return (out, kept) if return_kept else out


def _pull_taut(A: np.ndarray, V: np.ndarray, C: np.ndarray, obstacles: ObstacleSet, clearance: float,
               steps) -> np.ndarray:
    """Each vertex ``V`` moved toward the nearest point of segment ``A C`` by the largest step whose two segments stay clear."""
    ac = C - A
    t = np.clip(np.einsum("ij,ij->i", V - A, ac) / np.maximum(np.einsum("ij,ij->i", ac, ac), 1e-12), 0, 1)
    target = A + t[:, None] * ac
    moved = np.zeros(len(V), bool)
    newV = V.copy()
    for s in steps:
        todo = np.flatnonzero(~moved)
        if not len(todo):
            break
        W = V[todo] + s * (target[todo] - V[todo])
        both = segments_clearance_ok(obstacles, np.vstack([A[todo], W]), np.vstack([W, C[todo]]), clearance)
        ok = both[: len(todo)] & both[len(todo) :]
        newV[todo[ok]] = W[ok]
        moved[todo[ok]] = True
    return newV


def _drop_collinear(p: np.ndarray, fixed: np.ndarray, obstacles: ObstacleSet, clearance: float,
                    tol: float = 1e-6) -> np.ndarray:
    """Indices of the vertices of ``p`` to keep: the ends, fixed ones, and real corners.

    A free vertex within ``tol`` of the vertex before it is a repeat and goes
    first; then a free vertex whose detour (``|ab| + |bc| - |ac|``, measured
    between the vertices left) is at most ``tol`` goes. The detour is never
    measured between two copies of one vertex: two copies of a corner both
    have zero detour, and dropping both would cut the corner (D1). Every
    segment that now spans dropped vertices is tested for clearance; where
    one is not clear its dropped vertices come back (the original segments
    were clear), so this step never makes a leg unsafe.
    """
    n = len(p)
    keep = np.ones(n, bool)
    if n < 3:
        return np.flatnonzero(keep)
    free = ~np.asarray(fixed, bool)
    free[0] = free[-1] = False
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    keep[1:] &= ~(free[1:] & (step <= tol))  # a repeat of the vertex before it
    idx = np.flatnonzero(keep)
    if len(idx) >= 3:
        a, b, c = p[idx[:-2]], p[idx[1:-1]], p[idx[2:]]
        detour = np.linalg.norm(b - a, axis=1) + np.linalg.norm(c - b, axis=1) - np.linalg.norm(c - a, axis=1)
        keep[idx[1:-1]] = (detour > tol) | ~free[idx[1:-1]]
    idx = np.flatnonzero(keep)
    spans = np.flatnonzero(np.diff(idx) > 1)
    if len(spans):
        ok = segments_clearance_ok(obstacles, p[idx[spans]], p[idx[spans + 1]], clearance)
        for s in spans[~ok].tolist():
            keep[idx[s]: idx[s + 1] + 1] = True
    return np.flatnonzero(keep)
