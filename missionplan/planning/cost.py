"""TSP edge weights: ``planner.cost`` (distance, time or simulated).

The planner computes legs (polylines) and their lengths; this module turns
them into the weights the TSPs minimise.

``distance`` (the default, the paper's choice)
    The leg length itself, metres.
``time``
    Seconds on a rest-to-rest trapezoidal speed profile
    (:func:`missionplan.mission.estimate.rest_to_rest_time`, the flight-time
    estimate's): ``vehicle.max_speed``, accelerating and braking at the
    estimate's :data:`~missionplan.mission.estimate.ACCEL`, plus
    ``vehicle.hold_time``. Every inspection point is a stop, so every leg
    between two of them starts and ends at rest.
``simulated`` (the paper's Section 3.2)
    Inside a zone: for each pair of inspection points, up to three roadmap
    paths (:func:`alternative_chains`) are smoothed and flown by the
    simulated quadrotor (:func:`sitl.leg_times`, from rest to a stop, at
    ``vehicle.max_speed`` with ``vehicle.acceptance_radius``, default
    :class:`sitl.QuadrotorParams`); the fastest becomes the zone's leg and
    its time plus ``hold_time`` the TSP weight (:func:`simulated_zone_legs`).

Between zones (the global tour and the refinement) the weights come from
roadmap path *lengths* only; for ``time`` and ``simulated`` they are the
trapezoid time of those lengths (:func:`global_weights`), an approximation:
the global tour is not simulated.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from ..mission.estimate import ACCEL, rest_to_rest_time
from .paths import walk_predecessors
from ..simulate import model_params, simulated_leg_times
from .paths import polyline_length
from .paths import smooth_chains

__all__ = ["zone_weights", "global_weights", "simulated_zone_legs", "alternative_chains", "leg_accel",
           "ALTERNATIVES", "CORRIDOR_FRACTION", "MAX_STRETCH"]

log = logging.getLogger("missionplan")

#: Roadmap paths simulated per pair of inspection points (the paper's three).
ALTERNATIVES = 3

#: An alternative path must pass through a roadmap node farther than this
#: fraction of ``planner.edge_radius`` from every earlier path of the pair.
CORRIDOR_FRACTION = 0.5

#: An alternative is only tried when its roadmap length is at most this
#: multiple of the shortest one (longer ones cannot be faster at a bounded speed).
MAX_STRETCH = 1.5


def leg_accel() -> float:
    """The acceleration and braking (m/s^2) of ``cost: time``: the flight-time estimate's own
    (:data:`missionplan.mission.estimate.ACCEL`), so the tour is ordered by the time the report estimates."""
    return float(ACCEL)


def _trapezoid(scene, lengths: np.ndarray) -> np.ndarray:
    L = np.asarray(lengths, float)
    W = rest_to_rest_time(L, scene.vehicle.max_speed, leg_accel()) + scene.vehicle.hold_time
    if W.ndim == 2 and W.shape[0] == W.shape[1]:
        np.fill_diagonal(W, 0.0)
    return W


def zone_weights(scene, legs) -> np.ndarray:
    """Weights (t, t) between a zone's points from its smoothed legs.

    Parameters
    ----------
    legs : missionplan.planning.planner.Legs
        ``legs.length`` (t, t) metres and ``legs.polylines`` {(a, b): (k, 3)}.

    Returns
    -------
    (t, t) float, symmetric, 0 on the diagonal
        Metres (``distance``) or seconds (``time``; ``simulated`` flies the
        given legs only: the planner calls :func:`simulated_zone_legs`,
        which also tries alternative paths).
    """
    cost = scene.planner.cost
    if cost == "distance":
        return legs.length
    if cost == "time":
        return _trapezoid(scene, legs.length)
    if cost == "simulated":
        n = len(legs.length)
        pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
        times = _simulate(scene, [legs.polylines[p] for p in pairs])
        W = np.zeros((n, n))
        for (a, b), t in zip(pairs, times):
            W[a, b] = W[b, a] = t
        return W
    raise NotImplementedError(f"planner.cost {cost!r}")


def global_weights(scene, lengths: np.ndarray) -> np.ndarray:
    """Weights from roadmap path lengths (metres) between any terminals.

    ``time`` and ``simulated``: the trapezoid time of each length (an
    approximation for ``simulated``: between zones nothing is flown).
    """
    cost = scene.planner.cost
    if cost == "distance":
        return lengths
    if cost in ("time", "simulated"):
        return _trapezoid(scene, lengths)
    raise NotImplementedError(f"planner.cost {cost!r}")


def _simulate(scene, polylines) -> np.ndarray:
    """Simulated seconds (plus hold) of each polyline from rest to a stop; NaN -> trapezoid time."""

    v = scene.vehicle
    if not polylines:
        return np.zeros(0)
    t = simulated_leg_times(polylines, v.max_speed, v.acceptance_radius, params=model_params(None, scene))
    bad = np.flatnonzero(~np.isfinite(t))
    if len(bad):
        log.warning("cost: simulated: %d legs did not finish in the simulator; using their trapezoid time", len(bad))
        t[bad] = _trapezoid(scene, [polyline_length(polylines[k]) for k in bad]) - v.hold_time
    return t + v.hold_time


def _near(nodes: np.ndarray, poly: np.ndarray, radius: float) -> np.ndarray:
    """(n,) bool: node within ``radius`` of the polyline."""
    poly = np.asarray(poly, float)
    if len(poly) == 1:
        return np.linalg.norm(nodes - poly[0], axis=1) <= radius
    a, b = poly[:-1], poly[1:]
    ab = b - a
    den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    rel = nodes[:, None, :] - a[None]  # (n, s, 3)
    s = np.clip(np.einsum("nsk,sk->ns", rel, ab) / den, 0.0, 1.0)
    d2 = np.einsum("nsk,nsk->ns", rel - s[..., None] * ab[None], rel - s[..., None] * ab[None])
    return d2.min(axis=1) <= radius * radius


def alternative_chains(scene, roadmap, first: dict, k: int = ALTERNATIVES) -> dict:
    """Up to ``k - 1`` alternative roadmap chains for each pair of terminals.

    The first path of a pair is given (``first[(a, b)]``, the smoothed
    shortest leg). Each alternative is the shortest roadmap path *via* one
    node: ``v = argmin d(a, v) + d(v, b)`` over the nodes farther than
    ``CORRIDOR_FRACTION * planner.edge_radius`` from the pair's earlier
    paths, with ``d(a, v) + d(v, b) <= MAX_STRETCH * d(a, b)`` (the
    via-node alternative routes of road-network routing). It goes round the
    obstacle another way, or bends elsewhere; a pair without such a node
    has fewer alternatives. All of it comes from one Dijkstra per terminal.

    Returns
    -------
    dict
        ``(a, b) -> [chain, ...]`` roadmap node coordinate arrays (k_i, 3),
        from terminal ``a`` to terminal ``b``.
    """
    from scipy.sparse.csgraph import dijkstra

    t = roadmap.n_terminals
    nodes = roadmap.nodes
    dist, pred = dijkstra(roadmap.graph, directed=False, indices=np.arange(t), return_predecessors=True)
    radius = CORRIDOR_FRACTION * scene.planner.edge_radius
    out: dict = {}
    for (a, b), poly in first.items():
        via_cost = dist[a] + dist[b]
        ok = np.isfinite(via_cost) & (via_cost <= MAX_STRETCH * dist[a, b])
        ok[[a, b]] = False
        ok &= ~_near(nodes, poly, radius)
        found = []
        for _ in range(k - 1):
            cand = np.flatnonzero(ok)
            if not len(cand):
                break
            v = int(cand[np.argmin(via_cost[cand])])
            ids = walk_predecessors(pred[a], a, v) + walk_predecessors(pred[b], b, v)[::-1][1:]
            pts = nodes[ids]
            found.append(pts)
            ok &= ~_near(nodes, pts, radius)
        out[(a, b)] = found
    return out


def simulated_zone_legs(scene, roadmap, legs):
    """``cost: simulated`` in one zone: the fastest of up to three paths per pair.

    Parameters
    ----------
    roadmap : missionplan.planning.roadmap.Roadmap
        The zone's roadmap; its terminals are the zone's points, in order.
    legs : missionplan.planning.planner.Legs
        The smoothed shortest legs (the first path of each pair).

    Returns
    -------
    legs : missionplan.planning.planner.Legs
        The fastest smoothed path of each pair and its length, metres.
    weights : (t, t) float
        Its simulated seconds from rest to a stop, plus ``hold_time``;
        symmetric (each pair is flown one way, ``a -> b`` with ``a < b``).
    rank : (t, t) int
        Which path won: 0 the shortest, 1 and 2 the alternatives.
    """

    n = len(legs.length)
    pairs = sorted(legs.polylines)
    alts = alternative_chains(scene, roadmap, legs.polylines)
    flat = [c for p in pairs for c in alts[p]]
    smooth = iter(smooth_chains(flat, scene.obstacle_set, scene.vehicle.clearance))
    cands: list = []  # per pair: unique smoothed candidates, shortest first
    for p in pairs:
        mine = [np.asarray(legs.polylines[p], float)]
        for _ in alts[p]:
            pl = next(smooth)
            if not any(len(pl) == len(q) and np.allclose(pl, q) for q in mine):
                mine.append(pl)
        cands.append(mine)
    times = _simulate(scene, [pl for mine in cands for pl in mine])
    W = np.zeros((n, n))
    length = np.zeros((n, n))
    rank = np.zeros((n, n), int)
    polylines = {}
    k = 0
    for (a, b), mine in zip(pairs, cands):
        tt = times[k : k + len(mine)]
        k += len(mine)
        best = int(np.argmin(tt))  # first of equals: the shortest path wins ties
        polylines[(a, b)] = mine[best]
        W[a, b] = W[b, a] = tt[best]
        length[a, b] = length[b, a] = polyline_length(mine[best])
        rank[a, b] = rank[b, a] = best
    log.info("%s: cost simulated: %d pairs, %d legs flown, %d alternatives faster than the shortest",
             roadmap.label, len(pairs), len(times), int(np.count_nonzero(rank[np.triu_indices(n, 1)])))
    return dataclasses.replace(legs, length=length, polylines=polylines), W, rank
