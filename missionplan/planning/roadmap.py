"""Roadmaps: random free-space samples joined by short free edges (eqs. 8-12).

A :class:`Roadmap` is built from *terminals* (the points the tour must
reach: inspection points, entry and exit points, the depot above
``start``), which come first in ``nodes``, and random *samples*. Edges join
nodes nearer than a radius (candidate pairs from one k-d tree query) whose
straight segment keeps ``clearance`` from every obstacle (one vectorised
exact test over all candidates); the weight is the length (eq. 11).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..geometry.obstacles import ObstacleSet, points_clearance_ok, segments_clearance_ok

__all__ = ["Roadmap", "sample_free_points", "radius_edges", "free_edges", "build_roadmap", "candidate_estimate",
           "EDGE_CHUNK"]


@dataclass(frozen=True, eq=False)
class Roadmap:
    """An undirected weighted graph in free space.

    Attributes
    ----------
    label : str
        The zone label, ``"global"`` or ``"flat"``.
    nodes : (n, 3)
        Terminals first (``n_terminals`` of them), then samples; metres, local ENU.
    n_terminals : int
    edges : (m, 2) int
        Node index pairs, ``i < j``.
    length : (m,)
        Edge lengths, metres.
    candidates : int
        Candidate pairs tested before the clearance test.
    """

    label: str
    nodes: np.ndarray
    n_terminals: int
    edges: np.ndarray
    length: np.ndarray
    candidates: int = 0

    @functools.cached_property
    def graph(self) -> csr_matrix:
        """Symmetric sparse adjacency with edge lengths as weights (built once; searches may pass ``directed=True``)."""
        n = len(self.nodes)
        i, j = self.edges[:, 0], self.edges[:, 1]
        w = np.maximum(self.length, 1e-12)
        return csr_matrix((np.r_[w, w], (np.r_[i, j], np.r_[j, i])), shape=(n, n))

    def terminal_components(self) -> np.ndarray:
        """Connected component id of each terminal."""
        _, labels = connected_components(self.graph, directed=False)
        return labels[: self.n_terminals]


def sample_free_points(
    rng: np.random.Generator,
    lower,
    upper,
    n: int,
    obstacles: ObstacleSet,
    clearance: float,
    *,
    max_rounds: int = 40,
) -> np.ndarray:
    """Draw ``n`` uniform points in the box that keep ``clearance`` from every obstacle.

    Rejection sampling in batches; gives up (returning fewer points) after
    ``max_rounds`` batches, which only happens when the box is almost all
    obstacle.

    Returns
    -------
    (<= n, 3) metres, local ENU.
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    got: list[np.ndarray] = []
    have = 0
    rate = 1.0
    for _ in range(max_rounds):
        need = n - have
        if need <= 0:
            break
        batch = int(min(max(need / max(rate, 0.05) * 1.2, 64), 4 * n + 64))
        cand = rng.uniform(lower, upper, size=(batch, 3))
        keep = points_clearance_ok(obstacles, cand, clearance)
        rate = max(keep.mean(), 1e-3)
        cand = cand[keep][:need]
        got.append(cand)
        have += len(cand)
    return np.vstack(got) if got else np.zeros((0, 3))


def radius_edges(nodes: np.ndarray, radius: float) -> np.ndarray:
    """All node pairs (i < j) nearer than ``radius``: one k-d tree query, (m, 2) int."""
    if len(nodes) < 2:
        return np.zeros((0, 2), np.int64)
    pairs = cKDTree(nodes).query_pairs(radius, output_type="ndarray").astype(np.int64)
    if len(pairs):  # sorted by (i, j) as one code: the order of a lexsort, several times faster
        n = len(nodes)
        code = np.sort(pairs[:, 0] * n + pairs[:, 1])
        pairs = np.c_[code // n, code % n]
    return pairs


#: Candidate edges tested for clearance at once (bounds the test's scratch memory on large roadmaps).
EDGE_CHUNK = 500_000


def free_edges(nodes: np.ndarray, edges: np.ndarray, obstacles: ObstacleSet, clearance: float) -> np.ndarray:
    """Mask of the edges whose segment keeps ``clearance`` from every obstacle (eqs. 9-10), in chunks."""
    parts = [segments_clearance_ok(obstacles, nodes[e[:, 0]], nodes[e[:, 1]], clearance)
             for e in (edges[k : k + EDGE_CHUNK] for k in range(0, len(edges), EDGE_CHUNK))]
    return np.concatenate(parts) if parts else np.zeros(0, bool)


def candidate_estimate(nodes: np.ndarray, radius: float, sample: int = 1000) -> float:
    """Expected number of node pairs nearer than ``radius`` (from a regular sample of the nodes)."""
    if len(nodes) < 2:
        return 0.0
    tree = cKDTree(nodes)
    probe = nodes[:: max(1, len(nodes) // sample)]
    per_node = float(np.mean(tree.query_ball_point(probe, radius, return_length=True))) - 1.0
    return 0.5 * per_node * len(nodes)


def build_roadmap(
    label: str,
    terminals: np.ndarray,
    samples: np.ndarray,
    radius: float,
    obstacles: ObstacleSet,
    clearance: float,
    *,
    long_radius: float | None = None,
    long_nodes: np.ndarray | None = None,
) -> Roadmap:
    """The roadmap over terminals and samples (eq. 12).

    Every pair nearer than ``radius`` is a candidate edge. With
    ``long_radius``, pairs among ``long_nodes`` (indices into the stacked
    terminals + samples) nearer than ``long_radius`` are candidates too: the
    flat planner joins its sparse global samples that way.
    """
    nodes = np.vstack([terminals, samples]) if len(samples) else np.asarray(terminals, float)
    t = len(terminals)
    cand = radius_edges(nodes, radius)
    if long_radius is not None and long_nodes is not None and long_radius > radius:
        sub = np.asarray(long_nodes)
        far = sub[radius_edges(nodes[sub], long_radius)]
        far = np.sort(far, axis=1)
        n = len(nodes)
        code = np.unique(np.r_[cand[:, 0] * n + cand[:, 1], far[:, 0] * n + far[:, 1]])
        cand = np.c_[code // n, code % n]
    ok = free_edges(nodes, cand, obstacles, clearance) if len(cand) else np.zeros(0, bool)
    edges = cand[ok]
    length = np.linalg.norm(nodes[edges[:, 1]] - nodes[edges[:, 0]], axis=1)
    return Roadmap(label=label, nodes=nodes, n_terminals=t, edges=edges, length=length, candidates=len(cand))
