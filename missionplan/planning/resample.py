"""Flown legs re-planned on local, denser roadmaps (part of ``planner.refine``).

A zone roadmap's ``intermediate_points`` are spread over the whole zone, so
where obstacles crowd (the gas station's pumps, columns and canopy) a leg's
chain bends through whatever samples happen to lie near it, and smoothing
keeps the corners it has. Once the visiting order is known, only the legs
that will be flown matter. :func:`local_legs` re-plans each bent leg on a
roadmap of its own: :data:`LOCAL_SAMPLES` fresh free samples in the leg's
bounding box grown by half an ``edge_radius`` (denser than the zone's),
the old leg's vertices, edges to the :data:`LOCAL_NEIGHBOURS` nearest nodes
and from both ends to every node, each segment tested for clearance
exactly; the shortest path is smoothed like every other leg and replaces
the old one only if shorter. A straight leg is already the shortest and is
left alone.

:func:`improve_ring` applies it to the legs of a visiting order. On small
scenes (at most :data:`REORDER_UP_TO` points) it also re-plans the bent legs
to each point's :data:`NEAR_LEGS` nearest neighbours, with
:data:`SMALL_SAMPLES` samples a leg (fewer when a round would draw more
than :data:`SAMPLE_BUDGET`) and tightened, lets LKH re-order the points
with the shortened lengths, and re-plans the legs the new order flies (at
most :data:`ROUNDS` rounds). Larger scenes get the flown legs only: one
more LKH over all points is not worth its time there.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ..geometry.obstacles import segments_clearance_ok
from .cost import global_weights
from .hierarchy import Weights, reorder
from .legs import LegPlanner
from .paths import polyline_length, smooth_chains, tighten, walk_predecessors
from .roadmap import sample_free_points

__all__ = ["local_legs", "improve_ring", "LOCAL_SAMPLES", "LOCAL_NEIGHBOURS", "NEAR_LEGS", "REORDER_UP_TO", "ROUNDS",
           "BATCH", "SMALL_SAMPLES", "SAMPLE_BUDGET"]

#: Fresh free samples in each re-planned leg's box (scenes that only re-plan their flown legs).
LOCAL_SAMPLES = 200
#: The same on scenes that also re-order (at most :data:`REORDER_UP_TO` points), within :data:`SAMPLE_BUDGET`.
SMALL_SAMPLES = 1200
#: Fresh samples one round of a re-ordering scene draws at most, over all its bent legs (about a second).
SAMPLE_BUDGET = 60_000
#: Each local node's nearest nodes it gets a candidate edge to.
LOCAL_NEIGHBOURS = 12
#: Per point, the legs to this many nearest others (by weight) re-planned before re-ordering.
NEAR_LEGS = 4
#: Scenes up to this many points also re-order after re-planning (one more LKH over all points).
REORDER_UP_TO = 100
#: Re-plan / re-order rounds at most.
ROUNDS = 3
#: Legs whose local roadmaps are searched together at most.
BATCH = 64
#: Dijkstra's dense output per batch (sources x nodes of the batch) at most; fewer legs per batch above it.
BATCH_ENTRIES = 1_000_000


def local_legs(polylines, obstacles, clearance: float, rng: np.random.Generator, *, pad: float,
               floor: float = -np.inf, samples: int = LOCAL_SAMPLES,
               neighbours: int = LOCAL_NEIGHBOURS, taut: bool = False) -> list[np.ndarray]:
    """Each polyline re-planned in its box grown by ``pad``; the new one where it is shorter, else the old.

    Samples stay at least ``floor`` high (the ground plus clearance).
    Polylines of one or two vertices are returned as they are. ``taut``
    also tightens the new legs before they are compared (the final tour is
    tightened anyway; a re-ordering wants the tightened lengths). Legs go in
    batches of at most :data:`BATCH`, fewer with many samples (memory stays
    flat however many legs there are); the result does not depend on it.
    """
    out = [np.asarray(p, float) for p in polylines]
    todo = [k for k, p in enumerate(out) if len(p) > 2]
    size = max(1, min(BATCH, int((BATCH_ENTRIES / (samples + 2)) ** 0.5)))
    for b in range(0, len(todo), size):
        batch = todo[b : b + size]
        graphs = [_local_graph(out[k], obstacles, clearance, rng, pad, floor, samples, neighbours) for k in batch]
        found, chains = _shortest(graphs, obstacles, clearance)
        smooth = smooth_chains(chains, obstacles, clearance)
        if taut:
            smooth = tighten(smooth, obstacles, clearance)
        for i, new in zip(found, smooth):
            k = batch[i]
            if polyline_length(new) < polyline_length(out[k]) - 1e-9:
                out[k] = new
    return out


def _shortest(graphs, obstacles, clearance):
    """Shortest start-to-end chains of local roadmaps as one disconnected graph (one clearance test, one Dijkstra).

    Returns the indices of the graphs whose ends are joined and their chains (vertex arrays).
    """
    starts = np.cumsum([0] + [len(v) for v, _ in graphs[:-1]])
    V = np.vstack([v for v, _ in graphs])
    E = np.vstack([e + s for (_, e), s in zip(graphs, starts)])
    E = E[segments_clearance_ok(obstacles, V[E[:, 0]], V[E[:, 1]], clearance)]
    w = np.maximum(np.linalg.norm(V[E[:, 1]] - V[E[:, 0]], axis=1), 1e-12)
    G = csr_matrix((np.r_[w, w], (np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]])), shape=(len(V), len(V)))
    dist, pred = dijkstra(G, directed=True, indices=starts, return_predecessors=True)
    found = [i for i, s in enumerate(starts.tolist()) if np.isfinite(dist[i, s + 1])]
    return found, [V[walk_predecessors(pred[i], int(starts[i]), int(starts[i]) + 1)] for i in found]


def _local_graph(p, obstacles, clearance, rng, pad, floor, samples, neighbours):
    """Nodes (start, end, the old interior vertices, fresh samples) and candidate edges of one leg's roadmap."""
    lo = p.min(axis=0) - pad
    hi = p.max(axis=0) + pad
    lo[2] = max(lo[2], floor)
    hi[2] = max(hi[2], lo[2])
    fresh = sample_free_points(rng, lo, hi, samples, obstacles, clearance)
    v = np.vstack([p[[0, -1]], p[1:-1], fresh])
    n = len(v)
    kk = min(neighbours + 1, n)
    _, nb = cKDTree(v).query(v, kk)
    old = np.r_[0, 2 + np.arange(len(p) - 2), 1]  # the old leg's chain: never lost
    rest = np.arange(2, n)
    e = np.vstack([np.c_[np.repeat(np.arange(n), kk - 1), nb[:, 1:].ravel()], np.c_[old[:-1], old[1:]],
                   np.c_[np.zeros(n - 1, int), np.arange(1, n)], np.c_[np.ones(n - 2, int), rest]])
    e = np.sort(e, axis=1)
    code = np.unique(e[:, 0] * n + e[:, 1])
    e = np.c_[code // n, code % n]
    return v, e[e[:, 0] != e[:, 1]]


def improve_ring(scene, legplanner: LegPlanner, weights: Weights, seq, rng, clock, solver=None, run=None):
    """The visiting order ``seq`` (terminals: 0 = depot, 1 + point) with its legs re-planned locally.

    Shortened legs go into ``legplanner.cache``, where they take precedence
    over the zones' legs. Returns the order to fly (re-ordered on small
    scenes when that is shorter by the updated weights).
    """
    seq = np.asarray(seq)
    small = weights.D is not None and len(scene.points) <= REORDER_UP_TO
    D = weights.D.copy() if small else None
    done: set = set()
    for round_ in range(ROUNDS):
        t = time.perf_counter()
        todo = _ring_pairs(seq) | (_near_pairs(D) if small and round_ == 0 else set())
        shorter = _replan(scene, legplanner, sorted(todo - done), rng, taut=small)
        done |= todo
        clock.add("paths", t)
        if not small or not shorter or round_ == ROUNDS - 1:
            break
        for (a, b), length in shorter.items():
            w = float(global_weights(scene, np.array([length]))[0])
            D[a + 1, b + 1] = D[b + 1, a + 1] = min(D[a + 1, b + 1], w)
        t = time.perf_counter()
        updated = dataclasses.replace(weights, D=D)
        new = reorder(updated, seq, solver, run)
        clock.add("tsp", t)
        if updated.ring_cost(new) >= updated.ring_cost(seq) - 1e-9:
            break
        seq = new
    return seq


def _ring_pairs(seq) -> set:
    """The flown legs of a ring of terminals, as point-index pairs ``(lo, hi)`` (-1 the depot)."""
    ring = np.r_[seq, seq[0]] - 1
    return {(min(a, b), max(a, b)) for a, b in zip(ring[:-1].tolist(), ring[1:].tolist()) if a != b}


def _near_pairs(D) -> set:
    """Each terminal's legs to its :data:`NEAR_LEGS` nearest others by weight, as point-index pairs."""
    k = min(NEAR_LEGS, len(D) - 1)
    near = np.argsort(D + np.diag(np.full(len(D), np.inf)), axis=1, kind="stable")[:, :k]
    return {(min(i, j) - 1, max(i, j) - 1) for i in range(len(D)) for j in near[i].tolist()}


def _replan(scene, legplanner: LegPlanner, pairs, rng, taut: bool = False) -> dict:
    """Re-plan the legs of ``pairs`` locally; the shortened ones, ``(lo, hi) -> metres``, are cached."""
    if not pairs:
        return {}
    old = legplanner.legs(pairs)
    floor = -np.inf if scene.ground is None else scene.ground + scene.vehicle.clearance
    samples = LOCAL_SAMPLES
    if taut:  # a re-ordering scene: denser, within the budget
        bent = max(1, sum(len(pl) > 2 for pl in old))
        samples = max(LOCAL_SAMPLES, min(SMALL_SAMPLES, SAMPLE_BUDGET // bent))
    new = local_legs(old, scene.obstacle_set, scene.vehicle.clearance, rng,
                     pad=0.5 * scene.planner.edge_radius, floor=floor, taut=taut, samples=samples)
    shorter = {}
    for (a, b), before, after in zip(pairs, old, new):
        if after is not before and not np.array_equal(after, before):
            legplanner.cache.put(a, b, after)
            shorter[(a, b)] = polyline_length(after)
    return shorter
