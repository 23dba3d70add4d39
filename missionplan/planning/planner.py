"""``plan(scene)``: the paper's Algorithm 1, or its flat variant.

Hierarchical (Sections 3.2-3.3)::

    zones = partition(scene)                           # eqs. 5-7
    for each zone:                                     # step 2
        roadmap  = zone roadmap over its points        # eqs. 8-12
        legs     = smoothed shortest paths between its points
        order    = hamiltonian_path(leg lengths)       # eq. 14 (dummy node)
    global roadmap over depot + entry/exit points      # eqs. 15-17
    tour = closed_tour(global legs, forced entry-exit) # eq. 18
    path = zone paths inserted into the tour, then tightened

Flat: one roadmap over the depot and every point (the zones' samples and
the global samples together), one closed tour.

Every random draw comes from one ``SeedSequence(planner.seed)`` spawned
into one child per zone and one for the global roadmap, in a fixed order:
the same scene and seed give the same plan, bit for bit.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .cost import global_weights, zone_weights
from ..errors import UnreachableError
from .paths import chain, polyline_length, shortest_path_closure, smooth_chains, tighten
from .roadmap import Roadmap, build_roadmap, sample_free_points
from .tour import closed_tour, hamiltonian_path, lkh_euclidean
from .zones import Zone, partition, region_padding

__all__ = ["Plan", "Zone", "RoadmapView", "Legs", "LegPlanner", "plan", "euclidean_tour", "scene_region", "DENSIFY_ROUNDS", "REFINE_WINDOW"]

log = logging.getLogger("missionplan")

#: How many times a disconnected roadmap gets more samples before giving up.
DENSIFY_ROUNDS = 3

Observer = Callable[[str], None]


@dataclass(frozen=True, eq=False)
class RoadmapView:
    """A roadmap for display and reports: node coordinates and edges."""

    label: str
    nodes: np.ndarray
    edges: np.ndarray
    n_terminals: int = 0


@dataclass(frozen=True, eq=False)
class Legs:
    """Smoothed shortest legs between the terminals of one roadmap.

    Attributes
    ----------
    length : (t, t)
        Metres along each smoothed leg (0 on the diagonal).
    polylines : dict
        ``(a, b) -> (k, 3)`` for ``a < b``; reverse it for ``b -> a``.
    """

    length: np.ndarray
    polylines: dict

    def leg(self, a: int, b: int) -> np.ndarray:
        """The polyline from terminal ``a`` to terminal ``b``."""
        if a == b:
            return self.polylines.get((a, a), np.zeros((0, 3)))
        return self.polylines[(a, b)] if a < b else self.polylines[(b, a)][::-1]


class LegPlanner:
    """Clear legs between any two of the depot (``-1``) and the inspection points.

    Inside a zone a leg is the zone's smoothed leg; anything else is the
    shortest path on the global (or flat) roadmap, whose terminals are the
    depot and every point, smoothed. Legs are cached.
    """

    def __init__(self, scene, roadmap: Roadmap, closure, where=None, local=None, zone_legs=()) -> None:
        self.scene = scene
        self.roadmap = roadmap
        self.closure = closure
        self.where = where
        self.local = local
        self.zone_legs = zone_legs
        self._cache: dict = {}

    def length(self, a: int, b: int) -> float:
        """Metres along :meth:`leg`."""
        return polyline_length(self.leg(a, b))

    def leg(self, a: int, b: int) -> np.ndarray:
        """Polyline (k, 3) from ``a`` to ``b``, both ends included."""
        return self.legs([(a, b)])[0]

    def legs(self, pairs) -> list:
        """Polylines for many ``(a, b)`` pairs at once (one vectorised smoothing)."""
        out: list = [None] * len(pairs)
        todo = []
        for k, (a, b) in enumerate(pairs):
            a, b = int(a), int(b)
            if a == b:
                out[k] = (self.scene.depot if a < 0 else self.scene.points[a])[None].copy()
            elif a >= 0 and b >= 0 and self.where is not None and self.where[a] == self.where[b]:
                out[k] = self.zone_legs[self.where[a]].leg(self.local[a], self.local[b])
            elif (min(a, b), max(a, b)) in self._cache:
                pl = self._cache[(min(a, b), max(a, b))]
                out[k] = pl if a < b else pl[::-1]
            else:
                todo.append(k)
        if todo:
            lo_hi = [(min(pairs[k]), max(pairs[k])) for k in todo]
            fresh = sorted(set(lo_hi))
            chains = [self.roadmap.nodes[chain(self.closure, a + 1, b + 1)] for a, b in fresh]
            for key, pl in zip(fresh, smooth_chains(chains, self.scene.obstacle_set, self.scene.vehicle.clearance)):
                self._cache[key] = pl
            for k, key in zip(todo, lo_hi):
                pl = self._cache[key]
                out[k] = pl if int(pairs[k][0]) == key[0] else pl[::-1]
        return out


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned tour.

    Attributes
    ----------
    scene : Scene
    method : "hierarchical" or "flat"
    order : (k,) int
        Inspection point indices in visiting order.
    path : (w, 3)
        The flown polyline from ``scene.depot`` through every inspection
        point back to ``scene.depot``; metres, local ENU.
    path_point : (w,) int
        Inspection point index of each path vertex, -1 for transit vertices.
    zones : tuple of Zone
    roadmaps : tuple of RoadmapView
        Zone roadmaps, then the global one (hierarchical) or the flat one.
    length : float
        Metres along ``path`` plus the take-off climb and the landing.
    lower_bound : float
        Length of the obstacle-free Euclidean tour through depot and points
        (LKH on straight-line distances), plus climb and landing: no mission
        through these points is shorter (up to LKH's own optimality gap).
    legs : LegPlanner
        Plans a clear leg between any two of the depot and the points (the
        sortie splitter's return and re-entry legs use it).
    timings : dict
        Seconds per phase: ``graph`` (sampling, collision checks, graph),
        ``paths`` (shortest paths and smoothing), ``tsp`` (LKH), ``bound``
        (the Euclidean tour: the lower bound, and the refinement's warm
        start), ``total`` (all of it, wall clock).
    """

    scene: object
    method: str
    order: np.ndarray
    path: np.ndarray
    path_point: np.ndarray
    zones: tuple
    roadmaps: tuple
    length: float
    lower_bound: float
    timings: dict = field(default_factory=dict)
    legs: object = field(default=None, repr=False)

    @property
    def ratio(self) -> float:
        """``length / lower_bound``."""
        return self.length / self.lower_bound if self.lower_bound > 0 else float("nan")


class _Clock:
    def __init__(self) -> None:
        self.t = {"graph": 0.0, "paths": 0.0, "tsp": 0.0}

    def add(self, phase: str, since: float) -> float:
        now = time.perf_counter()
        self.t[phase] += now - since
        return now


def scene_region(scene) -> tuple[np.ndarray, np.ndarray]:
    """Box around every obstacle, point and the depot, padded; the global roadmap samples there."""
    parts = [scene.points, scene.depot[None], scene.start[None]]
    parts += [o.polytope.vertices for o in scene.obstacles]
    allp = np.vstack(parts)
    pad = max(region_padding(scene), 0.25 * scene.planner.global_edge_radius)
    lower = allp.min(axis=0) - pad
    upper = allp.max(axis=0) + pad
    if scene.ground is not None:
        lower[2] = max(lower[2], scene.ground + scene.vehicle.clearance)
    upper[2] = max(upper[2], lower[2] + pad)
    return lower, upper


def plan(scene, *, method: str = "hierarchical", solver=None, observer: Observer | None = None) -> Plan:
    """Plan the inspection tour of a scene.

    Parameters
    ----------
    scene : Scene
    method : "hierarchical" (Algorithm 1) or "flat" (one roadmap, one TSP)
    solver : TSP solver, see :mod:`missionplan.planning.tour` (default LKH via elkai)
    observer : called with a short message at each stage (progress display)

    Raises
    ------
    UnreachableError
        A roadmap still leaves points unconnected after densifying.
    """
    if method not in ("hierarchical", "flat"):
        raise ValueError(f"method must be 'hierarchical' or 'flat', not {method!r}")
    say = observer or (lambda msg: None)
    started = time.perf_counter()
    clock = _Clock()
    zones = partition(scene)
    seeds = np.random.SeedSequence(scene.planner.seed).spawn(len(zones) + 1)
    rngs = [np.random.default_rng(s) for s in seeds]
    t = time.perf_counter()
    bound, euclid_ring = euclidean_tour(scene)
    bound_time = time.perf_counter() - t
    if method == "hierarchical":
        path, labels, views, legplanner = _hierarchical(scene, zones, rngs, clock, solver, say, euclid_ring)
    else:
        path, labels, views, legplanner = _flat(scene, zones, rngs, clock, solver, say)
    t = time.perf_counter()
    say("tightening the tour")
    path, labels = _tighten_tour(scene, path, labels)
    clock.add("paths", t)
    order = labels[labels >= 0]
    climb = 2.0 * scene.takeoff_height
    timings = dict(clock.t)
    timings["bound"] = bound_time
    timings["total"] = time.perf_counter() - started
    return Plan(
        scene=scene,
        method=method,
        order=order,
        path=path,
        path_point=labels,
        zones=zones,
        roadmaps=tuple(views),
        length=polyline_length(path) + climb,
        lower_bound=bound + climb,
        timings=timings,
        legs=legplanner,
    )


# ----------------------------------------------------------------------------
# Stages
# ----------------------------------------------------------------------------


def _connected_roadmap(scene, label, terminals, names, lower, upper, n, radius, rng, clock, *, anchor=None,
                       fixed_samples=None, long_samples=None, long_radius=None,
                       knob="planner.intermediate_points"):
    """Sample, connect, and densify until every terminal is connected (bounded).

    Nodes are the terminals, ``n`` fresh samples in the box (more on each
    densification), ``fixed_samples`` and ``long_samples``; pairs among the
    terminals and ``long_samples`` may reach ``long_radius``.
    """
    obstacles = scene.obstacle_set
    clearance = scene.vehicle.clearance
    t = time.perf_counter()
    fixed = np.zeros((0, 3)) if fixed_samples is None else fixed_samples
    longs = np.zeros((0, 3)) if long_samples is None else long_samples
    drawn = sample_free_points(rng, lower, upper, n, obstacles, clearance)
    for round_ in range(DENSIFY_ROUNDS + 1):
        samples = np.vstack([drawn, fixed, longs])
        long_nodes = None
        if long_radius is not None:
            first_long = len(terminals) + len(drawn) + len(fixed)
            long_nodes = np.r_[np.arange(len(terminals)), first_long + np.arange(len(longs))]
        rm = build_roadmap(label, terminals, samples, radius, obstacles, clearance,
                           long_radius=long_radius, long_nodes=long_nodes)
        comp = rm.terminal_components()
        main = comp[anchor] if anchor is not None else np.bincount(comp).argmax()
        bad = np.flatnonzero(comp != main)
        if not len(bad):
            clock.add("graph", t)
            return rm
        if round_ < DENSIFY_ROUNDS:
            log.info("%s: %d terminals unconnected, densifying", label, len(bad))
            more = max(n, 200) * (2**round_)
            drawn = np.vstack([drawn, sample_free_points(rng, lower, upper, more, obstacles, clearance)])
    clock.add("graph", t)
    raise UnreachableError([names[i] for i in bad], knob, f"roadmap {label!r} after {DENSIFY_ROUNDS} densifications")


def _smoothed_legs(scene, rm: Roadmap, clock, subset=None, closure=None) -> Legs:
    """Shortest roadmap paths between all pairs of ``subset`` terminals, each smoothed.

    Indices in the returned :class:`Legs` are positions in ``subset``
    (default: all terminals).
    """
    t = time.perf_counter()
    closure = closure or shortest_path_closure(rm)
    sub = np.arange(rm.n_terminals) if subset is None else np.asarray(subset)
    n = len(sub)
    pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
    chains = [rm.nodes[chain(closure, int(sub[a]), int(sub[b]))] for a, b in pairs]
    smooth = smooth_chains(chains, scene.obstacle_set, scene.vehicle.clearance)
    length = np.zeros((n, n))
    polylines = {}
    for (a, b), pl in zip(pairs, smooth):
        polylines[(a, b)] = pl
        length[a, b] = length[b, a] = polyline_length(pl)
    clock.add("paths", t)
    return Legs(length=length, polylines=polylines)


def _zone_order(scene, zone: Zone, rng, clock, solver, say):
    """Step 2: a zone's roadmap, its smoothed legs and its Hamiltonian path."""
    names = [scene.point_names[i] for i in zone.points]
    say(f"zone {zone.label}: roadmap")
    rm = _connected_roadmap(scene, zone.label, scene.points[zone.points], names, zone.lower, zone.upper,
                            scene.planner.intermediate_points, scene.planner.edge_radius, rng, clock)
    legs = _smoothed_legs(scene, rm, clock)
    if scene.planner.cost == "simulated":
        from .cost import simulated_zone_legs

        # Section 3.2: the fastest of three simulated paths per pair becomes
        # the zone's leg; its simulated time is the weight.
        say(f"zone {zone.label}: simulating legs")
        t = time.perf_counter()
        legs, weights, _ = simulated_zone_legs(scene, rm, legs)
        clock.t["simulate"] = clock.t.get("simulate", 0.0) + time.perf_counter() - t
    else:
        weights = zone_weights(scene, legs)
    t = time.perf_counter()
    order = hamiltonian_path(weights, solver=solver)
    clock.add("tsp", t)
    return rm, legs, order, weights


def _hierarchical(scene, zones, rngs, clock, solver, say, euclid_ring=None):
    """Algorithm 1 on the scene's zones; with ``planner.refine``, beyond it.

    The paper's variant (``refine: false``): each zone's Hamiltonian path
    is one unit, the global tour orders the units with their entry-exit
    edges forced, and the zone paths are inserted.

    With ``refine`` (the default) two more orders compete, and the shortest
    by leg length wins:

    * *Euclidean warm start*: the order of the obstacle-free Euclidean tour
      (computed anyway for the lower bound). The hierarchy fixes each zone's
      entry, exit and inner order before the zones are ordered, the
      sub-optimality the paper's Section 5 names; along a row of pylons it
      flies back empty, where a good tour inspects one side of every pylon
      on the way out and the other on the way back;
    * *re-ordered*: LKH re-orders all points of the better of the two with
      the leg lengths the plan already has (zone legs between a zone's own
      points, global-roadmap paths between any two: obstacle-aware), as one
      closed tour up to :data:`REFINE_WINDOW` points, else in overlapping
      windows with fixed ends.
    """
    n = len(scene.points)
    views, zone_legs, units_whole, zone_weight = [], [], [], []
    where = np.empty(n, int)
    local = np.empty(n, int)
    for z, (zone, rng) in enumerate(zip(zones, rngs)):
        rm, legs, order, weights = _zone_order(scene, zone, rng, clock, solver, say)
        zone_weight.append(weights)
        views.append(RoadmapView(zone.label, rm.nodes, rm.edges, rm.n_terminals))
        zone_legs.append(legs)
        where[zone.points] = z
        local[zone.points] = np.arange(len(zone.points))
        units_whole.append(zone.points[np.asarray(order)])
    # The global roadmap: its terminals are the depot and every inspection
    # point, so any leg between zones can be asked for; each global tour
    # sees only the depot and the units' ends (eq. 16).
    terminals = np.vstack([scene.depot[None], scene.points])
    names = ["start", *scene.point_names]
    lower, upper = scene_region(scene)
    say("global roadmap")
    grm = _connected_roadmap(scene, "global", terminals, names, lower, upper,
                             scene.planner.global_intermediate_points, scene.planner.global_edge_radius,
                             rngs[-1], clock, anchor=0, knob="planner.global_intermediate_points")
    views.append(RoadmapView("global", grm.nodes, grm.edges, grm.n_terminals))
    t = time.perf_counter()
    # Above one refinement window the re-ordering is local, so the global
    # searches stop at GLOBAL_SEARCH_RADII x global_edge_radius; the rows the
    # unit tours need are then made exact, and farther pairs get a lower
    # bound (the larger of the radius and the straight line) until a leg
    # between them is actually asked for.
    windowed = scene.planner.refine and n + 1 > REFINE_WINDOW
    limit = GLOBAL_SEARCH_RADII * scene.planner.global_edge_radius if windowed else np.inf
    gclosure = shortest_path_closure(grm, limit=limit)
    gclosure.make_exact([0] + [1 + int(run[k]) for run in units_whole for k in (0, -1)])
    D = gclosure.length.copy()  # (1 + n, 1 + n), index 0 = depot
    far = ~np.isfinite(D)
    if far.any():
        tp = grm.nodes[: grm.n_terminals]
        a, b = np.nonzero(far)
        D[a, b] = np.maximum(limit, np.linalg.norm(tp[a] - tp[b], axis=1))
    for z, zone in enumerate(zones):
        idx = 1 + zone.points
        D[np.ix_(idx, idx)] = np.minimum(D[np.ix_(idx, idx)], zone_legs[z].length)
    D = global_weights(scene, D)
    if scene.planner.cost != "distance":  # the zones' own weights (times) inside each zone
        for z, zone in enumerate(zones):
            idx = 1 + zone.points
            D[np.ix_(idx, idx)] = np.minimum(D[np.ix_(idx, idx)], zone_weight[z])
    clock.add("paths", t)
    t = time.perf_counter()
    say("global tour")
    candidates = [_unit_tour(D, units_whole, solver)]
    if scene.planner.refine:
        if euclid_ring is not None:
            candidates.append(euclid_ring)
        best = min(candidates, key=lambda seq: _ring_cost(D, seq))
        say("refining the visiting order")
        candidates.append(_reorder(D, best, solver))
    seq = min(candidates, key=lambda seq: _ring_cost(D, seq))
    clock.add("tsp", t)
    legplanner = LegPlanner(scene, grm, gclosure, where, local, zone_legs)
    path, labels = _ring_path(legplanner, seq, clock)
    return path, labels, views, legplanner


#: Largest number of points LKH re-orders in one instance; longer tours are
#: re-ordered in overlapping windows of this size.
REFINE_WINDOW = 250

#: In windowed refinement, global roadmap searches stop at this many
#: ``global_edge_radius`` (48 pylons: 1.0 s instead of 2.9 s).
GLOBAL_SEARCH_RADII = 8.0


def _ring_cost(D: np.ndarray, seq: np.ndarray) -> float:
    return float(D[seq, np.roll(seq, -1)].sum())


def _unit_tour(D: np.ndarray, units, solver) -> np.ndarray:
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
    ends = np.asarray(ends)
    tour = closed_tour(D[np.ix_(ends, ends)], forced=forced, solver=solver)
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


def _reorder(D: np.ndarray, seq: np.ndarray, solver) -> np.ndarray:
    """LKH over all points of a ring (windows of :data:`REFINE_WINDOW` beyond that size)."""
    n = len(seq)
    if n <= REFINE_WINDOW:
        tour = closed_tour(D[np.ix_(seq, seq)], solver=solver)
        return seq[np.asarray(tour[:-1])]
    new = seq.copy()
    step = REFINE_WINDOW // 2
    for s0 in range(1, n, step):
        win = new[s0 : s0 + REFINE_WINDOW]
        a = new[s0 - 1]
        b = new[s0 + len(win)] if s0 + len(win) < n else new[0]
        nodes = np.r_[a, b, win]
        tour = closed_tour(D[np.ix_(nodes, nodes)], forced=[(0, 1)], solver=solver)
        # Walk from a, away from b, through the window, to b.
        tour = tour if tour[1] != 1 else tour[::-1]
        new[s0 : s0 + len(win)] = nodes[np.asarray(tour[1:-2])]
    return new


def _ring_path(legplanner: LegPlanner, seq, clock):
    """The flown polyline of a ring of terminals (0 = depot, 1 + point)."""
    t = time.perf_counter()
    ring = np.r_[seq, 0] - 1
    pairs = list(zip(ring.tolist(), ring[1:].tolist()))
    pieces = [(pl, a, b) for pl, (a, b) in zip(legplanner.legs(pairs), pairs)]
    clock.add("paths", t)
    return _join(pieces)


def _flat(scene, zones, rngs, clock, solver, say):
    """One roadmap over the depot and every point, one closed tour."""
    n = scene.planner.intermediate_points
    obstacles = scene.obstacle_set
    clearance = scene.vehicle.clearance
    t = time.perf_counter()
    samples = [sample_free_points(rng, z.lower, z.upper, n, obstacles, clearance) for z, rng in zip(zones, rngs)]
    lower, upper = scene_region(scene)
    gsamples = sample_free_points(rngs[-1], lower, upper, scene.planner.global_intermediate_points, obstacles, clearance)
    clock.add("graph", t)
    terminals = np.vstack([scene.depot[None], scene.points])
    names = ["start", *scene.point_names]
    say("flat roadmap")
    zone_samples = np.vstack(samples) if samples else np.zeros((0, 3))
    rm = _connected_roadmap(scene, "flat", terminals, names, lower, upper, 0, scene.planner.edge_radius, rngs[-1],
                            clock, anchor=0, fixed_samples=zone_samples, long_samples=gsamples,
                            long_radius=scene.planner.global_edge_radius)
    views = [RoadmapView("flat", rm.nodes, rm.edges, rm.n_terminals)]
    t = time.perf_counter()
    closure = shortest_path_closure(rm)
    clock.add("paths", t)
    legs = _smoothed_legs(scene, rm, clock, closure=closure)
    t = time.perf_counter()
    say("flat tour")
    tour = closed_tour(global_weights(scene, legs.length), solver=solver)
    clock.add("tsp", t)
    legplanner = LegPlanner(scene, rm, closure)
    legplanner._cache.update({(a - 1, b - 1): pl for (a, b), pl in legs.polylines.items()})
    path, labels = _ring_path(legplanner, np.asarray(tour[:-1]), clock)
    return path, labels, views, legplanner


def _join(pieces):
    """Concatenate leg polylines into one path with vertex labels.

    Each piece is ``(polyline, first_label, last_label)`` for a leg (its
    interior vertices are transit) or ``(polyline, labels)`` for a ready
    labelled path. Junction vertices shared by consecutive pieces appear once.
    """
    pts, labs = [], []
    for piece in pieces:
        if len(piece) == 3:
            pl, a, b = piece
            lab = np.full(len(pl), -1)
            lab[0], lab[-1] = a, b
        else:
            pl, lab = piece
        if pts:
            pl, lab = pl[1:], lab[1:]
        pts.append(np.asarray(pl, float))
        labs.append(np.asarray(lab, int))
    path = np.vstack(pts)
    labels = np.concatenate(labs)
    # Drop exact repeats of the same transit vertex.
    keep = np.ones(len(path), bool)
    same = np.all(path[1:] == path[:-1], axis=1) & (labels[1:] < 0)
    keep[1:] = ~same
    return path[keep], labels[keep]


def _tighten_tour(scene, path, labels):
    fixed = labels >= 0
    fixed[0] = fixed[-1] = True
    out, kept = tighten([path], scene.obstacle_set, scene.vehicle.clearance, fixed=[fixed], return_kept=True)
    return out[0], labels[kept[0]]


def euclidean_tour(scene) -> tuple[float, np.ndarray]:
    """Obstacle-free Euclidean closed tour through the depot and every point (LKH).

    This ignores obstacles, so no mission visiting these points can be
    shorter than the optimal such tour; LKH finds it or comes within a
    fraction of a percent on these sizes.

    Returns
    -------
    length : float, metres
    ring : (1 + k,) int
        Terminal indices from the depot (0 = depot, 1 + i = point i).
    """
    pts = np.vstack([scene.depot[None], scene.points])
    if len(pts) < 2:
        return 0.0, np.zeros(1, int)
    t = np.asarray(lkh_euclidean(pts))
    return float(np.linalg.norm(np.diff(pts[t], axis=0), axis=1).sum()), t[:-1]
