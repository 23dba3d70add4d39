"""Algorithm 1 in stages: zones, the global roadmap, the visiting order, the flown path.

::

    zone_stage     every zone: roadmap, smoothed legs, Hamiltonian path (step 2; in
                   parallel through :mod:`missionplan.planning.parallel`)
    global_stage   the global roadmap over the depot and every point, its shortest
                   paths and the tour weights (eqs. 15-17)
    visiting_order the unit tour with entry-exit edges forced (eq. 18), and with
                   ``planner.refine`` the Euclidean warm start and the LKH re-ordering
    ring_path      the legs of the chosen order joined into one path

Up to :data:`REFINE_WINDOW` terminals the weights are one dense matrix;
beyond, the global searches stop at :data:`NEAR_RADII` global edge radii
and are kept sparse (:mod:`missionplan.planning.nearpaths`), and every
matrix a TSP sees is one window's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .cost import global_weights, zone_weights
from .legs import LegPlanner, Legs, RoadmapView, join
from .nearpaths import CHUNK_BYTES, check_memory, near_closure
from .paths import shortest_path_closure
from .stages import Clock, connected_roadmap, scene_region, smoothed_legs
from ..tsp import closed_tour, hamiltonian_path, lkh_reorder
from .cost import simulated_zone_legs

__all__ = ["ZoneResult", "plan_zone", "zone_stage", "global_paths", "global_stage", "visiting_order", "reorder",
           "ring_path", "Weights", "REFINE_WINDOW", "NEAR_RADII"]

#: Largest number of points LKH re-orders in one instance; longer tours are
#: re-ordered in overlapping windows of this size.
REFINE_WINDOW = 250

#: Above one window, global roadmap searches stop at this many
#: ``global_edge_radius``; farther pairs get a stand-in length.
NEAR_RADII = 2.0


@dataclass(frozen=True, eq=False)
class ZoneResult:
    """One zone's step 2: its roadmap (for display), legs, Hamiltonian path and TSP weights."""

    view: RoadmapView
    legs: Legs
    order: list
    weights: np.ndarray
    timings: dict


def zone_obstacles(scene, zone):
    """The obstacles a zone's roadmap can meet: those whose box, grown by clearance, meets the zone's box."""
    ob = scene.obstacle_set
    c = scene.vehicle.clearance
    near = np.all(ob.lower <= zone.upper + c, axis=1) & np.all(ob.upper >= zone.lower - c, axis=1)
    return ob.subset(np.flatnonzero(near))


def plan_zone(scene, zone, seed, solver=None) -> ZoneResult:
    """Step 2 for one zone (a pure function of its arguments: any process may run it)."""
    clock = Clock()
    rng = np.random.default_rng(seed)
    names = [scene.point_names[i] for i in zone.points]
    obstacles = zone_obstacles(scene, zone)
    rm = connected_roadmap(scene, zone.label, scene.points[zone.points], names, zone.lower, zone.upper,
                           scene.planner.intermediate_points, scene.planner.edge_radius, rng, clock,
                           obstacles=obstacles)
    legs = smoothed_legs(scene, rm, clock, obstacles=obstacles)
    if scene.planner.cost == "simulated":

        # Section 3.2: the fastest of three simulated paths per pair becomes
        # the zone's leg; its simulated time is the weight.
        t = time.perf_counter()
        legs, weights, _ = simulated_zone_legs(scene, rm, legs)
        clock.add("simulate", t)
    else:
        weights = zone_weights(scene, legs)
    t = time.perf_counter()
    order = hamiltonian_path(weights, solver=solver)
    clock.add("tsp", t)
    view = RoadmapView(zone.label, rm.nodes, rm.edges.astype(np.int32), rm.n_terminals)  # int32: half the memory
    return ZoneResult(view, legs, order, weights, clock.t)


def zone_stage(scene, zones, seeds, clock: Clock, solver, run, tick=None):
    """Every zone's :func:`plan_zone` through ``run`` (an executor's map), merged in zone order.

    The zones' phase times are added up (CPU seconds when zones run in parallel).
    """
    results = run(plan_zone, scene, [(zone, seed, solver) for zone, seed in zip(zones, seeds)], tick)
    for r in results:
        clock.merge(r.timings)
    return results


@dataclass(eq=False)
class Weights:
    """TSP weights between terminals (0 = depot, 1 + i = point i), by blocks.

    Dense (``D`` set): the whole matrix, small scenes. Sparse: roadmap
    lengths from a :class:`~missionplan.planning.nearpaths.NearClosure`,
    the zones' own legs between a zone's points, then the cost model.
    """

    scene: object
    D: np.ndarray | None = None
    closure: object = None
    zone_of: np.ndarray | None = None  # per terminal, -1 for the depot
    local: np.ndarray | None = None
    results: tuple = ()

    def block(self, idx) -> np.ndarray:
        idx = np.asarray(idx, int)
        if self.D is not None:
            return self.D[np.ix_(idx, idx)]
        L = self.closure.block(idx)
        z = self.zone_of[idx]
        groups = [(zz, np.flatnonzero(z == zz)) for zz in np.unique(z[z >= 0]).tolist()]
        for zz, sel in groups:
            loc = self.local[idx[sel]]
            L[np.ix_(sel, sel)] = np.minimum(L[np.ix_(sel, sel)], self.results[zz].legs.length[np.ix_(loc, loc)])
        W = global_weights(self.scene, L)
        if self.scene.planner.cost != "distance":
            for zz, sel in groups:
                loc = self.local[idx[sel]]
                W[np.ix_(sel, sel)] = np.minimum(W[np.ix_(sel, sel)], self.results[zz].weights[np.ix_(loc, loc)])
        return W

    def ring_cost(self, seq) -> float:
        seq = np.asarray(seq, int)
        if self.D is not None:
            return float(self.D[seq, np.roll(seq, -1)].sum())
        a, b = seq, np.roll(seq, -1)
        L = self.closure.lengths(a, b)
        same = (self.zone_of[a] == self.zone_of[b]) & (self.zone_of[a] >= 0)
        for k in np.flatnonzero(same).tolist():
            r = self.results[self.zone_of[a[k]]]
            L[k] = min(L[k], r.legs.length[self.local[a[k]], self.local[b[k]]])
        W = np.asarray(global_weights(self.scene, L), float).copy()
        if self.scene.planner.cost != "distance":
            for k in np.flatnonzero(same).tolist():
                r = self.results[self.zone_of[a[k]]]
                W[k] = min(W[k], r.weights[self.local[a[k]], self.local[b[k]]])
        return float(W.sum())


def global_paths(scene, rng, clock: Clock, say, units=None):
    """The global roadmap over the depot and every point (eqs. 15-16) and its shortest paths: ``(roadmap, closure)``.

    It needs nothing of the zones, so it may be built while they are
    planned; only a large scene without ``refine`` searches from the
    zones' ``units`` ends, and its closure is ``None`` until they are given.
    """
    n = len(scene.points)
    terminals = np.vstack([scene.depot[None], scene.points])
    lower, upper = scene_region(scene)
    say("global roadmap")
    grm = connected_roadmap(scene, "global", terminals, ["start", *scene.point_names], lower, upper,
                            scene.planner.global_intermediate_points, scene.planner.global_edge_radius,
                            rng, clock, anchor=0, knob="planner.global_intermediate_points")
    t = time.perf_counter()
    say("global shortest paths")
    if n + 1 <= REFINE_WINDOW:
        closure = shortest_path_closure(grm)
    elif scene.planner.refine or units is not None:
        closure = _near(scene, grm, units)
    else:
        closure = None
    clock.add("paths", t)
    return grm, closure


def global_stage(scene, zones, results, rng, clock: Clock, say, paths=None):
    """The global roadmap, its shortest paths and the tour :class:`Weights`.

    Its terminals are the depot and every inspection point, so any leg
    between zones can be asked for; each unit tour sees only the depot and
    the units' ends (eq. 16). ``paths``: :func:`global_paths` already run
    (with ``rng``). Returns ``(roadmap, closure, weights, units)``.
    """
    n = len(scene.points)
    units = [zone.points[np.asarray(r.order)] for zone, r in zip(zones, results)]
    grm, closure = paths if paths is not None else global_paths(scene, rng, clock, say, units)
    t = time.perf_counter()
    if closure is None:
        closure = _near(scene, grm, units)
    if n + 1 <= REFINE_WINDOW:
        weights = Weights(scene, D=_dense_weights(scene, zones, results, closure.length.copy()))
    else:
        zone_of = np.full(n + 1, -1)
        local = np.zeros(n + 1, int)
        for z, zone in enumerate(zones):
            zone_of[1 + zone.points] = z
            local[1 + zone.points] = np.arange(len(zone.points))
        weights = Weights(scene, closure=closure, zone_of=zone_of, local=local, results=tuple(results))
    clock.add("paths", t)
    return grm, closure, weights, units


def _near(scene, grm, units):
    """Sparse searches: every terminal to ``NEAR_RADII`` edge radii (refine), or the units' ends unlimited."""
    from scipy.spatial import cKDTree

    points = grm.nodes[: grm.n_terminals]
    if scene.planner.refine:
        limit = NEAR_RADII * scene.planner.global_edge_radius
        sample = points[:: max(1, len(points) // 500)]
        per_row = float(np.mean(cKDTree(points).query_ball_point(sample, limit, return_length=True)))
        sources = None
        entries = per_row * len(points)
    else:
        limit = np.inf
        sources = [0] + [1 + int(run[k]) for run in units for k in (0, -1)]
        entries = float(len(sources)) * len(points)
    check_memory(40.0 * entries + 3 * CHUNK_BYTES, "the global roadmap's shortest paths",
                 "planner.global_edge_radius (or the number of points)")
    return near_closure(grm.graph, np.arange(grm.n_terminals), points, limit, sources=sources, nodes=grm.nodes)




def _dense_weights(scene, zones, results, D) -> np.ndarray:
    """The whole weight matrix (1 + n, 1 + n) of a small scene (index 0 = depot)."""
    for zone, r in zip(zones, results):
        idx = 1 + zone.points
        D[np.ix_(idx, idx)] = np.minimum(D[np.ix_(idx, idx)], r.legs.length)
    D = global_weights(scene, D)
    if scene.planner.cost != "distance":  # the zones' own weights (times) inside each zone
        for zone, r in zip(zones, results):
            idx = 1 + zone.points
            D[np.ix_(idx, idx)] = np.minimum(D[np.ix_(idx, idx)], r.weights)
    return D


def visiting_order(scene, weights: Weights, units, euclid_ring, solver, say, run=None) -> np.ndarray:
    """The ring of terminals to fly: the unit tour, or with ``refine`` the best of three orders.

    The paper's variant (``refine: false``): each zone's Hamiltonian path
    is one unit, the global tour orders the units with their entry-exit
    edges forced. With ``refine`` two more orders compete, and the
    shortest by weight wins:

    * *Euclidean warm start*: the order of the obstacle-free Euclidean tour
      (computed anyway for the lower bound). The hierarchy fixes each zone's
      entry, exit and inner order before the zones are ordered, the
      sub-optimality the paper's Section 5 names; along a row of pylons it
      flies back empty, where a good tour inspects one side of every pylon
      on the way out and the other on the way back;
    * *re-ordered*: LKH re-orders all points of the better of the two with
      the weights the plan already has (zone legs between a zone's own
      points, global-roadmap paths between any two: obstacle-aware), as one
      closed tour up to :data:`REFINE_WINDOW` points, else in overlapping
      windows with fixed ends.
    """
    say("global tour")
    candidates = [_unit_tour(weights, units, solver)]
    if not scene.planner.refine:
        return candidates[0]
    if euclid_ring is not None:
        candidates.append(euclid_ring)
    best = min(candidates, key=weights.ring_cost)
    say("refining the visiting order")
    candidates.append(reorder(weights, best, solver, run))
    return min(candidates, key=weights.ring_cost)


def _unit_tour(weights: Weights, units, solver) -> np.ndarray:
    """Closed tour of the depot and units (ordered point runs) with each unit's ends forced (eq. 18).

    Returns the ring of terminal indices (0 = depot, 1 + point) from the depot.
    """
    ends = [0]
    forced = []
    owner = {}
    for u, run in enumerate(units):
        owner[len(ends)] = (u, 0)
        ends.append(1 + int(run[0]))
        if len(run) > 1:
            owner[len(ends)] = (u, 1)
            forced.append((len(ends) - 1, len(ends)))
            ends.append(1 + int(run[-1]))
    tour = closed_tour(weights.block(ends), forced=forced, solver=solver)
    seq = [0]
    forced_set = {frozenset(e) for e in forced}
    for a, b in zip(tour, tour[1:]):
        if b == 0:
            break
        if frozenset((a, b)) in forced_set:
            continue  # the unit was laid out when its first end was reached
        u, which = owner[b]
        run = 1 + np.asarray(units[u])
        seq.extend((run if which == 0 else run[::-1]).tolist())
    return np.asarray(seq)


def reorder(weights: Weights, seq: np.ndarray, solver, run=None) -> np.ndarray:
    """LKH over all points of a ring; beyond :data:`REFINE_WINDOW` points, in windows.

    Two passes of disjoint windows of ``REFINE_WINDOW - 1`` points, one
    fixed point between neighbours (the end of one window and the start of
    the next), the second pass shifted by half a window so every seam of
    the first lies inside a window of the second. Each window is a path
    between its two fixed neighbours; the windows of a pass are
    independent, so ``run`` may solve them in parallel with the same result.
    """
    n = len(seq)
    if n <= REFINE_WINDOW:
        tour = closed_tour(weights.block(seq), solver=solver or lkh_reorder)
        return seq[np.asarray(tour[:-1])]
    new = seq.copy()
    size = REFINE_WINDOW - 1
    for offset in (1, 1 + REFINE_WINDOW // 2):
        spans, jobs = [], []
        for s0 in range(offset, n, REFINE_WINDOW):
            win = new[s0 : s0 + size]
            end = s0 + len(win)
            nodes = np.r_[new[s0 - 1], new[end] if end < n else new[0], win]
            spans.append((s0, end, nodes))
            jobs.append((weights.block(nodes), solver))
        paths = (run or _serial)(_window_path, None, jobs)
        for (s0, end, nodes), order in zip(spans, paths):
            new[s0:end] = nodes[order]
    return new


def _serial(fn, scene, jobs, tick=None):
    return [fn(scene, *job) for job in jobs]


def _window_path(_scene, W: np.ndarray, solver) -> np.ndarray:
    """Order of a window's points (indices 2.. of ``W``) on the shortest path from node 0 to node 1."""
    tour = closed_tour(W, forced=[(0, 1)], solver=solver)
    tour = tour if tour[1] != 1 else tour[::-1]  # walk from node 0, away from node 1
    return np.asarray(tour[1:-2])


def ring_path(legplanner: LegPlanner, seq, clock: Clock):
    """The flown polyline of a ring of terminals (0 = depot, 1 + point)."""
    t = time.perf_counter()
    ring = np.r_[seq, 0] - 1
    pairs = list(zip(ring.tolist(), ring[1:].tolist()))
    pieces = [(pl, a, b) for pl, (a, b) in zip(legplanner.legs(pairs), pairs)]
    clock.add("paths", t)
    return join(pieces)
