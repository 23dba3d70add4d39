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

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .bound import held_karp_bound
from ..geometry.detour import clearance_detours
from ..coverage.generate import generate_viewpoints, with_viewpoints
from .cost import global_weights
from .hierarchy import (NEAR_RADII, REFINE_WINDOW, global_paths, global_stage, plan_zone, ring_path, visiting_order,
                        zone_stage)
from .legs import LegCache, LegPlanner, Legs, RoadmapView
from .nearpaths import check_memory
from .parallel import background, zone_runner
from .paths import polyline_length, shortest_path_closure, tighten
from .resample import improve_ring
from .roadmap import sample_free_points
from .stages import DENSIFY_ROUNDS, Clock, connected_roadmap, scene_region, smoothed_legs
from ..tsp import closed_tour, lkh_euclidean
from .zones import Zone, partition

__all__ = ["Plan", "Zone", "RoadmapView", "Legs", "LegCache", "LegPlanner", "plan", "euclidean_tour", "scene_region",
           "DENSIFY_ROUNDS", "REFINE_WINDOW", "NEAR_RADII"]

Observer = Callable[[str], None]
Progress = Callable[[str, int, int], None]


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
        A proven lower bound on every mission through these points that
        keeps the clearance from the convex obstacles: Held and Karp's bound
        (the subtour LP) on the tour through depot and points, each pair at
        least its straight line and the detour round a convex obstacle in
        the way (:func:`missionplan.planning.bound.held_karp_bound`,
        :mod:`missionplan.geometry.detour`), plus climb and landing.
    euclidean_tour : float
        The LKH tour on straight-line distances through depot and points,
        plus climb and landing: a good obstacle-free tour, not a bound (the
        planned tour may come out shorter when LKH misses the optimum).
    bound_method : str
        How ``lower_bound`` was computed ("held-karp (subtour LP)" up to 400
        points, "held-karp (sparse subtour LP)" beyond, "held-karp (optimal)"
        when the LP's solution is a tour, each with ", clearance detours"
        when some pair took a detour; "held-karp", "two nearest neighbours"
        if HiGHS fails; "exact" below 3 points).
    legs : LegPlanner
        Plans a clear leg between any two of the depot and the points (the
        sortie splitter's return and re-entry legs use it). Its one state is
        ``legs.cache`` (a :class:`~missionplan.planning.legs.LegCache`), warmed
        by the refinement and kept with the plan on purpose: see there.
    timings : dict
        Seconds per phase: ``graph`` (sampling, collision checks, graph),
        ``paths`` (shortest paths and smoothing), ``tsp`` (LKH), ``bound``
        (the Euclidean tour, the refinement's warm start, and the Held-Karp
        bound), ``coverage`` (viewpoint generation, coverage scenes only),
        ``total`` (all of it, wall clock); ``processes`` (3) when the zones
        and the bound ran in forked processes beside the global roadmap, so
        the phases overlap and add up to more than ``total``.
    coverage : CoverageResult or None
        With a ``coverage`` scene section: the coverage of the generated
        viewpoints (``scene`` then holds them as points ``cov-<k>``).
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
    legs: LegPlanner | None = field(default=None, repr=False)
    euclidean_tour: float = float("nan")
    bound_method: str = ""
    coverage: object = None

    @property
    def ratio(self) -> float:
        """``length / lower_bound`` (at least 1: the bound is proven)."""
        return self.length / self.lower_bound if self.lower_bound > 0 else float("nan")


def plan(scene, *, method: str = "hierarchical", solver=None, observer: Observer | None = None,
         workers: int | None = 1, scheduler: str | None = None, progress: Progress | None = None) -> Plan:
    """Plan the inspection tour of a scene.

    Parameters
    ----------
    scene : Scene
    method : "hierarchical" (Algorithm 1) or "flat" (one roadmap, one TSP)
    solver : TSP solver, see :mod:`missionplan.tsp` (default LKH via elkai)
    observer : called with a short message at each stage (progress display)
    workers : processes planning the zones (1: in-process; None: the cores;
        :func:`~missionplan.planning.parallel.background` says where each
        stage then runs); the plan is the same bytes for any value
    scheduler : address of a Dask distributed scheduler to run the zones on
    progress : called as ``progress(phase, done, total)`` while zones are planned

    Raises
    ------
    UnreachableError
        A roadmap still leaves points unconnected after densifying.
    MemoryLimitError
        A step would need more memory than is available (checked before it allocates).
    """
    if method not in ("hierarchical", "flat"):
        raise ValueError(f"method must be 'hierarchical' or 'flat', not {method!r}")
    say = observer or (lambda msg: None)
    started = time.perf_counter()
    clock = Clock()
    if scene.coverage is not None and scene.generated is None:
        say("coverage viewpoints")
        scene = with_viewpoints(scene, generate_viewpoints(scene))
        clock.t["coverage"] = time.perf_counter() - started
    zones = partition(scene)
    seeds = np.random.SeedSequence(scene.planner.seed).spawn(len(zones) + 1)
    with background(workers, scheduler, len(scene.points)) as beside:
        bounds = _Bounds(beside, scene)
        if method == "hierarchical":
            run = zone_runner(workers, scheduler, n_points=len(scene.points))
            path, labels, views, legplanner = _hierarchical(scene, zones, seeds, clock, solver, say, bounds, run,
                                                            _zone_ticks(progress), beside)
        else:
            path, labels, views, legplanner = _flat(scene, zones, [np.random.default_rng(s) for s in seeds], clock,
                                                    solver, say)
        euclid, bound, bound_time = bounds.result()
    t = time.perf_counter()
    say("tightening the tour")
    path, labels = _tighten_tour(scene, path, labels)
    clock.add("paths", t)
    order = labels[labels >= 0]
    climb = 2.0 * scene.takeoff_height
    timings = dict(clock.t)
    timings["bound"] = bound_time
    if beside.forked:
        timings["processes"] = 3.0
    timings["total"] = time.perf_counter() - started
    return Plan(scene=scene, method=method, order=order, path=path, path_point=labels, zones=zones,
                roadmaps=tuple(views), length=polyline_length(path) + climb,
                lower_bound=bound.value + climb, timings=timings, legs=legplanner, euclidean_tour=euclid + climb,
                bound_method=bound.method,
                coverage=None if scene.generated is None else scene.generated.coverage)


def _hierarchical(scene, zones, seeds, clock, solver, say, bounds, run, tick=None, beside=None):
    """Algorithm 1 (:mod:`missionplan.planning.hierarchy`); with ``planner.refine``, beyond it.

    ``bounds``: :class:`_Bounds` (its Euclidean ring is a warm start). With
    a forked ``beside`` the zones are planned in a process of their own
    while this one builds the global roadmap.
    """
    say(f"planning {len(zones)} zones")
    grng = np.random.default_rng(seeds[-1])
    if beside is not None and beside.forked:
        zoned = beside.submit(_zone_results, scene, zones, seeds[:-1], solver)
        paths = global_paths(scene, grng, clock, say)
        results = zoned.result()
        for r in results:
            clock.merge(r.timings)
        if tick is not None:
            tick(len(results), len(results))
    else:
        results = zone_stage(scene, zones, seeds[:-1], clock, solver, run, tick)
        paths = None
    grm, closure, weights, units = global_stage(scene, zones, results, grng, clock, say, paths)
    t = time.perf_counter()
    seq = visiting_order(scene, weights, units, bounds.ring(), solver, say, run)
    clock.add("tsp", t)
    n = len(scene.points)
    where = np.empty(n, int)
    local = np.empty(n, int)
    for z, zone in enumerate(zones):
        where[zone.points] = z
        local[zone.points] = np.arange(len(zone.points))
    legplanner = LegPlanner(scene, grm, closure, where, local, [r.legs for r in results])
    if scene.planner.refine and scene.planner.cost != "simulated":  # simulated: zone legs chosen by flight time
        say("re-planning the flown legs")
        # One more child of the plan's seed, after the zones' and the global roadmap's (theirs unchanged).
        rng = np.random.default_rng(np.random.SeedSequence(scene.planner.seed).spawn(len(zones) + 2)[-1])
        seq = improve_ring(scene, legplanner, weights, seq, rng, clock, solver, run)
    path, labels = ring_path(legplanner, seq, clock)
    views = [r.view for r in results] + [RoadmapView("global", grm.nodes, grm.edges, grm.n_terminals)]
    return path, labels, views, legplanner


def _zone_ticks(progress):
    """``tick(done, total)`` reporting the zones to ``progress``, or None."""
    return (lambda done, total: progress("zones", done, total)) if progress else None


def _zone_results(scene, zones, seeds, solver) -> list:
    """Every zone's step 2 in turn (the job of a process beside the global roadmap)."""
    return [plan_zone(scene, zone, seed, solver) for zone, seed in zip(zones, seeds)]


class _Bounds:
    """The Euclidean tour, then the proven lower bound over it: two jobs beside the plan.

    The tour starts at once (the refinement's warm start). Forked, the LP
    starts when :meth:`ring` is first asked, so it runs beside the tour's
    refinement; in-process it runs at once too, before the roadmaps take
    their memory (a large scene's peak stays the planner's own).
    """

    def __init__(self, beside, scene) -> None:
        self.beside, self.scene = beside, scene
        self.tour = beside.submit(_euclid, scene)
        self.lp = None
        if not beside.forked:
            self.ring()

    def ring(self) -> np.ndarray:
        length, ring, _ = self.tour.result()
        if self.lp is None:
            self.lp = self.beside.submit(_lower_bound, self.scene, length, ring)
        return ring

    def result(self):
        """``(tour length, bound, seconds of both)``."""
        self.ring()
        length, _, seconds = self.tour.result()
        bound, more = self.lp.result()
        return length, bound, seconds + more


def _euclid(scene):
    t = time.perf_counter()
    length, ring = euclidean_tour(scene)
    return length, ring, time.perf_counter() - t


def _lower_bound(scene, euclid: float, ring: np.ndarray):
    t = time.perf_counter()
    detours = clearance_detours(scene)  # none round mesh parts: the method says "clearance detours" only with some
    bound = held_karp_bound(np.vstack([scene.depot[None], scene.points]), euclid, np.r_[ring, 0],
                            detours.lengths if detours.hulls else None)
    return bound, time.perf_counter() - t


#: Bytes of the flat plan's Dijkstra from every terminal, per (terminal, node): a float64 distance, an int32 predecessor.
FLAT_BYTES_PER_ENTRY = 12.0
#: Bytes per terminal pair while its leg is smoothed (3.5 KB measured at the peak on the bridge, 322 B kept).
FLAT_BYTES_PER_LEG = 3500.0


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
    rm = connected_roadmap(scene, "flat", terminals, names, lower, upper, 0, scene.planner.edge_radius, rngs[-1],
                            clock, anchor=0, fixed_samples=zone_samples, long_samples=gsamples,
                            long_radius=scene.planner.global_edge_radius)
    views = [RoadmapView("flat", rm.nodes, rm.edges, rm.n_terminals)]
    t, T, N = time.perf_counter(), rm.n_terminals, len(rm.nodes)
    check_memory(FLAT_BYTES_PER_ENTRY * T * N + FLAT_BYTES_PER_LEG * T * (T - 1) / 2,
                 f"the flat plan's paths between all {T} terminals ({N} roadmap nodes)",
                 "the number of points, or plan hierarchically (without --flat)")
    closure = shortest_path_closure(rm)
    clock.add("paths", t)
    legs = smoothed_legs(scene, rm, clock, closure=closure)
    t = time.perf_counter()
    say("flat tour")
    tour = closed_tour(global_weights(scene, legs.length), solver=solver)
    clock.add("tsp", t)
    seeded = LegCache({(a - 1, b - 1): pl for (a, b), pl in legs.polylines.items()})  # roadmap terminals -> points
    legplanner = LegPlanner(scene, rm, closure, cache=seeded)
    path, labels = ring_path(legplanner, np.asarray(tour[:-1]), clock)
    return path, labels, views, legplanner


def _tighten_tour(scene, path, labels):
    fixed = labels >= 0
    fixed[0] = fixed[-1] = True
    out, kept = tighten([path], scene.obstacle_set, scene.vehicle.clearance, fixed=[fixed], return_kept=True)
    return out[0], labels[kept[0]]


def euclidean_tour(scene) -> tuple[float, np.ndarray]:
    """Obstacle-free Euclidean closed tour through the depot and every point (LKH).

    This ignores obstacles; it is the refinement's warm start and the
    target of the Held-Karp ascent, not a bound (LKH may miss the optimum).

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
