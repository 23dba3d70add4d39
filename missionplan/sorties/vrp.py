"""Battery sorties as a vehicle routing problem (PyVRP behind one function).

`vrp_sorties` takes a plan whose tour was split into sorties by
:func:`missionplan.sorties.split.split_sorties` ("route first, cluster second")
and solves the same problem as a distance- and duration-constrained VRP:
one depot (the point above ``start``), every inspection point a client,
each route one battery. The split's sorties seed the search, so the VRP
result is never worse than the split by the solver's own costs; it is
then flown with real legs and re-estimated with
:func:`~missionplan.mission.estimate.estimate_flight_time`, and the caller keeps it
only when that total is lower.

The VRP's costs
---------------
Every inspection point is a stop, so each leg is flown rest to rest:

* arc duration ``a -> b``: :meth:`~missionplan.mission.estimate.TimeModel.leg` (the scene's ``vehicle.model``) of
  the leg's length at ``max_speed`` (the braking and re-acceleration
  overhead of each stop is in it), plus the take-off climb on arcs leaving
  the depot and the landing descent on arcs entering it;
* service duration at each point: ``hold_time`` plus the model's ``stop_overhead`` (settling);
  in the ArduPilot dialect the arcs between points add the longer hold
  (:func:`~missionplan.mission.estimate.ardupilot_hold_extra` of the turn);
* route duration limit: ``vehicle.max_flight_time``;
* route "distance": the mission items the route adds (a waypoint per leg
  vertex, and the gimbal and photo items of each stop), limited to
  ``vehicle.max_items - 3`` (take-off, speed, landing) when set.

Leg lengths. Between the depot and every point, and between each point and
its :data:`NEIGHBOURS` nearest (straight-line) points: the straight segment
when it keeps ``vehicle.clearance`` (exact check,
:func:`missionplan.geometry.polytope.segments_clearance_ok`; the roadmap leg of such
a pair is that segment), else the leg the plan's
:class:`~missionplan.planning.planner.LegPlanner` plans on the roadmap. The legs the
split's sorties fly (the tour's own legs between consecutive points, the
return and re-entry legs) keep their own polylines and lengths, so the
warm start is costed as flown. Every other
pair costs :data:`FAR_FACTOR` times its roadmap shortest-path length (an
estimate; planning all ``n^2 / 2`` legs would take about 40 minutes at
1,440 points, 10 s at 360). A
route that uses such a pair is flown with its real leg and re-estimated,
and a route the re-estimate finds over a limit rejects the VRP result.

Durations are whole milliseconds (rounded). Units: metres, seconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry.polyline import polyline_length
from ..geometry.obstacles import segments_clearance_ok
from ..geometry.surfaces import compass_heading
from ..mission.core import point_yaw
from ..mission.estimate import (FIXED_ITEMS, ardupilot_hold_extra, item_count, items_per_stop, path_flight_time,
                                time_model)
from .split import DEPOT, Sortie

__all__ = ["VrpResult", "vrp_sorties", "iteration_budget", "NEIGHBOURS", "FAR_FACTOR", "TIME_LIMIT", "ITERATIONS", "NEAR_LIMIT"]

#: Nearest points per point whose legs are measured exactly.
NEIGHBOURS = 40
#: Factor on the roadmap shortest-path length of pairs that are not measured.
FAR_FACTOR = 1.1
#: No wall-clock cap: a cap would make the result depend on the machine's
#: speed, and the same scene and seed must give the same mission. The
#: iteration budget (:func:`iteration_budget`) bounds the time instead.
#: The VRP plans each route within this fraction of ``max_flight_time``: its arc
#: durations take every arc as flown straight (heading turns included), and the
#: re-estimate with the real legs must still fit.
SHIFT_MARGIN = 0.97
TIME_LIMIT = None
#: A VRP route within this fraction of a limit is reported as ended by it.
NEAR_LIMIT = 0.95
#: Iteration budget of the search on small scenes; see :func:`iteration_budget`.
ITERATIONS = 1000


def iteration_budget(n_points: int) -> int:
    """Search iterations for ``n_points`` clients: 1000 up to 200 points, fewer beyond.

    PyVRP's iteration cost grows about linearly with the clients; this keeps
    the search near 5 s on a 2-core machine (48 pylons, 1440 points: 138).
    """
    return int(max(50, min(ITERATIONS, 200_000 // max(n_points, 1))))

_MS = 1000.0  # PyVRP durations are integers: milliseconds


@dataclass(frozen=True, eq=False)
class VrpResult:
    """What `vrp_sorties` found.

    Attributes
    ----------
    sorties : list of Sortie
        One per route, flown with real legs, each re-estimated. ``reason`` is ``"vrp: "`` and the
        limit(s) the route comes within :data:`NEAR_LIMIT` of, or ``"vrp: shorter total"``.
    total : float
        Sum of their estimated times, seconds.
    feasible : bool
        Every sortie within ``max_flight_time`` and ``max_items`` by the re-estimate.
    timings : dict
        Seconds: ``matrix`` (clearance checks and legs), ``solve`` (PyVRP), ``sorties`` (legs and estimates).
    pairs : dict
        Pairs measured: ``clear`` (straight), ``legs`` (planned on the roadmap), ``estimated`` (the rest).
    iterations : int
        PyVRP iterations run.
    """

    sorties: list
    total: float
    feasible: bool
    timings: dict
    pairs: dict
    iterations: int


def _turn_waits(scene, tm, travel) -> np.ndarray:
    """Seconds point b waits for its heading after point a, as if flown straight (the routes are re-estimated)."""
    def angle(a, b):
        d = np.abs((b - a + 180.0) % 360.0 - 180.0)
        return np.where(np.isfinite(d), d, 0.0)

    X = np.asarray(scene.points, float)
    yaw = point_yaw(scene, np.arange(len(X)), np.nan)
    chord = compass_heading((X[None, :, :] - X[:, None, :]).reshape(-1, 3)).reshape(len(X), len(X))
    # from a's heading (a straight arc), or from the arc's own heading (an arc through transit vertices)
    turn = np.maximum(angle(yaw[:, None], yaw[None, :]), angle(chord, yaw[None, :]))
    wait = tm.turn_wait(turn, travel + tm.stop_overhead)
    if getattr(scene.vehicle, "autopilot", "px4") == "ardupilot":  # the dialect's longer hold at b
        wait = wait + ardupilot_hold_extra(turn)
    return wait


def vrp_sorties(plan, split, *, seed: int = 0, time_limit: float | None = TIME_LIMIT, iterations: int | None = None,
                neighbours: int = NEIGHBOURS) -> VrpResult:
    """Solve the sortie problem of ``plan`` as a VRP, warm-started from ``split``.

    Parameters
    ----------
    plan : Plan
        Its ``scene`` (vehicle limits, camera) and ``legs`` (the leg planner) are used.
    split : list of Sortie
        The split's sorties (:func:`~missionplan.sorties.split.split_sorties`): the initial solution.
    seed : int
        PyVRP's seed: the same seed and budget give the same routes.
    time_limit : float or None
        Optional wall-clock cap, seconds (default none: a cap breaks determinism).
    iterations : int or None
        Iteration budget (default :func:`iteration_budget` of the point count).
    neighbours : int
        Nearest points per point whose legs are measured exactly (see the module docstring).

    Returns
    -------
    VrpResult
    """
    scene = plan.scene
    v = scene.vehicle
    max_t = math.inf if v.max_flight_time is None else float(v.max_flight_time)
    max_n = math.inf if v.max_items is None else int(v.max_items)
    t0 = time.perf_counter()
    known = _known_legs(split)
    L, clear, counts, nverts = _lengths(plan, neighbours, known)
    per_stop = items_per_stop(scene.camera, scene.camera is not None, scene.vehicle.autopilot)
    tm = time_model(v)
    dur_ms, items = _matrices(scene, tm, L, nverts, per_stop)
    t_matrix = time.perf_counter() - t0

    t1 = time.perf_counter()
    routes, n_iter = _solve(scene, tm, split, dur_ms, items, max_t, max_n, seed=seed, time_limit=time_limit,
                            iterations=iterations)
    t_solve = time.perf_counter() - t1

    t2 = time.perf_counter()
    sorties = [_route_sortie(plan, route, clear, known, per_stop) for route in routes]
    total = float(sum(s.time for s in sorties))
    feasible = all(s.time <= max_t and s.items <= max_n for s in sorties)
    timings = {"matrix": t_matrix, "solve": t_solve, "sorties": time.perf_counter() - t2}
    return VrpResult(sorties, total, feasible, timings, counts, n_iter)


def _matrices(scene, tm, L: np.ndarray, nverts: np.ndarray, per_stop: int) -> tuple[np.ndarray, np.ndarray]:
    """PyVRP's duration matrix (ms: leg, turn waits, climb out of / descent into the depot) and item matrix."""
    v = scene.vehicle
    rise = float(scene.depot[2] - scene.start[2])
    speed = tm.speed(v)
    dur = tm.leg(L, speed)
    dur[1:, 1:] += _turn_waits(scene, tm, dur[1:, 1:])
    dur[0, 1:] += tm.climb(rise, speed)
    dur[1:, 0] += tm.descent(rise, speed)
    np.fill_diagonal(dur, 0.0)
    dur_ms = np.rint(dur * _MS).astype(np.int64)
    items = nverts - 1
    items[:, 1:] += per_stop
    np.fill_diagonal(items, 0)
    return dur_ms, items


def _solve(scene, tm, split, dur_ms, items, max_t: float, max_n: float, *, seed: int, time_limit, iterations):
    """PyVRP from the split's routes: the routes (point indices) of the best feasible solution, and iterations run."""
    import pyvrp  # noqa: PLC0415 - PyVRP (a compiled solver), loaded only when a tour needs sorties
    from pyvrp.stop import MaxIterations, MaxRuntime, MultipleCriteria  # noqa: PLC0415 - as above

    v = scene.vehicle
    k = len(scene.points)
    X = np.vstack([scene.depot[None], scene.points])
    locations = [pyvrp.Location(x=float(p[0]), y=float(p[1])) for p in X]
    hold_ms = int(round((float(v.hold_time) + tm.stop_overhead) * _MS))
    clients = [pyvrp.Client(location=i + 1, service_duration=hold_ms) for i in range(k)]
    depots = [pyvrp.Depot(location=0)]
    fleet = min(k, 2 * len(split) + 2)
    vt = pyvrp.VehicleType(
        num_available=fleet,
        shift_duration=int(round(SHIFT_MARGIN * max_t * _MS)) if math.isfinite(max_t) else np.iinfo(np.int64).max,
        max_distance=int(max_n - FIXED_ITEMS) if math.isfinite(max_n) else np.iinfo(np.int64).max,
        unit_distance_cost=0,
        unit_duration_cost=1,
    )
    data = pyvrp.ProblemData(locations, clients, depots, [vt], [items.astype(np.int64)], [dur_ms])
    # Client i (0-based) is point i, at location 1 + i.
    init = pyvrp.Solution(data, [[int(i) for i in s.order] for s in split])
    budget = iteration_budget(k) if iterations is None else int(iterations)
    criteria = [MaxIterations(budget)]
    if time_limit is not None:
        criteria.append(MaxRuntime(float(time_limit)))
    res = pyvrp.solve(data, MultipleCriteria(criteria), seed=int(seed), display=False, initial_solution=init)
    best = res.best if res.best.is_feasible() else init
    routes = [[int(a.idx) for a in r.schedule() if a.is_client()] for r in best.routes()]
    return [r for r in routes if r], int(res.num_iterations)


def _known_legs(split) -> dict:
    """``(a, b) -> polyline`` of every leg flown by the split's sorties (the tour's own legs among them)."""
    known = {}
    for s in split:
        stops = np.flatnonzero(s.path_point >= 0)
        ends = np.r_[0, stops, len(s.path) - 1]
        labels = np.r_[DEPOT, s.path_point[stops], DEPOT]
        for u in range(len(ends) - 1):
            a, b = int(labels[u]), int(labels[u + 1])
            pl = s.path[ends[u] : ends[u + 1] + 1]
            known[(a, b)] = pl
            known.setdefault((b, a), pl[::-1])
    return known


def _lengths(plan, neighbours: int, known: dict):
    """Leg lengths (1 + k, 1 + k), index 0 the depot; the clear pairs; counts; vertices per leg."""
    scene = plan.scene
    X = np.vstack([scene.depot[None], scene.points])
    m = len(X)
    k = m - 1
    nn = min(int(neighbours), k - 1)
    pairs = {(0, j) for j in range(1, m)}
    if nn > 0:
        _, idx = cKDTree(scene.points).query(scene.points, k=nn + 1)
        for i, row in enumerate(np.atleast_2d(idx)):
            for j in row:
                if j != i:
                    a, b = 1 + i, 1 + int(j)
                    pairs.add((min(a, b), max(a, b)))
    pairs = sorted(pairs)
    P = np.array(pairs, int)
    ok = segments_clearance_ok(scene.obstacle_set, X[P[:, 0]], X[P[:, 1]], scene.vehicle.clearance)
    euclid = np.linalg.norm(X[:, None] - X[None], axis=2)
    closure = getattr(getattr(plan.legs, "closure", None), "length", None)
    if closure is not None and np.shape(closure) == (m, m):
        L = np.maximum(FAR_FACTOR * np.asarray(closure, float), euclid)
    else:
        L = FAR_FACTOR * 3.0 * euclid + 1e3  # no roadmap lengths: discourage unmeasured pairs
    nverts = np.full((m, m), 4, np.int64)  # unmeasured legs: a guess, re-checked on the flown sortie
    a, b = P[ok, 0], P[ok, 1]
    L[a, b] = L[b, a] = euclid[a, b]
    nverts[a, b] = nverts[b, a] = 2
    blocked = P[~ok]
    if len(blocked):
        polys = plan.legs.legs([(int(x) - 1, int(y) - 1) for x, y in blocked])
        for (x, y), pl in zip(blocked, polys):
            L[x, y] = L[y, x] = polyline_length(pl)
            nverts[x, y] = nverts[y, x] = len(pl)
    clear = {(int(x) - 1, int(y) - 1) for x, y in P[ok]}
    for (x, y), pl in known.items():  # the split's own legs where not straight: the warm start costed as flown
        if (min(x, y), max(x, y)) not in clear:
            L[x + 1, y + 1] = polyline_length(pl)
            nverts[x + 1, y + 1] = len(pl)
    counts = {"clear": int(ok.sum()), "legs": int((~ok).sum()), "estimated": int(m * (m - 1) // 2 - len(P))}
    return L, clear, counts, nverts


def _route_sortie(plan, route, clear, known, per_stop) -> Sortie:
    """The sortie flying ``route`` (point indices) from the depot and back, with real legs."""
    scene = plan.scene
    stops = [DEPOT, *route, DEPOT]
    pairs = list(zip(stops[:-1], stops[1:]))

    def pos(x):
        return np.asarray(scene.depot if x == DEPOT else scene.points[x], float)

    def straight(a, b):
        return (min(a, b), max(a, b)) in clear

    need = [(a, b) for a, b in pairs if not straight(a, b) and (a, b) not in known]
    planned = dict(zip(need, plan.legs.legs(need))) if need else {}
    pts, labels = [pos(DEPOT)], [-1]
    for a, b in pairs:
        # The leg the matrix costed: straight when clear, else the split's own, else the roadmap's.
        if straight(a, b):
            pl = np.array([pos(a), pos(b)])
        elif (a, b) in known:
            pl = known[(a, b)]
        else:
            pl = planned[(a, b)]
        pts.extend(np.asarray(pl, float)[1:])
        labels.extend([-1] * (len(pl) - 2) + [b])
    path = np.array(pts)
    path_point = np.array(labels, int)
    start = np.asarray(scene.start, float)
    poly = np.vstack([start, path, start])
    t = path_flight_time(scene, path, path_point)
    n_items = int(item_count(len(path) - 1, len(route), per_stop))
    return Sortie(
        order=np.asarray(route, int),
        path=path,
        path_point=path_point,
        time=float(t),
        length=polyline_length(poly),
        items=n_items,
        reason=_reason(scene, t, n_items),
    )


def _reason(scene, t: float, items: int) -> str:
    """Why a VRP route ends: ``"vrp: "`` and the limits it is within :data:`NEAR_LIMIT` of, else ``"shorter total"``."""
    v = scene.vehicle
    why = []
    if v.max_flight_time is not None and t >= NEAR_LIMIT * float(v.max_flight_time):
        why.append("max_flight_time")
    if v.max_items is not None and items >= NEAR_LIMIT * int(v.max_items):
        why.append("max_items")
    return "vrp: " + (" and ".join(why) if why else "shorter total")

